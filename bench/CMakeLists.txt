# The benchmark suites of `./sage bench <suite>`, one scheme: bench/bench_<suite>_main.cc
# builds sage-bench-<suite>, which measures the project's code against a named baseline in
# the same run and writes build/bench/<suite>.json (components/common/bench_report.h).
# They live here, above the layers, because they compose several (the simulator's
# workloads, the test oracles, the process supervisor); no core directory includes sim/.
# Google Benchmark micro cases stay beside their library: <name>_bench.cc builds
# <library>_microbench, like <name>_test.cc builds its unit test.

# ./sage bench transport: SAGE's transport vs ddsperf on the same payloads.
sage_executable(NAME sage-bench-transport SOURCES bench_transport_main.cc
  DEPS sage_transport sage_process nlohmann_json::nlohmann_json)

# ./sage bench tsp | sop: the ATSP / SOP solvers on TSPLIB vs optima and exact solvers.
sage_executable(NAME sage-bench-solvers SOURCES bench_solvers_main.cc
  DEPS sage_planning_solvers)
target_compile_definitions(sage-bench-solvers PRIVATE
  SAGE_SHARED_DATA_DIR="${SAGE_SHARED_DATA_DIR}")

# ./sage bench clip: LibTorchEncoder vs the same module from PyTorch.
sage_executable(NAME sage-bench-clip SOURCES bench_clip_main.cc
  DEPS sage_clip_libtorch sage_common nlohmann_json::nlohmann_json)
target_compile_definitions(sage-bench-clip PRIVATE ${SAGE_CLIP_DEFS})

# ./sage bench mapping: SAGE vs OctoMap insertPointCloud on simulator depth (or the
# analytic room when the simulator is not built).
if(SAGE_BUILD_SIM)
  sage_executable(NAME sage-bench-mapping SOURCES bench_mapping_main.cc
    DEPS sage_mapping octomap sage_sim_core)
  target_compile_definitions(sage-bench-mapping PRIVATE SAGE_BENCH_MAPPING_WITH_SIM=1)
else()
  sage_executable(NAME sage-bench-mapping SOURCES bench_mapping_main.cc
    DEPS sage_mapping octomap)
endif()

if(SAGE_BUILD_SIM)
  # ./sage bench planning: per-frame preprocessing during a simulated tour and the
  # replanning latency of a whole FALCON mission (needs the simulator).
  sage_executable(NAME sage-bench-planning SOURCES bench_planning_main.cc
    DEPS sage_planning_frontiers sage_planning_search sage_explorer sage_sim_core
    sage_sim_oracle)
  # Smoke: both missions fly (cut at 15 s) and the FTU cycle is reported against FALCON's.
  # Timing is printed, never asserted.
  if(NOT SAGE_DRONE_ONLY)
    add_test(NAME bench_planning_smoke
      COMMAND sage-bench-planning --frames 2 --mission-s 15)
    set_tests_properties(bench_planning_smoke PROPERTIES LABELS unit TIMEOUT 300
      PASS_REGULAR_EXPRESSION "ftu_replan_total_p50 +[0-9.e+-]+ +ms +falcon_replan_total_p50")
  endif()

  # ./sage bench render: Embree RGB-D rendering vs a brute-force caster.
  sage_executable(NAME sage-bench-render SOURCES bench_render_main.cc
    DEPS sage_sim_render sage_sim_render_testing sage_common)
endif()

# ./sage bench record: the recorder's CPU share in a real-time mission and its write
# throughput vs cp on the same disk.
if(SAGE_BUILD_SIM)
  sage_executable(NAME sage-bench-record SOURCES bench_record_main.cc
    DEPS sage_record sage_process)
  target_compile_definitions(sage-bench-record PRIVATE SAGE_BINARY_DIR="${PROJECT_BINARY_DIR}")
  add_dependencies(sage-bench-record sage-record sage-sim sage-explorer sage-clip-server)
endif()
