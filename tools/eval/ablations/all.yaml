# The first candidate (dev-set row sage@all): every rule beyond the paper but ring viewpoints,
# the object-viewpoint gate at 0.85, at least 2 observations per instance.
commit_to_object_goals: true
object_approach_known_free_m: 1.0
sage_policy:
  scale_object_viewpoints: true
semantics:
  memory:
    largest_component_only: true
    region_gate_fraction: 0.5
  object_frontiers:
    similarity_fraction: 0.85
    max_box_distance_m: 1.0
    require_line_of_sight: true
    min_instance_voxels: 10
    min_instance_observations: 2
    ring_viewpoints: false
  object_reach_m: 1.0
