# sage_explorer: the mission state machine of sage-explorer (map, exploration manager,
# trajectory planner, replan triggers); core (no DDS). The DDS process is in
# components/explorer_node.
sage_library(NAME sage_explorer CORE
  SOURCES explorer.cc found_objects.cc input_sync.cc
  DEPS
    sage_codec
    sage_lockstep
    sage_ftu
    sage_detection
    sage_planning_exploration
    sage_semantics
    sage_trajectory_planner
    sage_mapping
    sage_mission
    sage_common)

sage_test(NAME explorer_test
  SOURCES explorer_test.cc found_objects_test.cc input_sync_test.cc
  DEPS sage_explorer)
