# Simulator processes (DDS adapters).
sage_library(NAME sage_sim_node SOURCES sim_node.cc DEPS sage_sim_core sage_lockstep sage_transport sage_codec)
sage_executable(NAME sage-sim SOURCES sim_main.cc DEPS sage_sim_node)
sage_executable(NAME sage-scripted-planner SOURCES scripted_planner_main.cc
  DEPS sage_sim_core sage_lockstep sage_transport)
sage_executable(NAME sage-eval SOURCES eval_main.cc
  DEPS sage_sim_eval sage_sim_scene sage_process sage_ftu)
add_dependencies(sage-eval sage-sim sage-scripted-planner sage-explorer sage-clip-server
  sage-detector)
