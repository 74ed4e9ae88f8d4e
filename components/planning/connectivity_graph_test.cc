#include "components/planning/connectivity_graph.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "components/planning/testing/hand_built_maps.h"

namespace sage::planning {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3i;
using mapping::VoxelBox;
using mapping::VoxelMap;
using mapping::VoxelState;
using testing::fill;
using testing::fill_free;
using testing::make_map;

SpaceDecomposition make_dec(const VoxelMap& map, SpaceDecompositionConfig cfg = {}) {
  auto r = SpaceDecomposition::create(cfg, map);
  EXPECT_TRUE(r.ok()) << r.error().message;
  auto d = std::move(r).value();
  auto cells = d.rebuild(map);
  EXPECT_TRUE(cells.ok()) << cells.error().message;
  return d;
}

ConnectivityGraph make_graph(const VoxelMap& map, const SpaceDecomposition& dec,
                             ConnectivityGraphConfig cfg = {}) {
  auto r = ConnectivityGraph::create(cfg);
  EXPECT_TRUE(r.ok()) << r.error().message;
  auto g = std::move(r).value();
  std::vector<CellId> all;
  for (const Cell& c : dec.cells()) all.push_back(c.id);
  auto u = g.update(map, dec, all);
  EXPECT_TRUE(u.ok()) << u.error().message;
  return g;
}

const GraphEdge* find_edge(const ConnectivityGraph& g, ZoneId a, ZoneId b) {
  for (const GraphEdge& e : g.edges(a)) {
    if (e.to == b) return &e;
  }
  return nullptr;
}

// Fewest-hops path by BFS (FALCON's search), for comparison.
std::vector<ZoneId> bfs_path(const std::vector<std::vector<GraphEdge>>& adj, ZoneId a, ZoneId b) {
  std::vector<int64_t> parent(adj.size(), -1);
  std::deque<ZoneId> q{a};
  parent[a] = a;
  while (!q.empty()) {
    const ZoneId u = q.front();
    q.pop_front();
    for (const GraphEdge& e : adj[u]) {
      if (parent[e.to] < 0) {
        parent[e.to] = u;
        q.push_back(e.to);
      }
    }
  }
  std::vector<ZoneId> p;
  if (parent[b] < 0) return p;
  for (ZoneId z = b; z != a; z = static_cast<ZoneId>(parent[z])) p.push_back(z);
  p.push_back(a);
  std::reverse(p.begin(), p.end());
  return p;
}

// Every edge: symmetric, of the kind its zones imply, between same or face-adjacent cells,
// cost within [distance / v_max, max_edge_cost_s].
void expect_edge_properties(const ConnectivityGraph& g, const SpaceDecomposition& dec) {
  const double v = g.config().cost.v_max_m_s;
  for (ZoneId a = 0; a < g.adjacency().size(); ++a) {
    const auto& list = g.edges(a);
    if (!list.empty()) {
      ASSERT_NE(dec.zone(a), nullptr) << a;
    }
    for (size_t i = 0; i < list.size(); ++i) {
      const GraphEdge& e = list[i];
      if (i > 0) {
        EXPECT_LT(list[i - 1].to, e.to);
      }
      const Zone* za = dec.zone(a);
      const Zone* zb = dec.zone(e.to);
      ASSERT_NE(zb, nullptr);
      const GraphEdge* back = find_edge(g, e.to, a);
      ASSERT_NE(back, nullptr);
      EXPECT_EQ(back->cost_s, e.cost_s);
      EXPECT_EQ(back->kind, e.kind);
      if (za->cell == zb->cell) {
        EXPECT_EQ(e.kind, EdgeKind::kPortal);
        EXPECT_NE(za->kind, zb->kind);
      } else {
        const auto& nb = dec.cell(za->cell).neighbours;
        EXPECT_TRUE(std::binary_search(nb.begin(), nb.end(), zb->cell));
        EXPECT_EQ(za->kind, zb->kind);
        EXPECT_EQ(e.kind, za->kind == ZoneKind::kFree ? EdgeKind::kFree : EdgeKind::kUnknown);
      }
      EXPECT_GE(e.cost_s, (za->centre_m - zb->centre_m).norm() / v - 1e-9);
      EXPECT_LE(e.cost_s, g.config().max_edge_cost_s);
    }
  }
}

// Corridor (see space_decomposition_test): 4 cells, one free zone each, centres 5.0 m apart
// on a line: FREE edges of 5.0 / 2.0 = 2.5 s.
TEST(ConnectivityGraph, CorridorCostsMatchTheCostModel) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(20, 5, 3));
  fill_free(map);
  fill(map, Vector3d(0, 0, 0), Vector3d(20, 0.55, 3), VoxelState::kOccupied);
  fill(map, Vector3d(0, 4.45, 0), Vector3d(20, 5, 3), VoxelState::kOccupied);
  map.update_esdf();
  SpaceDecomposition dec = make_dec(map);
  ConnectivityGraph g = make_graph(map, dec);
  EXPECT_EQ(g.edge_count(), 3u);
  for (ZoneId a : {0u, 10u, 20u}) {
    const GraphEdge* e = find_edge(g, a, a + 10);
    ASSERT_NE(e, nullptr) << a;
    EXPECT_EQ(e->kind, EdgeKind::kFree);
    EXPECT_NEAR(e->cost_s, 2.5, 1e-9);
  }
  auto p = g.shortest_path(0, 30);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->cost_s, 7.5, 1e-9);
  EXPECT_EQ(p->zones, (std::vector<ZoneId>{0, 10, 20, 30}));
  EXPECT_NEAR(g.cost(30, 0).value(), 7.5, 1e-9);
  EXPECT_NEAR(g.cost(10, 10).value(), 0.0, 0.0);
  EXPECT_FALSE(g.cost(0, 1));  // no such zone
  EXPECT_FALSE(g.cost(0, 999));
  EXPECT_TRUE(g.holes().empty());
  EXPECT_EQ(g.components().size(), 1u);
  expect_edge_properties(g, dec);
}

// Two 5 x 5 m rooms (cells 0 and 1), wall at x in [4.85, 5.15) with a 1.2 m door at y in
// [0.3, 1.5), off the line between the zone centres (y = 2.45).
VoxelMap two_rooms(bool door_open) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(10, 5, 3));
  fill_free(map);
  fill(map, Vector3d(4.85, 0, 0), Vector3d(5.15, 5, 3), VoxelState::kOccupied);
  if (door_open) fill(map, Vector3d(4.85, 0.3, 0), Vector3d(5.15, 1.5, 3), VoxelState::kFree);
  map.update_esdf();
  return map;
}

TEST(ConnectivityGraph, TwoRoomsConnectedOnlyThroughTheDoor) {
  {
    VoxelMap map = two_rooms(true);
    SpaceDecomposition dec = make_dec(map);
    ASSERT_EQ(dec.cell(0).zones.size(), 1u);
    ASSERT_EQ(dec.cell(1).zones.size(), 1u);
    ConnectivityGraph g = make_graph(map, dec);
    const GraphEdge* e = find_edge(g, 0, 10);
    ASSERT_NE(e, nullptr);
    EXPECT_EQ(e->kind, EdgeKind::kFree);
    // At least the time to reach the door's left face and leave its right face below
    // y = 1.5, i.e. the cost is that of a path through the door.
    const Zone& a = *dec.zone(0);
    const Zone& b = *dec.zone(10);
    const double z = a.centre_m.z();
    const double through_door =
        (Vector3d(4.85, 1.5, z) - a.centre_m).norm() + (b.centre_m - Vector3d(5.15, 1.5, z)).norm();
    EXPECT_GE(e->cost_s, through_door / 2.0);
    EXPECT_GT(e->cost_s, (b.centre_m - a.centre_m).norm() / 2.0 + 0.1);
    EXPECT_LT(e->cost_s, through_door / 2.0 + 1.0);
    EXPECT_EQ(g.components().size(), 1u);
    expect_edge_properties(g, dec);
  }
  {
    VoxelMap map = two_rooms(false);
    SpaceDecomposition dec = make_dec(map);
    ConnectivityGraph g = make_graph(map, dec);
    EXPECT_EQ(g.edge_count(), 0u);
    EXPECT_FALSE(g.cost(0, 10));
    EXPECT_EQ(g.components().size(), 2u);
    EXPECT_TRUE(g.holes().empty());  // free components are never holes
  }
}

// 10 x 5 m, two cells; a closed box (walls 0.1 m, full height) at x in [3, 7], y in [1.5,
// 3.5] with an UNKNOWN interior split by the cell boundary, everything else FREE.
VoxelMap closed_box(bool with_door) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(10, 5, 3));
  fill_free(map);
  fill(map, Vector3d(3.0, 1.5, 0), Vector3d(7.0, 3.5, 3), VoxelState::kOccupied);
  fill(map, Vector3d(3.1, 1.6, 0), Vector3d(6.9, 3.4, 3), VoxelState::kUnknown);
  if (with_door) fill(map, Vector3d(3.0, 2.2, 0), Vector3d(3.1, 2.8, 2.0), VoxelState::kFree);
  map.update_esdf();
  return map;
}

TEST(ConnectivityGraph, ClosedBoxInteriorIsAHole) {
  VoxelMap map = closed_box(false);
  SpaceDecomposition dec = make_dec(map);
  ASSERT_EQ(dec.cell(0).zones.size(), 2u);
  ASSERT_EQ(dec.cell(1).zones.size(), 2u);
  ASSERT_EQ(dec.zone(1)->kind, ZoneKind::kUnknown);
  ASSERT_EQ(dec.zone(11)->kind, ZoneKind::kUnknown);
  ConnectivityGraph g = make_graph(map, dec);
  // Free zones connected around the box, the two interior halves through the unknown; no
  // portal (the walls are closed), so the unknown component is a hole: FALCON drops it from
  // the active set since it cannot be reached through known free space.
  ASSERT_NE(find_edge(g, 0, 10), nullptr);
  ASSERT_NE(find_edge(g, 1, 11), nullptr);
  EXPECT_EQ(find_edge(g, 1, 11)->kind, EdgeKind::kUnknown);
  EXPECT_EQ(find_edge(g, 0, 1), nullptr);
  EXPECT_EQ(find_edge(g, 10, 11), nullptr);
  EXPECT_EQ(g.holes(), (std::vector<ZoneId>{1, 11}));
  EXPECT_FALSE(g.cost(0, 1));
  ASSERT_TRUE(dec.activate(map, {}, g.holes()).ok());
  EXPECT_FALSE(dec.zone(1)->active);
  EXPECT_FALSE(dec.zone(11)->active);

  // A door in the left wall: a PORTAL edge in cell 0 (A* over FREE + UNKNOWN) joins the
  // interior to the free space; nothing is a hole, the far half is reached via the UNKNOWN
  // edge.
  VoxelMap open = closed_box(true);
  SpaceDecomposition dec2 = make_dec(open);
  ConnectivityGraph g2 = make_graph(open, dec2);
  const GraphEdge* portal = find_edge(g2, 0, 1);
  ASSERT_NE(portal, nullptr);
  EXPECT_EQ(portal->kind, EdgeKind::kPortal);
  EXPECT_EQ(find_edge(g2, 10, 11), nullptr);  // the right half has no door
  EXPECT_TRUE(g2.holes().empty());
  auto p = g2.shortest_path(10, 11);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->zones, (std::vector<ZoneId>{10, 0, 1, 11}));
  ASSERT_TRUE(dec2.activate(open, {}, g2.holes()).ok());
  EXPECT_TRUE(dec2.zone(11)->active);
  expect_edge_properties(g2, dec2);
}

// 10 x 10 x 5 m, 2x2 cells (A = 0, B = 1, C = 2, D = 3). A 4.2 m high wall between A and B:
// the direct A-B edge climbs over it (3 m up and down at 1 m/s), while A-C-D-B goes around
// on flat ground. Fewest hops (A, B) is not the cheapest path (A, C, D, B).
TEST(ConnectivityGraph, ShortestPathIsCheapestNotFewestHops) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(10, 10, 5));
  fill_free(map);
  fill(map, Vector3d(4.85, 0, 0), Vector3d(5.15, 5, 4.2), VoxelState::kOccupied);
  map.update_esdf();
  SpaceDecomposition dec = make_dec(map);
  for (CellId c = 0; c < 4; ++c) ASSERT_EQ(dec.cell(c).zones.size(), 1u);
  ConnectivityGraph g = make_graph(map, dec);
  const GraphEdge* ab = find_edge(g, 0, 10);
  ASSERT_NE(ab, nullptr);
  auto best = g.shortest_path(0, 10);
  ASSERT_TRUE(best);
  EXPECT_EQ(best->zones, (std::vector<ZoneId>{0, 20, 30, 10}));
  EXPECT_LT(best->cost_s, ab->cost_s);
  const double sum =
      find_edge(g, 0, 20)->cost_s + find_edge(g, 20, 30)->cost_s + find_edge(g, 30, 10)->cost_s;
  EXPECT_NEAR(best->cost_s, sum, 1e-9);
  EXPECT_EQ(bfs_path(g.adjacency(), 0, 10), (std::vector<ZoneId>{0, 10}));
  // The climb dominates the direct edge: >= 2 x 3.1 m at 1 m/s.
  EXPECT_GT(ab->cost_s, 6.2);
}

TEST(ShortestZonePath, HandBuiltGraphPrefersCheapOverFewHops) {
  // 0 -> 3 directly costs 10; 0 -> 1 -> 2 -> 3 costs 3.
  std::vector<std::vector<GraphEdge>> adj(4);
  auto link = [&](ZoneId a, ZoneId b, double c) {
    adj[a].push_back({b, EdgeKind::kFree, c});
    adj[b].push_back({a, EdgeKind::kFree, c});
  };
  link(0, 3, 10.0);
  link(0, 1, 1.0);
  link(1, 2, 1.0);
  link(2, 3, 1.0);
  auto p = shortest_zone_path(adj, 0, 3);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->zones, (std::vector<ZoneId>{0, 1, 2, 3}));
  EXPECT_DOUBLE_EQ(p->cost_s, 3.0);
  EXPECT_EQ(bfs_path(adj, 0, 3), (std::vector<ZoneId>{0, 3}));
  EXPECT_FALSE(shortest_zone_path(adj, 0, 4));
  std::vector<std::vector<GraphEdge>> split(2);
  EXPECT_FALSE(shortest_zone_path(split, 0, 1));
}

TEST(ShortestZonePath, MatchesFloydWarshallOnRandomGraphs) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const size_t n = 2 + rng() % 25;
    std::vector<Vector3d> centres(n);
    for (auto& c : centres) c = Vector3d(u01(rng), u01(rng), u01(rng)) * 20.0;
    const double v = 2.0;
    std::vector<std::vector<GraphEdge>> adj(n);
    const double inf = std::numeric_limits<double>::infinity();
    std::vector<std::vector<double>> d(n, std::vector<double>(n, inf));
    for (size_t i = 0; i < n; ++i) d[i][i] = 0.0;
    const double density = u01(rng) * 0.4;
    for (ZoneId a = 0; a < n; ++a) {
      for (ZoneId b = a + 1; b < n; ++b) {
        if (u01(rng) > density) continue;
        // Admissible for the Euclidean / v heuristic: cost >= distance / v.
        const double c = (centres[a] - centres[b]).norm() / v * (1.0 + 2.0 * u01(rng));
        adj[a].push_back({b, EdgeKind::kFree, c});
        adj[b].push_back({a, EdgeKind::kFree, c});
        d[a][b] = d[b][a] = std::min(d[a][b], c);
      }
    }
    for (size_t k = 0; k < n; ++k) {
      for (size_t i = 0; i < n; ++i) {
        for (size_t j = 0; j < n; ++j) d[i][j] = std::min(d[i][j], d[i][k] + d[k][j]);
      }
    }
    for (ZoneId a = 0; a < n; ++a) {
      for (ZoneId b = 0; b < n; ++b) {
        for (bool heuristic : {false, true}) {
          auto p = heuristic ? shortest_zone_path(adj, a, b, &centres, v)
                             : shortest_zone_path(adj, a, b);
          ASSERT_EQ(p.has_value(), std::isfinite(d[a][b]));
          if (!p) continue;
          EXPECT_NEAR(p->cost_s, d[a][b], 1e-9);
          // The returned zone sequence realises the cost.
          double sum = 0.0;
          for (size_t i = 1; i < p->zones.size(); ++i) {
            double best = inf;
            for (const GraphEdge& e : adj[p->zones[i - 1]]) {
              if (e.to == p->zones[i]) best = std::min(best, e.cost_s);
            }
            sum += best;
          }
          EXPECT_NEAR(sum, p->cost_s, 1e-9);
        }
      }
    }
  }
}

void run_incremental(bool two_d, uint32_t seed) {
  const testing::ScanSequence seq = testing::make_scan_sequence(seed, 16.0, 9.0, 5, 6);
  VoxelMap map = std::move(VoxelMap::create(seq.map_config)).value();
  SpaceDecompositionConfig dcfg;
  dcfg.two_d = two_d;
  SpaceDecomposition dec = make_dec(map, dcfg);
  ConnectivityGraph inc = make_graph(map, dec);
  int partial = 0;
  for (size_t f = 0; f < seq.frames.size(); ++f) {
    auto box = map.integrate_depth(seq.frames[f], seq.K, seq.poses[f]);
    ASSERT_TRUE(box.ok());
    map.update_esdf();
    auto cells = dec.update(map, box.value());
    ASSERT_TRUE(cells.ok());
    if (cells->size() < dec.cells().size()) ++partial;
    auto u = inc.update(map, dec, cells.value());
    ASSERT_TRUE(u.ok()) << u.error().message;
    SpaceDecomposition dec_scratch = make_dec(map, dcfg);
    ConnectivityGraph scratch = make_graph(map, dec_scratch);
    ASSERT_EQ(inc.adjacency().size(), scratch.adjacency().size());
    for (ZoneId z = 0; z < inc.adjacency().size(); ++z) {
      EXPECT_EQ(inc.edges(z), scratch.edges(z)) << "frame " << f << " zone " << z;
    }
    EXPECT_EQ(inc.holes(), scratch.holes()) << "frame " << f;
    EXPECT_EQ(inc.components(), scratch.components()) << "frame " << f;
    expect_edge_properties(inc, dec);
  }
  EXPECT_GT(partial, 0);
  EXPECT_GT(inc.edge_count(), 0u);
}

TEST(ConnectivityGraph, IncrementalEqualsFromScratch2D) {
  for (uint32_t seed : {21u, 22u}) run_incremental(true, seed);
}

TEST(ConnectivityGraph, IncrementalEqualsFromScratch3D) { run_incremental(false, 23u); }

// Oracle: the graph's edges against one independent VoxelAstar::search per zone pair (the
// pre-search_many implementation) with the same A* config, on scanned random rooms.
void expect_matches_per_pair_astar(const ConnectivityGraphConfig& cfg, uint32_t seed,
                                   int& edges_checked, int& pairs_without_edge) {
  const testing::ScanSequence seq = testing::make_scan_sequence(seed, 11.0, 7.0, 6, 4);
  VoxelMap map = std::move(VoxelMap::create(seq.map_config)).value();
  auto astar = VoxelAstar::create(cfg.astar);
  ASSERT_TRUE(astar.ok());
  auto cost = PathCostModel::create(cfg.cost);
  ASSERT_TRUE(cost.ok());
  for (size_t f = 0; f < seq.frames.size(); ++f) {
    ASSERT_TRUE(map.integrate_depth(seq.frames[f], seq.K, seq.poses[f]).ok());
    map.update_esdf();
    SpaceDecomposition dec = make_dec(map);
    ConnectivityGraph g = make_graph(map, dec, cfg);
    const auto check = [&](const Zone& a, const Zone& b, Traversable mode, const VoxelBox& box) {
      AstarRequest req;
      req.start_m = a.centre_m;
      req.goal_m = b.centre_m;
      req.mode = mode;
      req.bounds = box;
      auto r = astar->search(map, req);
      ASSERT_TRUE(r.ok());
      std::optional<double> want;
      if (r->found()) {
        auto c = cost->evaluate(shorten_path(map, r->path, req));
        ASSERT_TRUE(c.ok());
        if (c->total_s <= cfg.max_edge_cost_s) want = c->total_s;
      }
      const GraphEdge* e = find_edge(g, a.id, b.id);
      ASSERT_EQ(e != nullptr, want.has_value()) << "frame " << f << " " << a.id << "-" << b.id;
      if (!want) {
        ++pairs_without_edge;
        return;
      }
      ++edges_checked;
      // The same optimal grid cost; the path may differ between equal-cost alternatives, so
      // the shortened path's time may too (a little).
      EXPECT_NEAR(e->cost_s, *want, 0.05 * *want) << "frame " << f << " " << a.id << "-" << b.id;
    };
    for (const Cell& c : dec.cells()) {
      for (int fi = 0; fi < c.free_zone_count; ++fi) {
        for (size_t ui = static_cast<size_t>(c.free_zone_count); ui < c.zones.size(); ++ui) {
          check(c.zones[static_cast<size_t>(fi)], c.zones[ui], Traversable::kFreeOrUnknown, c.box);
        }
      }
      for (CellId nb : c.neighbours) {
        if (nb < c.id) continue;
        VoxelBox box = c.box;
        box.expand(dec.cell(nb).box);
        for (const Zone& a : c.zones) {
          for (const Zone& b : dec.cell(nb).zones) {
            if (a.kind != b.kind) continue;
            check(a, b, a.kind == ZoneKind::kFree ? Traversable::kFree : Traversable::kUnknown,
                  box);
          }
        }
      }
    }
  }
}

TEST(ConnectivityGraph, MatchesPerPairAstarOracle) {
  int edges = 0, none = 0;
  ConnectivityGraphConfig coarse;  // defaults: 0.3 m conservative grid
  for (uint32_t seed : {31u, 32u}) expect_matches_per_pair_astar(coarse, seed, edges, none);
  ConnectivityGraphConfig fine;  // the voxel grid, centre rule (the old default)
  fine.astar.grid_step_m.reset();
  fine.astar.conservative_coarse_nodes = false;
  expect_matches_per_pair_astar(fine, 33u, edges, none);
  EXPECT_GT(edges, 30);
  EXPECT_GT(none, 3);
}

TEST(ConnectivityGraph, Errors) {
  VoxelMap map = two_rooms(true);
  SpaceDecomposition dec = make_dec(map);
  auto g = ConnectivityGraph::create(ConnectivityGraphConfig{});
  ASSERT_TRUE(g.ok());
  EXPECT_FALSE(g->update(map, dec, {99}).ok());
  ASSERT_TRUE(g->update(map, dec, {0, 1}).ok());
  VoxelMap big = make_map(Vector3d(0, 0, 0), Vector3d(20, 5, 3));
  SpaceDecomposition other = make_dec(big);
  EXPECT_FALSE(g->update(big, other, {0}).ok());  // different cell count
  ConnectivityGraphConfig bad;
  bad.max_edge_cost_s = 0.0;
  EXPECT_FALSE(ConnectivityGraph::create(bad).ok());
  EXPECT_TRUE(g->edges(12345).empty());
}

TEST(ConnectivityGraph, MaxEdgeCostRemovesEdges) {
  VoxelMap map = two_rooms(true);
  SpaceDecomposition dec = make_dec(map);
  ConnectivityGraphConfig cfg;
  cfg.max_edge_cost_s = 1.0;  // the door edge costs more
  ConnectivityGraph g = make_graph(map, dec, cfg);
  EXPECT_EQ(g.edge_count(), 0u);
  // A* expansion cap: no edge either (deterministic).
  ConnectivityGraphConfig capped;
  capped.astar.max_expansions = 10;
  ConnectivityGraph g2 = make_graph(map, dec, capped);
  EXPECT_EQ(g2.edge_count(), 0u);
}

}  // namespace
}  // namespace sage::planning
