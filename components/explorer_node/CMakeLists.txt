# sage-explorer: the DDS adapter of sage_explorer (not core). The lockstep protocol helper
# (sage_sim_lockstep, core, no simulator code) comes from sim/lockstep.
if(SAGE_BUILD_SIM)
  sage_library(NAME sage_explorer_node
    SOURCES explorer_node.cc
    DEPS
      sage_explorer
      sage_mapping_dds
      sage_mission
      sage_transport
      sage_sim_lockstep)
  sage_executable(NAME sage-explorer SOURCES explorer_main.cc DEPS sage_explorer_node)
endif()
