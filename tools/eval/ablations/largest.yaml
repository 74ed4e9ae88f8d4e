# Ablation: sage-paper + only the largest component of a gated patch takes its embedding.
semantics:
  memory:
    largest_component_only: true
