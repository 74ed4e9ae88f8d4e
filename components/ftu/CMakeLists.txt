# sage_ftu: the FTU-style object-centric planner's pieces (docs/ftu.md), core, no DDS.
sage_library(NAME sage_ftu CORE
  SOURCES gains.cc
  DEPS sage_mapping sage_common)

sage_test(NAME ftu_test
  SOURCES gains_test.cc
  DEPS sage_ftu)
