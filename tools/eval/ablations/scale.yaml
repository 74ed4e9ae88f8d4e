# Ablation: sage-paper + object viewpoints scaled by m_sop(s_instance, 1).
sage_policy:
  scale_object_viewpoints: true
