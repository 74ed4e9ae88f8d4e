# Planning: FALCON's exploration preprocessing (frontiers, viewpoints, space decomposition,
# connectivity graph, voxel A*, path-cost model) and the tour solvers. Core libraries (no DDS).

# sage_planning_search: voxel A*, path-cost model, space decomposition, connectivity graph.
sage_library(NAME sage_planning_search CORE
  SOURCES
    voxel_astar.cc
    path_cost.cc
    space_decomposition.cc
    connectivity_graph.cc
  DEPS
    sage_mapping
    sage_common)

sage_test(NAME planning_search_test
  SOURCES
    voxel_astar_test.cc
    path_cost_test.cc
    space_decomposition_test.cc
    connectivity_graph_test.cc
  DEPS sage_planning_search)

sage_executable(NAME planning_search_microbench
  SOURCES planning_search_bench.cc
  DEPS sage_planning_search benchmark::benchmark)
