# Ablation: sage-paper + object viewpoints that reach and see their object, not for tiny or
# once-seen instances, and instances visited once the vehicle came within 1 m of them.
semantics:
  object_frontiers:
    max_box_distance_m: 1.0
    require_line_of_sight: true
    min_instance_voxels: 10
    min_instance_observations: 2
  object_reach_m: 1.0
