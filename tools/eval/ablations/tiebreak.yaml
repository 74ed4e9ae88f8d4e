# The Semantics ablation with ties between equally similar nodes broken by travel (1e-4 / s).
semantics_policy:
  distance_tie_break_per_s: 0.0001
