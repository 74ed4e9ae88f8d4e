# sage without committing to object goals (FALCON's replanning triggers during object approaches).
commit_to_object_goals: false
