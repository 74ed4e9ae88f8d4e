# The benches that drive core libraries with the simulator's workloads: they include sim/,
# which no core directory may, so they live here.

# ./sage bench planning: per-frame preprocessing during a simulated tour (needs the simulator).
if(SAGE_BUILD_SIM)
  sage_executable(NAME sage-bench-planning
    SOURCES bench_planning_main.cc
    DEPS sage_planning_frontiers sage_planning_search sage_explorer sage_sim_core)
endif()

# ./sage bench mapping: SAGE vs OctoMap insertPointCloud on simulator depth (or the
# analytic room when the simulator is not built).
if(SAGE_BUILD_SIM)
  sage_executable(NAME sage-bench-mapping
    SOURCES bench_mapping_main.cc
    DEPS sage_mapping octomap sage_sim_core)
  target_compile_definitions(sage-bench-mapping PRIVATE SAGE_BENCH_MAPPING_WITH_SIM=1)
else()
  sage_executable(NAME sage-bench-mapping
    SOURCES bench_mapping_main.cc
    DEPS sage_mapping octomap)
endif()
