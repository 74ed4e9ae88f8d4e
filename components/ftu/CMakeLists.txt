# sage_ftu: the FTU-style object-centric planner's pieces (docs/ftu.md), core, no DDS.
sage_library(NAME sage_ftu CORE
  SOURCES gains.cc object_map.cc sampler.cc planner.cc
  DEPS sage_detection sage_planning_frontiers sage_planning_search sage_mapping sage_clip
    sage_common)

sage_test(NAME ftu_test
  SOURCES gains_test.cc object_map_test.cc sampler_test.cc planner_test.cc
  DEPS sage_ftu)
