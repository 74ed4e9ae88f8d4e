# sage with every component of a gated patch taking its embedding (the paper).
semantics:
  memory:
    largest_component_only: false
