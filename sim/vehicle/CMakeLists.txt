# Simulator vehicle model (trajectories: components/trajectory): tracking within limits, attitude by
# differential flatness, collision events against the scene, path accounting.
sage_library(NAME sage_sim_vehicle CORE
  SOURCES
    flatness.cc
    scene_collider.cc
    vehicle.cc
  DEPS sage_common sage_sim_scene sage_trajectory)

sage_test(NAME sim_vehicle_test
  SOURCES
    flatness_test.cc
    scene_collider_test.cc
    vehicle_test.cc
  DEPS sage_sim_vehicle)
