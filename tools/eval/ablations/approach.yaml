# Ablation: sage-paper + object approaches in known free space over their last metre.
object_approach_known_free_m: 1.0
