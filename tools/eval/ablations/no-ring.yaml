# sage with the paper's three rays only (no ring viewpoints around the box).
semantics:
  object_frontiers:
    ring_viewpoints: false
