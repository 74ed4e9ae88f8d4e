# Ablation: sage-paper + object viewpoints only for instances at >= 0.85 of the running max.
semantics:
  object_frontiers:
    similarity_fraction: 0.85
