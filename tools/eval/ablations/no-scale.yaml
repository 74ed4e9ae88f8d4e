# sage with the paper's unscaled object viewpoints.
sage_policy:
  scale_object_viewpoints: false
