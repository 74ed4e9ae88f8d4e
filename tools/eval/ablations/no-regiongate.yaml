# sage without the gate where instances are used (e_R pooling, the cache's object fallback).
semantics:
  memory:
    region_gate_fraction: 0.0
