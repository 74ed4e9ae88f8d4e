sage_library(NAME sage_sim_core CORE
  SOURCES simulator.cc scripted_tour.cc depth_tour.cc images.cc mission_monitor.cc
  DEPS sage_common sage_lockstep sage_mission sage_sim_scene sage_sim_render sage_sim_vehicle sage_sim_eval)
sage_test(NAME sim_core_test SOURCES simulator_test.cc mission_monitor_test.cc DEPS sage_sim_core)
