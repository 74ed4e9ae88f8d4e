# sage-explorer: the DDS adapter of sage_explorer (not core).
sage_library(NAME sage_explorer_node
  SOURCES explorer_node.cc
  DEPS
    sage_explorer
    sage_mapping_dds
    sage_mission
    sage_transport)
sage_executable(NAME sage-explorer SOURCES explorer_main.cc DEPS sage_explorer_node)
