# Ablation (docs/benchmarks.md): sage-paper + flying object approaches to their end.
commit_to_object_goals: true
