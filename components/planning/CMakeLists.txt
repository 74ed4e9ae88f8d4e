# Planning: FALCON's exploration preprocessing (frontiers, viewpoints, space decomposition,
# connectivity graph, voxel A*, path-cost model) and the tour solvers. Core libraries (no DDS).

# sage_planning_frontiers: incremental frontier clusters with stable ids, viewpoints.
sage_library(NAME sage_planning_frontiers CORE
  SOURCES
    frontiers.cc
  DEPS
    sage_mapping
    sage_common)

sage_test(NAME planning_frontiers_test
  SOURCES frontiers_test.cc
  DEPS sage_planning_frontiers)

sage_executable(NAME planning_frontiers_microbench
  SOURCES frontiers_bench.cc
  DEPS sage_planning_frontiers benchmark::benchmark)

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

# sage_planning_solvers: TSPLIB reader, ATSP (Held-Karp + iterated local search) and
# SOP (subset DP + feasibility-preserving local search) solvers.
sage_library(NAME sage_planning_solvers CORE
  SOURCES
    tsplib.cc
    atsp_solver.cc
    sop_solver.cc
  DEPS
    sage_common)

sage_test(NAME planning_solvers_test
  SOURCES
    tsplib_test.cc
    atsp_solver_test.cc
    sop_solver_test.cc
  DEPS sage_planning_solvers)

# ./sage tsp FILE, ./sage sop FILE (./sage bench tsp|sop: bench/bench_solvers_main.cc)
sage_executable(NAME sage-tsp SOURCES tsp_main.cc DEPS sage_planning_solvers)
sage_executable(NAME sage-sop SOURCES sop_main.cc DEPS sage_planning_solvers)

# sage_planning_exploration: FALCON's replanning cycle (activation, coverage ATSP, local SOP,
# refinement, goal path) behind the CostPolicy interface.
sage_library(NAME sage_planning_exploration CORE
  SOURCES
    exploration_manager.cc
  DEPS
    sage_planning_frontiers
    sage_planning_search
    sage_planning_solvers)

sage_test(NAME planning_exploration_test
  SOURCES exploration_manager_test.cc
  DEPS sage_planning_exploration)
