# The dev-set row sage@v2: every rule beyond the paper but the strong-object precedence and the
# deferral of approaches into unknown space (added after it), gate 0.75, ring viewpoints.
object_approach_defer_cycles: 0
commit_to_object_goals: true
object_approach_known_free_m: 1.0
sage_policy:
  scale_object_viewpoints: true
  first_object_similarity: 0.0
semantics:
  memory:
    largest_component_only: true
    region_gate_fraction: 0.5
  object_frontiers:
    similarity_fraction: 0.75
    max_box_distance_m: 1.0
    require_line_of_sight: true
    min_instance_voxels: 10
    ring_viewpoints: true
  object_reach_m: 1.0
