# sage without the object-viewpoint filters (box distance, line of sight, size) and the box reach rule.
semantics:
  object_frontiers:
    max_box_distance_m: 0.0
    require_line_of_sight: false
    min_instance_voxels: 0
  object_reach_m: 0.0
