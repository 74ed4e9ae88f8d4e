// Voxel A*: 26-connected shortest paths over the VoxelMap grid, or over a coarser grid whose
// step is a whole number s of voxels (FALCON uses 0.5 m and 1.0 m grids).
//
//   Result<VoxelAstar> astar = VoxelAstar::create(config, &clock);  // clock: time budget
//   AstarRequest req{.start_m = a, .goal_m = b, .mode = Traversable::kFree};
//   req.bounds = cell_box;                       // optional: search only inside this box
//   Result<AstarResult> r = astar->search(map, req);
//   if (r.ok() && r->status == AstarStatus::kFound) use(shorten_path(map, r->path, req));
//
// Grid. Node (I, J, K) covers voxels [s*I, s*I + s - 1] on each axis (anchored at the map
// origin, so coarse grids of different searches coincide); its centre voxel is s*I + s/2
// (integer division; for s = 1 the voxel itself), clamped into the (clipped) search bounds
// so that nodes cut by the bounds are represented by a voxel inside them. Nodes are those
// overlapping the bounds. A node is traversable iff its centre voxel has the requested state
// (FREE / FREE or UNKNOWN / UNKNOWN) and, when min_clearance_m is set, ESDF >=
// min_clearance_m (call VoxelMap::update_esdf() first). With conservative_coarse_nodes every
// voxel of the node inside the bounds must pass that test instead (a coarse path then never
// steps over a wall thinner than the step; gaps narrower than 2s - 1 voxels may be missed). The
// nodes containing the start and the goal voxel are always accepted (the robot may sit close to a
// wall, a zone centre may be UNKNOWN); the search only requires the start and goal voxels to be
// inside the bounds. Moves: the 26 neighbours at cost step_m * {1, sqrt2, sqrt3}; diagonal moves
// may cut corners (as FALCON). Heuristic: 3-D octile distance (exact on an empty grid, admissible
// and consistent), so the first time the goal is popped its cost is optimal. Ties: the open list
// orders by (f, larger g first, smaller node index), so results are deterministic.
//
// Output path: {start_m, centres of the interior nodes..., goal_m} (world, m); length_m is
// its polyline length and grid_cost_m the optimal node-centre cost found by the search.
//
// Caps: max_expansions (deterministic) and, with a clock, time_budget_s (checked every
// clock_check_interval expansions). On a cap the status is kExpansionCap / kTimeout and the
// result is a documented fallback: path = {start_m, goal_m}, fallback = true, length_m =
// grid_cost_m = max(Euclidean distance, smallest f on the open list), a lower bound on the
// grid cost. kNoPath: open list exhausted inside the bounds, empty path, infinite length.
//
// Many goals: search_many(map, {start, goals...}) returns per goal what search() would (same
// status kFound / kNoPath and the same optimal grid cost; the path may differ between equal-
// cost alternatives). Every non-start node must be traversable except that each goal node is
// accepted as a sink (entered, not expanded unless traversable), exactly the per-pair rule.
// Algorithm: a breadth-first reachability pass from the start (no heap, stops once every goal
// node is reached) decides which goals are reachable at all, so unreachable goals cost one
// cheap flood instead of one A* flood each; then one A* if a single goal is reachable, else one
// Dijkstra that stops when every reachable goal is settled. Caps: the reachability pass visits
// at most max_expansions nodes (goals not reached when it stops go on to the search phase);
// the search phase pops at most max_expansions nodes in total (time budget as in search());
// goals not settled then get the documented fallback.
//
// Memory: per-node arrays sized to the bounds' node box are kept between searches (grown,
// never shrunk) and invalidated by a generation stamp: no per-search allocation once warm.
// Not thread-safe (one search at a time per instance).
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "components/common/clock.h"
#include "components/common/config_fwd.h"
#include "components/common/result.h"
#include "components/mapping/voxel_map.h"

namespace sage::planning {

// Which voxel states a path may cross.
enum class Traversable : uint8_t { kFree, kFreeOrUnknown, kUnknown };
std::string_view to_string(Traversable t);

struct VoxelAstarConfig {
  std::optional<double> grid_step_m;       // unset = map resolution; rounded to whole voxels
  uint64_t max_expansions = 200000;        // deterministic cap (nodes popped and expanded)
  std::optional<double> time_budget_s;     // unset = no time cap; needs a clock
  uint32_t clock_check_interval = 256;     // expansions between two clock reads
  bool conservative_coarse_nodes = false;  // coarse node: all its voxels, not only the centre
};
void declare_config(VoxelAstarConfig& c, common::ConfigDeclarer& d);

// The traversability rule and bounds of one search (also used by shorten_path).
struct AstarRequest {
  Eigen::Vector3d start_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d goal_m = Eigen::Vector3d::Zero();
  Traversable mode = Traversable::kFree;
  std::optional<double> min_clearance_m;    // ESDF >= this on every non-endpoint node
  std::optional<mapping::VoxelBox> bounds;  // unset = the whole map; clipped to the map
};

// One start, many goals (search_many); otherwise the fields of AstarRequest.
struct MultiGoalRequest {
  Eigen::Vector3d start_m = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> goals_m;
  Traversable mode = Traversable::kFree;
  std::optional<double> min_clearance_m;
  std::optional<mapping::VoxelBox> bounds;
  // The single-goal request for goal i (the rule shorten_path needs for that path).
  AstarRequest request_for(size_t i) const;
};

enum class AstarStatus : uint8_t { kFound, kNoPath, kExpansionCap, kTimeout };
std::string_view to_string(AstarStatus s);

struct AstarResult {
  AstarStatus status = AstarStatus::kNoPath;
  std::vector<Eigen::Vector3d> path;  // start..goal (see header comment)
  double length_m = 0.0;              // polyline length; fallback estimate; +inf if no path
  double grid_cost_m = 0.0;           // node-centre cost (optimal when kFound)
  bool fallback = false;              // length_m is an estimate (cap hit)
  uint64_t expansions = 0;

  bool found() const { return status == AstarStatus::kFound; }
};

struct MultiGoalResult {
  std::vector<AstarResult> results;  // per goal, in input order (expansions: 0; see below)
  uint64_t expansions = 0;           // nodes expanded by the search phase (all goals)
  uint64_t reach_visits = 0;         // nodes visited by the reachability pass
  int searches = 0;                  // 0: no goal needed a search; 1: one A* or one Dijkstra
};

class VoxelAstar {
 public:
  // Validates the config; an error if time_budget_s is set without a clock. The clock must
  // outlive the searcher.
  static common::Result<VoxelAstar> create(const VoxelAstarConfig& config,
                                           const common::Clock* clock = nullptr);

  VoxelAstar(VoxelAstar&&) = default;
  VoxelAstar& operator=(VoxelAstar&&) = default;
  VoxelAstar(const VoxelAstar&) = delete;
  VoxelAstar& operator=(const VoxelAstar&) = delete;

  // Errors: non-finite start/goal/clearance, bounds empty after clipping to the map, start or
  // goal voxel outside the bounds, a node box of more than 2^31 nodes.
  common::Result<AstarResult> search(const mapping::VoxelMap& map, const AstarRequest& request);

  // All goals at once (see header). Errors: as search() for the start and every goal.
  common::Result<MultiGoalResult> search_many(const mapping::VoxelMap& map,
                                              const MultiGoalRequest& request);

  // Grid step in voxels for this map: max(1, round(grid_step_m / resolution)).
  int step_voxels(const mapping::VoxelMap& map) const;
  const VoxelAstarConfig& config() const { return config_; }

 private:
  VoxelAstar(const VoxelAstarConfig& config, const common::Clock* clock)
      : config_(config), clock_(clock) {}

  struct HeapEntry {
    double f;
    double g;
    int32_t node;
  };
  // Max-heap order for std::push_heap: "a < b" means a is popped after b; pops the smallest
  // f, then the largest g, then the smallest node index.
  struct HeapLess {
    bool operator()(const HeapEntry& a, const HeapEntry& b) const {
      if (a.f != b.f) return a.f > b.f;
      if (a.g != b.g) return a.g < b.g;
      return a.node > b.node;
    }
  };

  VoxelAstarConfig config_;
  const common::Clock* clock_ = nullptr;
  // Scratch, indexed by the local node index inside the current node box.
  std::vector<double> g_;
  std::vector<int32_t> parent_;
  // generation_ * 4 + {kOpen, kClosed, kBlocked} for nodes seen in this search (g_ valid);
  // anything below generation_ * 4 is from an earlier search.
  std::vector<uint32_t> stamp_;
  std::vector<HeapEntry> heap_;
  uint32_t generation_ = 0;
  // search_many: traversability cache (tgen_ * 4 + {1 traversable, 2 blocked}), goal marks
  // (== tgen_ for goal nodes), BFS queue.
  std::vector<uint32_t> tcache_;
  std::vector<uint32_t> goal_mark_;
  std::vector<int32_t> queue_;
  uint32_t tgen_ = 0;

  uint32_t next_generation();
};

// True iff `voxel` is inside the map and satisfies `mode` and the clearance (no bounds test).
bool is_traversable(const mapping::VoxelMap& map, const Eigen::Vector3i& voxel, Traversable mode,
                    const std::optional<double>& min_clearance_m);

// True iff every voxel the segment a-b passes through (3-D DDA; where the segment crosses an
// edge or corner exactly, the tied axes advance together) is inside the request's bounds and
// traversable under its rule, except the voxels of request.start_m and request.goal_m
// (exempt, as in the search).
bool segment_is_clear(const mapping::VoxelMap& map, const Eigen::Vector3d& a,
                      const Eigen::Vector3d& b, const AstarRequest& rule);

// Line-of-sight pruning: from each kept point, skips ahead to the last point before the
// first one not reachable by a clear segment (segment_is_clear, with rule.start_m/goal_m =
// path front/back). Consecutive input points (search moves) are always kept reachable.
// Keeps the first and last point; paths of < 3 points are returned unchanged.
std::vector<Eigen::Vector3d> shorten_path(const mapping::VoxelMap& map,
                                          const std::vector<Eigen::Vector3d>& path,
                                          const AstarRequest& rule);

double polyline_length_m(const std::vector<Eigen::Vector3d>& path);

}  // namespace sage::planning
