#include "components/planning/voxel_astar.h"

#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "components/common/clock.h"
#include "components/planning/testing/hand_built_maps.h"
#include "components/planning/testing/reference_voxel_astar.h"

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

VoxelAstar make_astar(VoxelAstarConfig cfg = {}, const common::Clock* clock = nullptr) {
  auto r = VoxelAstar::create(cfg, clock);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return std::move(r).value();
}

// A clock whose time advances by 1 ms on every read (deterministic time-budget tests).
class SteppingClock final : public common::Clock {
 public:
  common::Time now() const override {
    t_ += common::Duration::from_milliseconds(1);
    ++reads_;
    return t_;
  }
  bool wait_until(common::Time, common::Duration) const override { return false; }
  void interrupt() override {}
  int reads() const { return reads_; }

 private:
  mutable common::Time t_;
  mutable int reads_ = 0;
};

// The node (step s) containing voxel v.
Vector3i node_of(const Vector3i& v, int s) {
  Vector3i n;
  for (int a = 0; a < 3; ++a) n[a] = static_cast<int>(std::floor(static_cast<double>(v[a]) / s));
  return n;
}

// Checks a found path: interior points are traversable node centres inside the bounds,
// consecutive nodes are 26-neighbours, and the node-centre cost equals grid_cost_m.
void expect_valid_path(const VoxelMap& map, const AstarRequest& req, const AstarResult& r, int s) {
  ASSERT_TRUE(r.found());
  ASSERT_GE(r.path.size(), 2u);
  EXPECT_EQ(r.path.front(), req.start_m);
  EXPECT_EQ(r.path.back(), req.goal_m);
  std::vector<Vector3i> nodes{node_of(map.voxel_of(req.start_m), s)};
  for (size_t i = 1; i + 1 < r.path.size(); ++i) {
    const Vector3i v = map.voxel_of(r.path[i]);
    EXPECT_TRUE(map.center_of(v).isApprox(r.path[i]));
    EXPECT_TRUE(is_traversable(map, v, req.mode, req.min_clearance_m));
    if (req.bounds) {
      EXPECT_TRUE(req.bounds->contains(v));
    }
    nodes.push_back(node_of(v, s));
  }
  const Vector3i goal_node = node_of(map.voxel_of(req.goal_m), s);
  if (nodes.back() != goal_node) nodes.push_back(goal_node);
  double cost = 0.0;
  for (size_t i = 1; i < nodes.size(); ++i) {
    const Vector3i d = nodes[i] - nodes[i - 1];
    EXPECT_LE(d.cwiseAbs().maxCoeff(), 1);
    EXPECT_GE(d.cwiseAbs().maxCoeff(), 1);
    cost += s * map.resolution_m() * std::sqrt(static_cast<double>(d.squaredNorm()));
  }
  EXPECT_NEAR(cost, r.grid_cost_m, 1e-9);
  EXPECT_NEAR(polyline_length_m(r.path), r.length_m, 1e-12);
}

TEST(VoxelAstar, MatchesDijkstraOracleOnRandomGrids) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  int found = 0;
  int no_path = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Vector3i n(4 + static_cast<int>(rng() % 12), 4 + static_cast<int>(rng() % 12),
                     1 + static_cast<int>(rng() % 6));
    VoxelMap map = make_map(Vector3d::Zero(), n.cast<double>() * 0.1);
    const double p_occ = 0.1 + 0.35 * u01(rng);
    const double p_unk = 0.3 * u01(rng);
    for (int k = 0; k < n.z(); ++k) {
      for (int j = 0; j < n.y(); ++j) {
        for (int i = 0; i < n.x(); ++i) {
          const double x = u01(rng);
          map.set_state(Vector3i(i, j, k), x < p_occ           ? VoxelState::kOccupied
                                           : x < p_occ + p_unk ? VoxelState::kUnknown
                                                               : VoxelState::kFree);
        }
      }
    }
    map.update_esdf();
    VoxelAstarConfig cfg;
    const int s = 1 + static_cast<int>(rng() % 3);
    if (s > 1) cfg.grid_step_m = 0.1 * s;
    VoxelAstar astar = make_astar(cfg);
    ASSERT_EQ(astar.step_voxels(map), s);
    AstarRequest req;
    req.mode = static_cast<Traversable>(rng() % 3);
    if (rng() % 3 == 0) req.min_clearance_m = 0.1 + 0.1 * static_cast<double>(rng() % 2);
    if (rng() % 2 == 0) {
      VoxelBox b;
      for (int a = 0; a < 3; ++a) {
        const int lo = static_cast<int>(rng() % static_cast<unsigned>(n[a]));
        const int hi = static_cast<int>(rng() % static_cast<unsigned>(n[a]));
        b.min[a] = std::min(lo, hi) - static_cast<int>(rng() % 2);  // may stick out of the map
        b.max[a] = std::max(lo, hi);
      }
      req.bounds = b;
    }
    const VoxelBox clip = [&] {
      VoxelBox c;
      c.min = Vector3i::Zero();
      c.max = n - Vector3i::Ones();
      if (req.bounds) {
        c.min = c.min.cwiseMax(req.bounds->min);
        c.max = c.max.cwiseMin(req.bounds->max);
      }
      return c;
    }();
    auto random_point = [&] {
      Vector3d p;
      for (int a = 0; a < 3; ++a) {
        p[a] = 0.1 * (clip.min[a] + u01(rng) * (clip.max[a] - clip.min[a] + 1 - 1e-6));
      }
      return p;
    };
    req.start_m = random_point();
    req.goal_m = random_point();
    auto r = astar.search(map, req);
    ASSERT_TRUE(r.ok()) << r.error().message;
    const testing::OracleResult o = testing::brute_force_dijkstra(map, req, s);
    ASSERT_EQ(r->found(), o.found) << "trial " << trial;
    if (o.found) {
      ++found;
      EXPECT_NEAR(r->grid_cost_m, o.cost_m, 1e-9) << "trial " << trial;
      expect_valid_path(map, req, r.value(), s);
    } else {
      ++no_path;
      EXPECT_EQ(r->status, AstarStatus::kNoPath);
      EXPECT_TRUE(r->path.empty());
      EXPECT_TRUE(std::isinf(r->length_m));
    }
    // Same instance, second search: scratch reuse must not change the answer.
    auto again = astar.search(map, req);
    ASSERT_TRUE(again.ok());
    EXPECT_EQ(again->path, r->path);
    EXPECT_EQ(again->expansions, r->expansions);
  }
  // Both outcomes are exercised.
  EXPECT_GT(found, 50);
  EXPECT_GT(no_path, 20);
}

TEST(VoxelAstar, StraightCorridor) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(6, 1, 1));
  fill(map, Vector3d(0, 0, 0), Vector3d(6, 1, 1), VoxelState::kOccupied);
  fill(map, Vector3d(0, 0.3, 0.3), Vector3d(6, 0.7, 0.7), VoxelState::kFree);
  VoxelAstar astar = make_astar();
  AstarRequest req;
  req.start_m = Vector3d(0.55, 0.55, 0.55);
  req.goal_m = Vector3d(5.45, 0.55, 0.55);
  auto r = astar.search(map, req);
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(r->found());
  EXPECT_NEAR(r->grid_cost_m, 4.9, 1e-9);
  EXPECT_NEAR(r->length_m, 4.9, 1e-9);
  const auto s = shorten_path(map, r->path, req);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s.front(), req.start_m);
  EXPECT_EQ(s.back(), req.goal_m);
  // The straight corridor is the optimum, so the heuristic is exact: no detour expanded.
  EXPECT_LE(r->expansions, 60u);
}

// A 2-D room split by a wall along x = 3 with a door at y in [3.0, 3.6).
VoxelMap wall_with_door(bool door_open) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(6, 6, 0.3));
  fill_free(map);
  fill(map, Vector3d(2.9, 0, 0), Vector3d(3.1, 6, 0.3), VoxelState::kOccupied);
  if (door_open) fill(map, Vector3d(2.9, 3.0, 0), Vector3d(3.1, 3.6, 0.3), VoxelState::kFree);
  map.update_esdf();
  return map;
}

TEST(VoxelAstar, WallWithDoorPathGoesThroughTheDoor) {
  VoxelMap map = wall_with_door(true);
  VoxelAstar astar = make_astar();
  AstarRequest req;
  req.start_m = Vector3d(1.05, 1.05, 0.15);
  req.goal_m = Vector3d(5.05, 1.05, 0.15);
  auto r = astar.search(map, req);
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(r->found());
  bool through_door = false;
  for (const Vector3d& p : r->path) {
    if (p.x() > 2.9 && p.x() < 3.1) {
      EXPECT_GE(p.y(), 3.0);
      EXPECT_LT(p.y(), 3.6);
      through_door = true;
    }
  }
  EXPECT_TRUE(through_door);
  const auto oracle = testing::brute_force_dijkstra(map, req, 1);
  EXPECT_NEAR(r->grid_cost_m, oracle.cost_m, 1e-9);

  // Shortened: few points, every segment clear, not longer.
  const auto s = shorten_path(map, r->path, req);
  EXPECT_LE(s.size(), 5u);
  EXPECT_GE(s.size(), 3u);
  EXPECT_LE(polyline_length_m(s), r->length_m + 1e-9);
  AstarRequest rule = req;
  for (size_t i = 1; i < s.size(); ++i) EXPECT_TRUE(segment_is_clear(map, s[i - 1], s[i], rule));
  EXPECT_FALSE(segment_is_clear(map, req.start_m, req.goal_m, rule));

  // Door closed: no path, and the whole reachable half is explored.
  VoxelMap closed = wall_with_door(false);
  auto none = astar.search(closed, req);
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->status, AstarStatus::kNoPath);
  EXPECT_TRUE(std::isinf(none->length_m));
  EXPECT_FALSE(none->fallback);
  EXPECT_EQ(none->expansions, static_cast<uint64_t>(29 * 60 * 3));
}

TEST(VoxelAstar, ClosedBoxHasNoPathInAnyMode) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(2, 2, 2));
  fill_free(map);
  fill(map, Vector3d(0.5, 0.5, 0.5), Vector3d(1.5, 1.5, 1.5), VoxelState::kOccupied);
  fill(map, Vector3d(0.6, 0.6, 0.6), Vector3d(1.4, 1.4, 1.4), VoxelState::kUnknown);
  map.update_esdf();
  VoxelAstar astar = make_astar();
  for (Traversable mode :
       {Traversable::kFree, Traversable::kFreeOrUnknown, Traversable::kUnknown}) {
    AstarRequest req;
    req.mode = mode;
    req.start_m = Vector3d(1.0, 1.0, 1.0);  // inside (UNKNOWN)
    req.goal_m = Vector3d(0.15, 0.15, 0.15);
    auto r = astar.search(map, req);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r->status, AstarStatus::kNoPath) << to_string(mode);
  }
}

TEST(VoxelAstar, ModesAndClearance) {
  // FREE strip at y < 1, UNKNOWN strip at y >= 1; a wall with a 0.3 m gap in the FREE strip.
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(4, 2, 0.1));
  fill(map, Vector3d(0, 0, 0), Vector3d(4, 1, 0.1), VoxelState::kFree);
  fill(map, Vector3d(1.9, 0.3, 0), Vector3d(2.1, 1.0, 0.1), VoxelState::kOccupied);
  map.update_esdf();
  VoxelAstar astar = make_astar();
  AstarRequest req;
  req.start_m = Vector3d(0.55, 0.55, 0.05);
  req.goal_m = Vector3d(3.55, 0.55, 0.05);
  auto free_path = astar.search(map, req);
  ASSERT_TRUE(free_path.ok());
  ASSERT_TRUE(free_path->found());
  for (const Vector3d& p : free_path->path) EXPECT_LT(p.y(), 1.0);

  // Clearance 0.35 m: in the 0.3 m gap (voxel centres y = 0.05..0.25, wall centres from
  // y = 0.35) every voxel is <= 0.3 m from the wall.
  req.min_clearance_m = 0.35;
  auto tight = astar.search(map, req);
  ASSERT_TRUE(tight.ok());
  EXPECT_EQ(tight->status, AstarStatus::kNoPath);

  // FREE+UNKNOWN: around the wall through the unknown strip.
  req.min_clearance_m.reset();
  req.mode = Traversable::kFreeOrUnknown;
  req.start_m = Vector3d(1.55, 0.65, 0.05);
  req.goal_m = Vector3d(2.45, 0.65, 0.05);
  auto mixed = astar.search(map, req);
  ASSERT_TRUE(mixed.ok());
  ASSERT_TRUE(mixed->found());
  EXPECT_NEAR(mixed->grid_cost_m, testing::brute_force_dijkstra(map, req, 1).cost_m, 1e-9);

  // UNKNOWN only: start and goal in the unknown strip.
  req.mode = Traversable::kUnknown;
  req.start_m = Vector3d(0.15, 1.55, 0.05);
  req.goal_m = Vector3d(3.85, 1.55, 0.05);
  auto unk = astar.search(map, req);
  ASSERT_TRUE(unk.ok());
  ASSERT_TRUE(unk->found());
  EXPECT_NEAR(unk->grid_cost_m, 3.7, 1e-9);
  for (const Vector3d& p : unk->path) EXPECT_GE(p.y(), 1.0);
}

TEST(VoxelAstar, CoarseGridUsesCentreVoxelRule) {
  // 1.0 m grid (s = 10): a single OCCUPIED voxel at a node's centre voxel blocks the node.
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(3, 1, 0.1));
  fill_free(map);
  map.set_state(Vector3i(15, 5, 0), VoxelState::kOccupied);  // centre voxel of node (1, 0, 0)
  map.update_esdf();
  VoxelAstarConfig cfg;
  cfg.grid_step_m = 1.0;
  VoxelAstar astar = make_astar(cfg);
  ASSERT_EQ(astar.step_voxels(map), 10);
  AstarRequest req;
  req.start_m = Vector3d(0.5, 0.5, 0.05);
  req.goal_m = Vector3d(2.5, 0.5, 0.05);
  auto r = astar.search(map, req);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->status, AstarStatus::kNoPath);  // the map is 1 node wide in y and z

  map.set_state(Vector3i(15, 5, 0), VoxelState::kFree);
  map.set_state(Vector3i(12, 5, 0), VoxelState::kOccupied);  // not a centre voxel: ignored
  auto r2 = astar.search(map, req);
  ASSERT_TRUE(r2.ok());
  ASSERT_TRUE(r2->found());
  ASSERT_EQ(r2->path.size(), 3u);
  EXPECT_TRUE(r2->path[1].isApprox(Vector3d(1.55, 0.55, 0.05)));
  EXPECT_NEAR(r2->grid_cost_m, 2.0, 1e-12);
}

// Brute-force check of the conservative node rule: every voxel of the node inside the
// bounds is traversable.
bool node_all_traversable(const VoxelMap& map, const Vector3i& node, int s, const VoxelBox& clip,
                          Traversable mode, const std::optional<double>& clearance) {
  for (int z = node.z() * s; z < node.z() * s + s; ++z) {
    for (int y = node.y() * s; y < node.y() * s + s; ++y) {
      for (int x = node.x() * s; x < node.x() * s + s; ++x) {
        const Vector3i v(x, y, z);
        if (clip.contains(v) && !is_traversable(map, v, mode, clearance)) return false;
      }
    }
  }
  return true;
}

TEST(VoxelAstar, SearchManyMatchesPerGoalSearchOnRandomGrids) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  int found = 0, no_path = 0, dijkstra = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Vector3i n(6 + static_cast<int>(rng() % 14), 6 + static_cast<int>(rng() % 14),
                     1 + static_cast<int>(rng() % 6));
    VoxelMap map = make_map(Vector3d::Zero(), n.cast<double>() * 0.1);
    const double p_occ = 0.05 + 0.3 * u01(rng);
    const double p_unk = 0.2 * u01(rng);
    for (int k = 0; k < n.z(); ++k) {
      for (int j = 0; j < n.y(); ++j) {
        for (int i = 0; i < n.x(); ++i) {
          const double x = u01(rng);
          map.set_state(Vector3i(i, j, k), x < p_occ           ? VoxelState::kOccupied
                                           : x < p_occ + p_unk ? VoxelState::kUnknown
                                                               : VoxelState::kFree);
        }
      }
    }
    map.update_esdf();
    VoxelAstarConfig cfg;
    const int s = 1 + static_cast<int>(rng() % 3);
    if (s > 1) cfg.grid_step_m = 0.1 * s;
    cfg.conservative_coarse_nodes = rng() % 2 == 0;
    VoxelAstar many = make_astar(cfg);
    VoxelAstar single = make_astar(cfg);
    MultiGoalRequest req;
    req.mode = static_cast<Traversable>(rng() % 3);
    if (rng() % 4 == 0) req.min_clearance_m = 0.1;
    VoxelBox clip;
    clip.min = Vector3i::Zero();
    clip.max = n - Vector3i::Ones();
    if (rng() % 2 == 0) {
      clip.min.x() = static_cast<int>(rng() % 3);
      clip.max.y() = n.y() - 1 - static_cast<int>(rng() % 3);
      req.bounds = clip;
    }
    auto random_point = [&] {
      Vector3d p;
      for (int a = 0; a < 3; ++a) {
        p[a] = 0.1 * (clip.min[a] + u01(rng) * (clip.max[a] - clip.min[a] + 1 - 1e-6));
      }
      return p;
    };
    req.start_m = random_point();
    const int goals = 1 + static_cast<int>(rng() % 6);
    for (int g = 0; g < goals; ++g) req.goals_m.push_back(random_point());
    if (rng() % 5 == 0) req.goals_m.push_back(req.goals_m.front());  // duplicate goal
    auto r = many.search_many(map, req);
    ASSERT_TRUE(r.ok()) << r.error().message;
    ASSERT_EQ(r->results.size(), req.goals_m.size());
    int reachable = 0;
    for (size_t i = 0; i < req.goals_m.size(); ++i) {
      const AstarRequest one = req.request_for(i);
      auto o = single.search(map, one);
      ASSERT_TRUE(o.ok());
      const AstarResult& m = r->results[i];
      ASSERT_EQ(m.found(), o->found()) << "trial " << trial << " goal " << i;
      if (!o->found()) {
        ++no_path;
        EXPECT_EQ(m.status, AstarStatus::kNoPath);
        continue;
      }
      ++found;
      ++reachable;
      EXPECT_NEAR(m.grid_cost_m, o->grid_cost_m, 1e-9) << "trial " << trial << " goal " << i;
      ASSERT_GE(m.path.size(), 2u);
      EXPECT_EQ(m.path.front(), req.start_m);
      EXPECT_EQ(m.path.back(), req.goals_m[i]);
      EXPECT_NEAR(polyline_length_m(m.path), m.length_m, 1e-12);
      for (size_t q = 1; q + 1 < m.path.size(); ++q) {
        const Vector3i v = map.voxel_of(m.path[q]);
        EXPECT_TRUE(clip.contains(v));
        EXPECT_TRUE(is_traversable(map, v, req.mode, req.min_clearance_m));
        if (cfg.conservative_coarse_nodes) {
          EXPECT_TRUE(
              node_all_traversable(map, node_of(v, s), s, clip, req.mode, req.min_clearance_m));
        }
      }
      // Conservative coarse grid: the end segments are clear.
      if (cfg.conservative_coarse_nodes && s > 1) {
        EXPECT_TRUE(segment_is_clear(map, m.path[0], m.path[1], one));
        EXPECT_TRUE(segment_is_clear(map, m.path[m.path.size() - 2], m.path.back(), one));
      }
    }
    if (reachable >= 2) ++dijkstra;
    // Deterministic: a second call gives the same paths.
    auto again = many.search_many(map, req);
    ASSERT_TRUE(again.ok());
    for (size_t i = 0; i < req.goals_m.size(); ++i) {
      EXPECT_EQ(again->results[i].path, r->results[i].path);
    }
    EXPECT_EQ(again->expansions, r->expansions);
    EXPECT_EQ(again->reach_visits, r->reach_visits);
  }
  EXPECT_GT(found, 100);
  EXPECT_GT(no_path, 50);
  EXPECT_GT(dijkstra, 20);
}

TEST(VoxelAstar, ConservativeCoarseNodesDoNotStepOverThinWalls) {
  // A one-voxel wall across a 3 x 1.2 m corridor at x = 1.5 m (voxel 15, not a centre voxel of
  // the 0.3 m grid: 3I + 1): the centre rule steps over it, the conservative rule does not.
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(3, 1.2, 0.3));
  fill_free(map);
  fill(map, Vector3d(1.5, 0, 0), Vector3d(1.6, 1.2, 0.3), VoxelState::kOccupied);
  map.update_esdf();
  VoxelAstarConfig cfg;
  cfg.grid_step_m = 0.3;
  AstarRequest req;
  req.start_m = Vector3d(0.45, 0.45, 0.15);
  req.goal_m = Vector3d(2.55, 0.45, 0.15);
  VoxelAstar centre = make_astar(cfg);
  auto a = centre.search(map, req);
  ASSERT_TRUE(a.ok());
  EXPECT_TRUE(a->found());  // through the wall: the known weakness of the centre rule
  cfg.conservative_coarse_nodes = true;
  VoxelAstar cons = make_astar(cfg);
  auto b = cons.search(map, req);
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->status, AstarStatus::kNoPath);
  MultiGoalRequest mreq;
  mreq.start_m = req.start_m;
  mreq.goals_m = {req.goal_m, Vector3d(2.85, 1.05, 0.15)};
  auto m = cons.search_many(map, mreq);
  ASSERT_TRUE(m.ok());
  EXPECT_FALSE(m->results[0].found());
  EXPECT_FALSE(m->results[1].found());
  EXPECT_EQ(m->searches, 0);  // rejected by the reachability pass alone
  // A 0.6 m door (y 0.3 - 0.9): found, and every path segment is clear at voxel level.
  fill(map, Vector3d(1.5, 0.3, 0), Vector3d(1.6, 0.9, 0.3), VoxelState::kFree);
  map.update_esdf();
  auto c = cons.search(map, req);
  ASSERT_TRUE(c.ok());
  ASSERT_TRUE(c->found());
  for (size_t i = 1; i < c->path.size(); ++i) {
    EXPECT_TRUE(segment_is_clear(map, c->path[i - 1], c->path[i], req)) << i;
  }
  // A viewpoint walled into a one-voxel-thick pocket whose node touches free nodes outside:
  // the node is accepted as an endpoint, but the segment into it is not clear.
  VoxelMap pocket = make_map(Vector3d(0, 0, 0), Vector3d(1.5, 1.5, 0.3));
  fill_free(pocket);
  fill(pocket, Vector3d(0.0, 0.0, 0), Vector3d(0.6, 0.6, 0.3), VoxelState::kOccupied);
  fill(pocket, Vector3d(0.1, 0.1, 0), Vector3d(0.5, 0.5, 0.3), VoxelState::kFree);
  pocket.update_esdf();
  AstarRequest p;
  p.start_m = Vector3d(1.2, 1.2, 0.15);
  p.goal_m = Vector3d(0.35, 0.35, 0.15);
  auto pr = cons.search(pocket, p);
  ASSERT_TRUE(pr.ok());
  EXPECT_EQ(pr->status, AstarStatus::kNoPath);
  MultiGoalRequest pm;
  pm.start_m = p.start_m;
  pm.goals_m = {p.goal_m, Vector3d(1.0, 0.2, 0.15)};
  auto pmr = cons.search_many(pocket, pm);
  ASSERT_TRUE(pmr.ok());
  EXPECT_FALSE(pmr->results[0].found());
  EXPECT_TRUE(pmr->results[1].found());
}

TEST(VoxelAstar, ExpansionCapIsDeterministicWithFallback) {
  VoxelMap map = wall_with_door(true);
  VoxelAstarConfig cfg;
  cfg.max_expansions = 100;
  VoxelAstar astar = make_astar(cfg);
  AstarRequest req;
  req.start_m = Vector3d(1.05, 1.05, 0.15);
  req.goal_m = Vector3d(5.05, 1.05, 0.15);
  auto r = astar.search(map, req);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->status, AstarStatus::kExpansionCap);
  EXPECT_TRUE(r->fallback);
  EXPECT_EQ(r->expansions, 100u);
  ASSERT_EQ(r->path.size(), 2u);
  const double euclid = (req.goal_m - req.start_m).norm();
  EXPECT_GE(r->length_m, euclid);
  // The fallback is a lower bound of the true grid cost.
  const double truth = testing::brute_force_dijkstra(map, req, 1).cost_m;
  EXPECT_LE(r->length_m, truth + 1e-9);
  auto again = astar.search(map, req);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->length_m, r->length_m);
  EXPECT_EQ(again->expansions, r->expansions);
}

TEST(VoxelAstar, TimeBudgetThroughInjectedClock) {
  VoxelMap map = wall_with_door(true);
  SteppingClock clock;
  VoxelAstarConfig cfg;
  cfg.time_budget_s = 0.010;  // 10 ms = 10 clock reads after the start read
  cfg.clock_check_interval = 4;
  VoxelAstar astar = make_astar(cfg, &clock);
  AstarRequest req;
  req.start_m = Vector3d(1.05, 1.05, 0.15);
  req.goal_m = Vector3d(5.05, 1.05, 0.15);
  auto r = astar.search(map, req);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->status, AstarStatus::kTimeout);
  EXPECT_TRUE(r->fallback);
  EXPECT_EQ(r->expansions, 40u);  // reads at 4, 8, ..., 40 expansions; the 10th is late
  EXPECT_EQ(clock.reads(), 11);

  // A budget needs a clock.
  EXPECT_FALSE(VoxelAstar::create(cfg, nullptr).ok());
}

TEST(VoxelAstar, BadInputIsAnError) {
  VoxelMap map = wall_with_door(true);
  VoxelAstar astar = make_astar();
  AstarRequest req;
  req.start_m = Vector3d(std::numeric_limits<double>::quiet_NaN(), 0, 0);
  req.goal_m = Vector3d(1, 1, 0.1);
  EXPECT_FALSE(astar.search(map, req).ok());
  req.start_m = Vector3d(-1, 1, 0.1);  // outside the map
  EXPECT_FALSE(astar.search(map, req).ok());
  req.start_m = Vector3d(1, 1, 0.1);
  VoxelBox b;
  b.min = Vector3i(0, 0, 0);
  b.max = Vector3i(20, 20, 2);
  req.bounds = b;
  req.goal_m = Vector3d(5, 5, 0.1);  // outside the bounds
  EXPECT_FALSE(astar.search(map, req).ok());
  req.bounds = VoxelBox{};  // empty
  EXPECT_FALSE(astar.search(map, req).ok());
  req.bounds.reset();
  req.min_clearance_m = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(astar.search(map, req).ok());
  VoxelAstarConfig bad;
  bad.max_expansions = 0;
  EXPECT_FALSE(VoxelAstar::create(bad).ok());
  bad = VoxelAstarConfig{};
  bad.grid_step_m = -1.0;
  EXPECT_FALSE(VoxelAstar::create(bad).ok());
}

TEST(VoxelAstar, SameNodeAndEndpointExemption) {
  VoxelMap map = wall_with_door(true);
  VoxelAstar astar = make_astar();
  AstarRequest req;
  req.start_m = Vector3d(1.01, 1.01, 0.11);
  req.goal_m = Vector3d(1.09, 1.09, 0.19);  // same voxel
  auto r = astar.search(map, req);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->found());
  EXPECT_EQ(r->path.size(), 2u);
  EXPECT_EQ(r->grid_cost_m, 0.0);
  // Goal inside the wall (OCCUPIED) is accepted as an endpoint.
  req.goal_m = Vector3d(3.0, 1.0, 0.15);
  auto w = astar.search(map, req);
  ASSERT_TRUE(w.ok());
  EXPECT_TRUE(w->found());
}

TEST(ShortenPath, EmptySpaceBecomesOneSegment) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(3, 3, 3));
  fill_free(map);
  map.update_esdf();
  VoxelAstar astar = make_astar();
  AstarRequest req;
  req.start_m = Vector3d(0.12, 0.31, 0.2);
  req.goal_m = Vector3d(2.9, 1.77, 2.5);
  auto r = astar.search(map, req);
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(r->found());
  EXPECT_GT(r->path.size(), 10u);
  const auto s = shorten_path(map, r->path, req);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_NEAR(polyline_length_m(s), (req.goal_m - req.start_m).norm(), 1e-12);
}

TEST(SegmentIsClear, DetectsThinWallsAndExactDiagonals) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(1, 1, 0.1));
  fill_free(map);
  map.set_state(Vector3i(5, 0, 0), VoxelState::kOccupied);
  AstarRequest rule;
  rule.start_m = Vector3d(-5, -5, -5);  // no exemption in the map
  rule.goal_m = rule.start_m;
  EXPECT_FALSE(segment_is_clear(map, Vector3d(0.05, 0.05, 0.05), Vector3d(0.95, 0.05, 0.05), rule));
  EXPECT_TRUE(segment_is_clear(map, Vector3d(0.05, 0.15, 0.05), Vector3d(0.95, 0.15, 0.05), rule));
  // Exact diagonal from (4,0) to (5,1) through their shared corner: the tied axes advance
  // together, so the OCCUPIED corner neighbour (5,0) is not crossed (as A* diagonal moves).
  EXPECT_TRUE(segment_is_clear(map, Vector3d(0.45, 0.05, 0.05), Vector3d(0.55, 0.15, 0.05), rule));
  // Slightly steeper in x: crosses x = 0.5 before y = 0.1, i.e. enters (5,0).
  EXPECT_FALSE(segment_is_clear(map, Vector3d(0.45, 0.05, 0.05), Vector3d(0.56, 0.15, 0.05), rule));
  // Exempt endpoint voxels: a segment starting inside the OCCUPIED voxel is clear if exempt.
  AstarRequest exempt = rule;
  exempt.start_m = Vector3d(0.55, 0.05, 0.05);
  EXPECT_FALSE(segment_is_clear(map, Vector3d(0.55, 0.05, 0.05), Vector3d(0.95, 0.05, 0.05), rule));
  EXPECT_TRUE(
      segment_is_clear(map, Vector3d(0.55, 0.05, 0.05), Vector3d(0.95, 0.05, 0.05), exempt));
}

}  // namespace
}  // namespace sage::planning
