# sage with the paper's object-viewpoint gate (half the running max) instead of 0.75.
semantics:
  object_frontiers:
    similarity_fraction: 0.5
