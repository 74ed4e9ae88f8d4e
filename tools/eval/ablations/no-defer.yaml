# sage with object approaches into unknown space counted as failures (two in a row drop the instance).
object_approach_defer_cycles: 0
