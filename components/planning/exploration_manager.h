// Exploration manager: FALCON's replanning cycle (docs/falcon-reference.md §6-7,
// docs/exploration.md).
//
//   Result<ExplorationManager> m = ExplorationManager::create(config, map, clock);
//   m->update_map(map);                    // after integrating depth: ESDF, frontiers,
//                                          // decomposition, graph over the accumulated box
//   Result<CycleResult> r = m->plan(map, robot, policy);
//   if (r->outcome == CycleOutcome::kGoal) fly r->path to r->goal_m / r->goal_yaw_rad
//
// One cycle (plan()):
//  1. activation   best viewpoint of every regular frontier -> SpaceDecomposition::activate.
//  2. coverage     ATSP (open path from the robot) over the active zones. Geometric costs:
//                  shortest paths in the connectivity graph (Dijkstra over edge times, one run
//                  per node; FALCON's capped 1 m A* is not used) plus the straight-line time
//                  between a zone's centre and its active centre. The robot joins the graph
//                  through the free zones of its cell and the face-adjacent cells (straight
//                  segment when clear, else a local A*). Pairs touching an UNKNOWN zone x
//                  unknown_penalty; robot -> unknown zone (robot_unknown_offset_s + distance /
//                  v_max) x unknown_penalty (free centres first); unreachable pairs
//                  unreachable_offset_s + distance / v_max. The policy maps every entry.
//  3. local        SOP over: robot, the viewpoints of the frontiers owned by the first
//                  coverage node (the whole cell when it is an unknown zone) and by the
//                  robot's cell (at most sop_max_frontiers, nearest first), the policy's extra
//                  viewpoints, then the next sop_coverage_nodes coverage nodes in order
//                  (none: a free end node) (precedence; the last one ends the path; the
//                  frontiers whose viewpoint got no free zone (narrow spaces) join with the
//                  cell their viewpoint is in; the frontiers the first one
//                  stands for precede it, so it cannot be entered before its frontiers
//                  are seen). Arcs: robot/viewpoint ->
//                  viewpoint = PathCostModel time incl. yaw of the straight segment when it is
//                  FREE, else of a local A* path over FREE + UNKNOWN, x unknown_penalty when
//                  the path crosses UNKNOWN, pairs beyond far_pair_distance_m get
//                  unreachable_offset_s + distance / v_max; viewpoint -> coverage node = graph
//                  cost from the owning zone; coverage block as FALCON (j = i+1: segment,
//                  j > i+1: min(sum, direct)). The frontiers visited before the first coverage
//                  node are the selection (if none: the cheapest-to-reach frontier).
//  4. refinement   first <= refine_max_frontiers selected frontiers (stop past
//                  refine_distance_m once refine_min_frontiers are in): layered graph robot ->
//                  top viewpoints of each -> next node; Dijkstra on straight-line times with yaw.
//  5. goal path    viewpoints clamped into the flight band (goal_min_height_m above the
//                  box floor .. goal_ceiling_margin_m below its top; must be FREE there);
//                  A* over FREE (0.2 m conservative grid, the whole band: doors may be far
//                  off the straight line), from the robot to the chosen viewpoint with
//                  goal_clearance_m (then without), shortened. A viewpoint that cannot be
//                  reached is skipped (next viewpoint of that frontier, then next frontier);
//                  a frontier none of whose viewpoints is reachable is blacklisted until its
//                  voxels change.
//  Finished when no regular frontier is left. (FALCON also stops when the coverage path has
//  one node; here a frontier that no zone owns still gets visited, so it does not.)
//  Frontiers that exist but are all dormant / blacklisted give kNoReachableGoal with
//  unplannable_frontiers set: the caller decides (the explorer looks around, then retries
//  the blacklisted ones, then finishes).
//
// Determinism: every search has a deterministic cap, the solvers run with their
// deterministic caps (time limits only if configured, on the injected clock); stage timings
// are measured on the steady clock and only reported.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "components/common/clock.h"
#include "components/common/config_fwd.h"
#include "components/common/result.h"
#include "components/mapping/voxel_map.h"
#include "components/planning/atsp_solver.h"
#include "components/planning/connectivity_graph.h"
#include "components/planning/cost_policy.h"
#include "components/planning/frontiers.h"
#include "components/planning/path_cost.h"
#include "components/planning/sop_solver.h"
#include "components/planning/space_decomposition.h"
#include "components/planning/voxel_astar.h"

namespace sage::planning {

struct ExplorationManagerConfig {
  FrontierConfig frontier;
  SpaceDecompositionConfig decomposition;
  ConnectivityGraphConfig graph;
  PathCostConfig cost;          // used by the cycle; graph / decomposition have their own copies
  AtspSolverConfig atsp = [] {  // replanning: a good tour in a few ms, not the last 0.1 %
    AtspSolverConfig c;
    c.max_kicks = 300;
    return c;
  }();
  SopSolverConfig sop = [] {  // exact DP up to 12 nodes (2^n n^2), local search beyond
    SopSolverConfig c;
    c.exact_max_nodes = 12;
    c.max_kicks = 300;
    return c;
  }();
  VoxelAstarConfig local_astar = [] {  // robot <-> zone, viewpoint <-> viewpoint searches
    VoxelAstarConfig c;
    c.grid_step_m = 0.2;
    c.max_expansions = 6000;
    return c;
  }();
  VoxelAstarConfig goal_astar = [] {  // robot -> goal (the flown path), whole flight band
    VoxelAstarConfig c;
    c.grid_step_m = 0.2;
    c.conservative_coarse_nodes = true;  // no stepping over thin walls
    c.max_expansions = 150000;
    return c;
  }();
  double goal_clearance_m = 0.4;  // ESDF along the goal path (retried without)
  // Flight band (goals clamped into it, goal paths bounded by it): from task-box min z + this
  double goal_min_height_m = 0.5;
  // ... to task-box max z - this (the camera sees little of the ceiling it flies under)
  double goal_ceiling_margin_m = 0.6;
  double unknown_penalty = 2.0;  // factor on costs that involve unknown space
  double robot_unknown_offset_s = 1000.0;
  double unreachable_offset_s = 1000.0;  // + distance / v_max for pairs without a path
  double far_pair_distance_m = 15.0;     // local pairs farther apart are not searched
  int sop_max_frontiers = 12;            // frontiers in the local path, nearest first
  int sop_coverage_nodes = 3;            // coverage nodes after the frontiers (>= 1)
  int refine_max_frontiers = 7;
  double refine_distance_m = 5.0;
  int refine_min_frontiers = 2;
  int robot_zone_searches = 12;  // free zones tried to connect the robot to the graph
};
void declare_config(ExplorationManagerConfig& c, common::ConfigDeclarer& d);

struct RobotState {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
};

struct StageTime {
  std::string stage;
  double ms = 0.0;  // steady clock
};

struct MapUpdateReport {
  std::vector<StageTime> timings;  // esdf, frontiers, decomposition, graph
  FrontierUpdateReport frontiers;
  int updated_cells = 0;
  bool empty_box = false;  // nothing had changed
};

enum class CycleOutcome { kGoal, kFinished, kNoReachableGoal };
std::string_view to_string(CycleOutcome o);

struct CycleResult {
  CycleOutcome outcome = CycleOutcome::kNoReachableGoal;
  std::string message;
  Eigen::Vector3d goal_m = Eigen::Vector3d::Zero();
  double goal_yaw_rad = 0.0;
  FrontierId goal_frontier = kNoFrontier;
  // The goal is the policy's extra viewpoint with this tag (e.g. an object instance id).
  std::optional<uint64_t> goal_tag;
  std::vector<Eigen::Vector3d> path;        // robot .. goal (shortened A* path)
  std::vector<CoverageNode> coverage_path;  // ATSP order, [0] = robot
  std::vector<LocalNode> local_path;        // SOP order, [0] = robot
  std::vector<FrontierId> selected;         // frontiers before the first coverage node
  std::vector<Eigen::Vector3d> refined_m;   // refined viewpoints, in order
  // What the solvers saw (goal traces, docs/exploration.md): per node of coverage_path /
  // local_path, the geometric cost (s) and the policy's cost of the arc that enters it in that
  // order (0 for the robot at [0]).
  std::vector<double> coverage_arc_geometric_s, coverage_arc_cost;
  std::vector<double> local_arc_geometric_s, local_arc_cost;
  // The policy's extra viewpoints of this cycle (e.g. SAGE's object frontiers), in the order
  // the local path's kExtra nodes index them.
  std::vector<ExtraViewpoint> extras;
  // The robot -> extra viewpoint arc of the local path, geometric and as the policy costed it
  // (same order as extras).
  std::vector<double> extra_geometric_s, extra_cost;
  // The goal's node (kGoal): its index in local_path (-1 when the goal was not on the SOP
  // order, i.e. a fallback), whether it was the SOP's first choice, and the robot -> goal arc
  // of the SOP matrix (geometric and policy cost).
  int goal_local_index = -1;
  bool goal_first_choice = false;
  double goal_geometric_s = 0.0;
  double goal_cost = 0.0;
  std::vector<StageTime> timings;  // activation, coverage, local, refine, goal
  int active_zones = 0;
  int frontier_count = 0;         // regular frontiers with a viewpoint, not blacklisted
  int unplannable_frontiers = 0;  // kNoReachableGoal because every frontier is dormant or
                                  // blacklisted: how many there are
  uint64_t searches = 0;          // A* runs in this cycle
};

class ExplorationManager {
 public:
  // `layout` fixes the grid. `clock` drives optional solver / A* time limits; it must outlive
  // the manager.
  static common::Result<ExplorationManager> create(const ExplorationManagerConfig& config,
                                                   const mapping::VoxelMap& layout,
                                                   const common::Clock& clock);

  ExplorationManager(ExplorationManager&&) = default;
  ExplorationManager& operator=(ExplorationManager&&) = default;
  ExplorationManager(const ExplorationManager&) = delete;
  ExplorationManager& operator=(const ExplorationManager&) = delete;

  // ESDF, frontiers, decomposition and graph over map.accumulated_update_box(), which is then
  // cleared. The first call rebuilds everything.
  common::Result<MapUpdateReport> update_map(mapping::VoxelMap& map);

  // One planning cycle (see header). The map must be the one passed to update_map() with no
  // change since.
  common::Result<CycleResult> plan(const mapping::VoxelMap& map, const RobotState& robot,
                                   CostPolicy& policy);

  // Excludes a frontier from planning until its voxels change (e.g. the trajectory to its
  // viewpoint could not be planned).
  void blacklist(FrontierId id);
  bool is_blacklisted(const Frontier& f) const;
  void clear_blacklist();
  size_t blacklist_size() const { return blacklist_.size(); }

  const FrontierMap& frontiers() const { return frontiers_; }
  const SpaceDecomposition& decomposition() const { return decomposition_; }
  const ConnectivityGraph& graph() const { return graph_; }
  const ExplorationManagerConfig& config() const { return config_; }

 private:
  ExplorationManager(const ExplorationManagerConfig& config, FrontierMap f, SpaceDecomposition d,
                     ConnectivityGraph g, AtspSolver atsp, SopSolver sop, PathCostModel cost,
                     VoxelAstar local, VoxelAstar goal, const common::Clock& clock);

  struct Cycle;  // per-cycle scratch (exploration_manager.cc)

  ExplorationManagerConfig config_;
  FrontierMap frontiers_;
  SpaceDecomposition decomposition_;
  ConnectivityGraph graph_;
  AtspSolver atsp_;
  SopSolver sop_;
  PathCostModel cost_;
  VoxelAstar local_astar_;
  VoxelAstar goal_astar_;
  const common::Clock* clock_;
  bool initialised_ = false;
  std::map<FrontierId, uint64_t> blacklist_;  // id -> last_changed_update when blacklisted
};

}  // namespace sage::planning
