# sage's defaults since [W2 1/7] (docs/sage.md, "Changes"), written out: every rule beyond the paper,
# the object-viewpoint gate at 0.75 of the running max, ring viewpoints, no minimum observation count.
commit_to_object_goals: true
object_approach_known_free_m: 1.0
sage_policy:
  scale_object_viewpoints: true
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
