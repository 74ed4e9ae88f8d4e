// Connectivity graph over the zones of a SpaceDecomposition (docs/falcon-reference.md §3).
//
//   Result<ConnectivityGraph> g = ConnectivityGraph::create(config);
//   Result<std::vector<CellId>> cells = dec.update(map, box);
//   g->update(map, dec, *cells);
//   std::optional<GraphPath> p = g->shortest_path(a, b);   // Dijkstra/A*, not BFS
//   dec.activate(map, viewpoints, g->holes());
//
// Nodes are zones (id = cell * 10 + index). Undirected edges, searched from the smaller zone
// id to the larger (the same cost is stored on both ends):
//   PORTAL   free <-> unknown zone of the same cell, over FREE + UNKNOWN in the cell box;
//   FREE     free <-> free zones of face-adjacent cells, over FREE in the union of the two
//            cell boxes (a box, since the cells are face-adjacent);
//   UNKNOWN  unknown <-> unknown zones of face-adjacent cells, over UNKNOWN in the union.
// Search: one VoxelAstar::search_many per source zone and box, to all its candidate partners
// (a breadth-first reachability pass rejects unreachable partners without a heap search;
// then one A* or one Dijkstra). Default grid: 0.3 m nodes with conservative_coarse_nodes (a
// node is open only if all its voxels are; the end segments to the zone centres must be
// clear), 27x fewer nodes than the voxel grid and no stepping over thin walls; passages
// narrower than about 0.3-0.5 m do not connect zones. astar.grid_step_m unset and
// conservative_coarse_nodes = false restore the voxel grid (the edge set and optimal grid
// costs are then those of one voxel A* per pair).
// Edge cost = PathCostModel time (entered at cruise speed, no yaw) of the line-of-sight
// shortened path (shorten_path checks every voxel); no edge when the search finds no path,
// hits a cap, or the cost exceeds max_edge_cost_s (499 s). With a deterministic cap the graph
// is deterministic.
//
// Incremental: update(map, dec, updated_cells) drops every edge touching a zone of an
// updated cell (their zone ids may now name other zones) and recomputes the edges of those
// cells with all their neighbours; edges between two non-updated cells are kept. The result
// equals a graph built from scratch (every cell updated) as long as every cell whose voxels
// changed is in updated_cells (SpaceDecomposition::update() guarantees it). The first update
// must list every cell (it sizes the graph to the decomposition).
//
// Holes: connected components (over the edges) that contain only UNKNOWN zones, e.g. the
// unknown inside a closed box, or unknown space only reachable through OCCUPIED voxels:
// nothing free leads there, so exploration cannot reach it and activation skips it.
//
// Shortest paths: A* over zones with heuristic |centre_a - centre_b| / v_max, admissible and
// consistent because every edge cost is >= its path length / v_max >= the centres' distance /
// v_max. FALCON's BFS (fewest hops) is not used. Ties: smaller zone id first.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "components/common/config_fwd.h"
#include "components/common/result.h"
#include "components/mapping/voxel_map.h"
#include "components/planning/path_cost.h"
#include "components/planning/space_decomposition.h"
#include "components/planning/voxel_astar.h"

namespace sage::planning {

enum class EdgeKind : uint8_t { kPortal, kFree, kUnknown };
std::string_view to_string(EdgeKind k);

struct GraphEdge {
  ZoneId to = 0;
  EdgeKind kind = EdgeKind::kFree;
  double cost_s = 0.0;
  bool operator==(const GraphEdge&) const = default;
};

struct GraphPath {
  double cost_s = 0.0;
  std::vector<ZoneId> zones;  // from .. to
};

struct ConnectivityGraphConfig {
  double max_edge_cost_s = 499.0;  // costlier (or unreachable) pairs get no edge
  bool shorten_paths = true;       // line-of-sight pruning before the cost model
  VoxelAstarConfig astar = [] {    // edge searches; deterministic cap only
    VoxelAstarConfig c;
    c.max_expansions = 1000000;
    c.grid_step_m = 0.3;                 // 3 voxels at 0.1 m: 27x fewer nodes than the voxel grid
    c.conservative_coarse_nodes = true;  // a node is open only if all its voxels are
    return c;
  }();
  PathCostConfig cost;
};
void declare_config(ConnectivityGraphConfig& c, common::ConfigDeclarer& d);

struct GraphUpdateStats {
  int cells = 0;              // updated cells processed
  int pairs = 0;              // zone pairs evaluated
  int searches = 0;           // A* / Dijkstra runs (unreachable pairs need none)
  int edges_added = 0;        // undirected
  uint64_t expansions = 0;    // search-phase expansions
  uint64_t reach_visits = 0;  // reachability-pass node visits
};

// Shortest path over an adjacency list indexed by zone id (Dijkstra; A* with `heuristic` if
// given, which must be admissible and consistent). nullopt if `to` is unreachable or an id
// is out of range. Exposed for tests on hand-built graphs.
std::optional<GraphPath> shortest_zone_path(const std::vector<std::vector<GraphEdge>>& adjacency,
                                            ZoneId from, ZoneId to,
                                            const std::vector<Eigen::Vector3d>* centres = nullptr,
                                            double v_max_m_s = 0.0);

class ConnectivityGraph {
 public:
  static common::Result<ConnectivityGraph> create(const ConnectivityGraphConfig& config);

  ConnectivityGraph(ConnectivityGraph&&) = default;
  ConnectivityGraph& operator=(ConnectivityGraph&&) = default;
  ConnectivityGraph(const ConnectivityGraph&) = delete;
  ConnectivityGraph& operator=(const ConnectivityGraph&) = delete;

  // Errors: a cell id out of range, a decomposition with a different cell count than the
  // previous update (rebuild the graph then), A* input errors.
  common::Result<GraphUpdateStats> update(const mapping::VoxelMap& map,
                                          const SpaceDecomposition& decomposition,
                                          const std::vector<CellId>& updated_cells);

  // Edges of a zone, sorted by `to`; empty for unknown ids.
  const std::vector<GraphEdge>& edges(ZoneId zone) const;
  size_t edge_count() const;  // undirected
  const std::vector<std::vector<GraphEdge>>& adjacency() const { return adj_; }

  std::optional<GraphPath> shortest_path(ZoneId from, ZoneId to) const;
  std::optional<double> cost(ZoneId from, ZoneId to) const;

  // Zone ids of UNKNOWN-only components, ascending.
  const std::vector<ZoneId>& holes() const { return holes_; }
  // Connected components (zone ids ascending within, components by smallest id).
  const std::vector<std::vector<ZoneId>>& components() const { return components_; }

  const ConnectivityGraphConfig& config() const { return config_; }

 private:
  ConnectivityGraph(const ConnectivityGraphConfig& config, VoxelAstar astar, PathCostModel cost)
      : config_(config), astar_(std::move(astar)), cost_(cost) {}

  // One search_many from `from` to every zone of `to`, then the shortened-path cost of each;
  // nullopt = no edge.
  common::Result<std::vector<std::optional<double>>> edge_costs(
      const mapping::VoxelMap& map, const Zone& from, const std::vector<const Zone*>& to,
      Traversable mode, const mapping::VoxelBox& bounds, GraphUpdateStats& stats);
  void recompute_components(const SpaceDecomposition& dec);

  ConnectivityGraphConfig config_;
  VoxelAstar astar_;
  PathCostModel cost_;
  std::vector<std::vector<GraphEdge>> adj_;  // by zone id
  std::vector<Eigen::Vector3d> centres_;     // by zone id (heuristic)
  std::vector<uint8_t> present_;             // by zone id: zone exists
  std::vector<ZoneId> holes_;
  std::vector<std::vector<ZoneId>> components_;
};

}  // namespace sage::planning
