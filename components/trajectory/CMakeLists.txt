# sage_trajectory: piecewise-polynomial trajectories (the VOXL trajectory_t shape),
# setpoints and uniform B-splines. Core (no DDS); the simulator's vehicle and the explorer
# share it.
sage_library(NAME sage_trajectory CORE
  SOURCES
    keep_out.cc
    poly_trajectory.cc
    uniform_bspline.cc
  DEPS sage_common)

# sage_trajectory_planner: initial spline (min-jerk), Ceres B-spline / yaw optimisers,
# feasibility, collision check and the fallback chain. Core (no DDS).
sage_library(NAME sage_trajectory_planner CORE
  SOURCES
    bspline_cost_terms.cc
    bspline_optimizer.cc
    collision_check.cc
    dynamic_limits.cc
    feasibility.cc
    initial_spline.cc
    trajectory_planner.cc
    yaw_optimizer.cc
  DEPS sage_trajectory sage_mapping Ceres::ceres)

sage_test(NAME trajectory_test
  SOURCES
    keep_out_test.cc
    poly_trajectory_test.cc
    uniform_bspline_test.cc
  DEPS sage_trajectory)

sage_test(NAME trajectory_planner_test
  SOURCES
    bspline_optimizer_test.cc
    collision_check_test.cc
    initial_spline_test.cc
    trajectory_planner_test.cc
    yaw_optimizer_test.cc
  DEPS sage_trajectory_planner)

sage_executable(NAME trajectory_microbench
  SOURCES trajectory_bench.cc
  DEPS sage_trajectory_planner benchmark::benchmark)
