# sage_mapping: the dense voxel map (TSDF, occupancy, ESDF) over the task box, the pose
# buffer and checked depth integration, and OctoMap interop (.bt files, binary stream).
# Core (no DDS). The DDS publisher of the map is components/mapping_dds (not core).
sage_library(NAME sage_mapping CORE
  SOURCES
    depth_integrator.cc
    octomap_io.cc
    pose_buffer.cc
    voxel_map.cc
  DEPS
    sage_common)

sage_test(NAME mapping_test
  SOURCES
    depth_integrator_test.cc
    pose_buffer_test.cc
    voxel_map_test.cc
  DEPS sage_mapping)

# OctoMap itself is the reference for the interop tests and the benchmark baseline.
sage_test(NAME mapping_octomap_test
  SOURCES octomap_io_test.cc
  DEPS sage_mapping octomap)

sage_executable(NAME mapping_microbench
  SOURCES mapping_bench.cc
  DEPS sage_mapping benchmark::benchmark)

# ./sage bench mapping: bench/ (it drives the core with the simulator's depth tour).
