# sage_mapping: the dense voxel map (TSDF, occupancy, ESDF) over the task box. Core (no DDS).
sage_library(NAME sage_mapping CORE
  SOURCES
    voxel_map.cc
  DEPS
    sage_common)

sage_test(NAME mapping_test
  SOURCES
    voxel_map_test.cc
  DEPS sage_mapping)

sage_executable(NAME mapping_microbench
  SOURCES mapping_bench.cc
  DEPS sage_mapping benchmark::benchmark)
