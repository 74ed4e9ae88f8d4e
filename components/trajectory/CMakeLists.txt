# sage_trajectory: piecewise-polynomial trajectories (the VOXL trajectory_t shape) and
# setpoints. Core (no DDS); the simulator's vehicle and the explorer share it.
sage_library(NAME sage_trajectory CORE
  SOURCES
    poly_trajectory.cc
  DEPS sage_common)

sage_test(NAME trajectory_test
  SOURCES
    poly_trajectory_test.cc
  DEPS sage_trajectory)
