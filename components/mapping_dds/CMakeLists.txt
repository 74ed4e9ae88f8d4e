# sage_mapping_dds: DDS adapter of the voxel map (not core): OctomapPublisher on
# rt/sage/map/octomap. Kept out of components/mapping so that directory stays DDS-free
# (tests/lint/check_core_includes.sh scans core directories recursively).
sage_library(NAME sage_mapping_dds
  SOURCES octomap_publisher.cc
  DEPS sage_mapping sage_transport)

sage_test(NAME mapping_dds_test
  SOURCES octomap_publisher_test.cc
  DEPS sage_mapping_dds sage_testing octomap)
