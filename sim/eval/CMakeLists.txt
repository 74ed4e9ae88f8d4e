# Simulator evaluator: ground-truth coverage grid, mission metrics of the paper (§4.1),
# results JSON / Markdown tables and top-down trajectory pictures. Core library (no DDS).
if(NOT TARGET PNG::PNG)
  find_package(PNG REQUIRED)
endif()

sage_library(NAME sage_sim_eval CORE
  SOURCES
    coverage_grid.cc
    found.cc
    goal_trace.cc
    metrics.cc
    multi_query.cc
    paired.cc
    raster.cc
    results.cc
    topdown.cc
  DEPS sage_common sage_mission sage_sim_scene nlohmann_json::nlohmann_json PNG::PNG)

sage_test(NAME sim_eval_test
  SOURCES
    coverage_grid_test.cc
    found_test.cc
    goal_trace_test.cc
    metrics_test.cc
    multi_query_test.cc
    paired_test.cc
    raster_test.cc
    results_test.cc
    topdown_test.cc
  DEPS sage_sim_eval)
