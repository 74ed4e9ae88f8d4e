# sage without the known-free check on the last metre of object approaches.
object_approach_known_free_m: 0.0
