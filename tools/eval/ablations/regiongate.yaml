# Ablation: sage-paper + the half-max gate where instances are used (e_R, object fallback).
semantics:
  memory:
    region_gate_fraction: 0.5
