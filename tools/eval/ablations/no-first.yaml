# sage without the precedence of strong object viewpoints in the SOP (the costs alone order it).
sage_policy:
  first_object_similarity: 0.0
