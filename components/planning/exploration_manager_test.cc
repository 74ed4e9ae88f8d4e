// ExplorationManager: cycle outcomes on hand-built maps, policy hook, blacklist, and closed-loop
// exploration of analytic scenes (render -> integrate -> update -> plan -> fly the path).
#include "components/planning/exploration_manager.h"

#include <gtest/gtest.h>

#include <cmath>

#include "components/common/clock.h"
#include "components/common/frames.h"
#include "components/mapping/testing/reference_voxel_map.h"
#include "components/planning/testing/hand_built_maps.h"

namespace sage::planning {
namespace {

using Eigen::Vector3d;
using mapping::VoxelState;
using testing::fill;
using testing::make_map;

ExplorationManagerConfig test_config() {
  ExplorationManagerConfig c;
  c.frontier.cluster_min_voxels = 30;
  return c;
}

common::SettableClock& test_clock() {
  static common::SettableClock clock(common::Time::from_seconds(1.0));
  return clock;
}

TEST(ExplorationManager, RejectsBadStateAndPlanBeforeUpdate) {
  auto map = make_map(Vector3d(0, 0, 0), Vector3d(6, 6, 3));
  auto m = ExplorationManager::create(test_config(), map, test_clock());
  ASSERT_TRUE(m.ok()) << m.error().message;
  GeometricCostPolicy policy;
  RobotState r;
  r.position_m = Vector3d(1, 1, 1);
  EXPECT_FALSE(m->plan(map, r, policy).ok());  // no update_map yet
  ASSERT_TRUE(m->update_map(map).ok());
  r.yaw_rad = std::nan("");
  auto p = m->plan(map, r, policy);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.error().message.find("non-finite"), std::string::npos);
  r.yaw_rad = 0.0;
  r.position_m = Vector3d(-5, 1, 1);
  EXPECT_FALSE(m->plan(map, r, policy).ok());
}

TEST(ExplorationManager, InvalidConfigIsAnError) {
  auto map = make_map(Vector3d(0, 0, 0), Vector3d(6, 6, 3));
  auto c = test_config();
  c.unknown_penalty = 0.5;
  auto m = ExplorationManager::create(c, map, test_clock());
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.error().message.find("unknown_penalty"), std::string::npos);
}

TEST(ExplorationManager, ThreeDDecompositionGivesTheFrontierLayerBoundaries) {
  auto map = make_map(Vector3d(0, 0, 0), Vector3d(6, 6, 6));  // 6 m high: 3 layers
  auto c = test_config();
  c.decomposition.two_d = false;
  auto m = ExplorationManager::create(c, map, test_clock());
  ASSERT_TRUE(m.ok()) << m.error().message;
  const auto& b = m->frontiers().config().layer_boundaries_m;
  ASSERT_EQ(b.size(), 2u);
  EXPECT_NEAR(b[0], 2.0, 1e-9);
  EXPECT_NEAR(b[1], 4.0, 1e-9);
  auto two_d = ExplorationManager::create(test_config(), map, test_clock());
  ASSERT_TRUE(two_d.ok());
  EXPECT_TRUE(two_d->frontiers().config().layer_boundaries_m.empty());
}

TEST(ExplorationManager, FullyKnownMapIsFinished) {
  auto map = make_map(Vector3d(0, 0, 0), Vector3d(6, 6, 3));
  testing::fill_free(map);
  fill(map, Vector3d(0, 0, 0), Vector3d(6, 6, 0.2), VoxelState::kOccupied);
  auto m = ExplorationManager::create(test_config(), map, test_clock());
  ASSERT_TRUE(m.ok());
  ASSERT_TRUE(m->update_map(map).ok());
  GeometricCostPolicy policy;
  RobotState r;
  r.position_m = Vector3d(3, 3, 1);
  auto p = m->plan(map, r, policy);
  ASSERT_TRUE(p.ok()) << p.error().message;
  EXPECT_EQ(p->outcome, CycleOutcome::kFinished);
  EXPECT_EQ(p->frontier_count, 0);
}

// Known free room [0,4]^2 inside a 12 x 4 box; the rest unknown: one frontier face at x = 4.
// The goal must be a viewpoint of that frontier, reachable over free space, the path must
// start at the robot, and every path vertex must be FREE.
TEST(ExplorationManager, GoalIsAReachableViewpointOfTheFrontier) {
  auto map = make_map(Vector3d(0, 0, 0), Vector3d(12, 4, 3));
  fill(map, Vector3d(0, 0, 0), Vector3d(4, 4, 3), VoxelState::kFree);
  fill(map, Vector3d(0, 0, 0), Vector3d(4, 4, 0.2), VoxelState::kOccupied);
  auto m = ExplorationManager::create(test_config(), map, test_clock());
  ASSERT_TRUE(m.ok());
  ASSERT_TRUE(m->update_map(map).ok());
  ASSERT_FALSE(m->frontiers().frontiers().empty());
  GeometricCostPolicy policy;
  RobotState r;
  r.position_m = Vector3d(1, 2, 1.2);
  auto p = m->plan(map, r, policy);
  ASSERT_TRUE(p.ok()) << p.error().message;
  ASSERT_EQ(p->outcome, CycleOutcome::kGoal) << p->message;
  const Frontier* f = m->frontiers().find(p->goal_frontier);
  ASSERT_NE(f, nullptr);
  bool is_viewpoint = false;
  for (const auto& vp : f->viewpoints) is_viewpoint |= (vp.position_m - p->goal_m).norm() < 1e-9;
  EXPECT_TRUE(is_viewpoint);
  ASSERT_GE(p->path.size(), 2u);
  EXPECT_LT((p->path.front() - r.position_m).norm(), 1e-9);
  EXPECT_LT((p->path.back() - p->goal_m).norm(), 1e-9);
  for (const auto& q : p->path) EXPECT_EQ(map.state_at(q), VoxelState::kFree);
  EXPECT_EQ(p->coverage_path.front().kind, CoverageNode::Kind::kRobot);
  EXPECT_GE(p->coverage_path.size(), 2u);
  EXPECT_EQ(p->local_path.front().kind, LocalNode::Kind::kRobot);
  for (const char* stage : {"activation", "coverage", "local", "refine", "goal"}) {
    bool found = false;
    for (const auto& st : p->timings) found |= st.stage == stage;
    EXPECT_TRUE(found) << stage;
  }
}

// A corridor with unknown space at both ends: a policy that makes leaving the robot towards
// one end cheap (and everything else from the robot dear) sends the vehicle to that end,
// whichever end the geometric policy chose.
class PreferPolicy final : public CostPolicy {
 public:
  explicit PreferPolicy(double x) : x_(x) {}
  std::string_view name() const override { return "prefer"; }
  double coverage_cost(const CoverageNode& from, const CoverageNode& to,
                       double g) const override {
    return scale(from.kind == CoverageNode::Kind::kRobot, to.position_m) * g;
  }
  double local_cost(const LocalNode& from, const LocalNode& to, double g) const override {
    return scale(from.kind == LocalNode::Kind::kRobot, to.position_m) * g;
  }
  double scale(bool from_robot, const Vector3d& to) const {
    if (!from_robot) return 1.0;
    return std::abs(to.x() - x_) < 3.0 ? 0.01 : 100.0;
  }

 private:
  double x_;
};

TEST(ExplorationManager, CostPolicyChangesTheChoice) {
  // Free corridor x in [0, 12], y in [1.5, 2.5]; unknown above and below at both ends only.
  auto map = make_map(Vector3d(0, 0, 0), Vector3d(12, 4, 3));
  fill(map, Vector3d(0, 0, 0), Vector3d(12, 4, 3), VoxelState::kOccupied);
  fill(map, Vector3d(0, 0.8, 0.2), Vector3d(12, 3.2, 2.8), VoxelState::kFree);
  fill(map, Vector3d(0, 0.8, 0.2), Vector3d(2, 3.2, 2.8), VoxelState::kUnknown);
  fill(map, Vector3d(10, 0.8, 0.2), Vector3d(12, 3.2, 2.8), VoxelState::kUnknown);
  auto cfg = test_config();
  auto run = [&](CostPolicy& policy) {
    auto m = ExplorationManager::create(cfg, map, test_clock());
    EXPECT_TRUE(m.ok());
    EXPECT_TRUE(m->update_map(map).ok());
    RobotState r;
    r.position_m = Vector3d(3.5, 2, 1.2);
    auto p = m->plan(map, r, policy);
    EXPECT_TRUE(p.ok()) << p.error().message;
    EXPECT_EQ(p->outcome, CycleOutcome::kGoal) << p->message;
    return p->goal_m;
  };
  GeometricCostPolicy geometric;
  const Vector3d g = run(geometric);
  // The coverage path decides (the near end also has an unknown zone to sweep last); then a
  // policy that prefers the other end must send the vehicle there.
  PreferPolicy other_end(g.x() < 6.0 ? 10.0 : 2.0);
  const Vector3d o = run(other_end);
  EXPECT_NE(g.x() < 6.0, o.x() < 6.0) << g.transpose() << " vs " << o.transpose();
}

TEST(ExplorationManager, BlacklistLastsUntilTheFrontierChanges) {
  auto map = make_map(Vector3d(0, 0, 0), Vector3d(12, 4, 3));
  fill(map, Vector3d(0, 0, 0), Vector3d(4, 4, 3), VoxelState::kFree);
  fill(map, Vector3d(0, 0, 0), Vector3d(4, 4, 0.2), VoxelState::kOccupied);
  auto m = ExplorationManager::create(test_config(), map, test_clock());
  ASSERT_TRUE(m.ok());
  ASSERT_TRUE(m->update_map(map).ok());
  GeometricCostPolicy policy;
  RobotState r;
  r.position_m = Vector3d(1, 2, 1.2);
  for (const Frontier* f : m->frontiers().frontiers()) m->blacklist(f->id);
  auto p = m->plan(map, r, policy);
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->outcome, CycleOutcome::kNoReachableGoal);
  EXPECT_EQ(p->unplannable_frontiers, static_cast<int>(m->frontiers().frontiers().size()));
  EXPECT_GT(m->blacklist_size(), 0u);
  // Reveal more free space: the frontier voxels change, the blacklist no longer applies.
  fill(map, Vector3d(4, 0, 0.2), Vector3d(6, 4, 3), VoxelState::kFree);
  ASSERT_TRUE(m->update_map(map).ok());
  p = m->plan(map, r, policy);
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p->outcome, CycleOutcome::kGoal) << p->message;
}

// ---- closed loop on analytic scenes -------------------------------------------------------

struct LoopResult {
  int cycles = 0;
  bool finished = false;
  double explored_m3 = 0.0;
  double free_m3 = 0.0;  // ground-truth free volume of the room in the task box
  std::vector<Vector3d> goals;
};

// Flies the manager's paths by teleporting along them (scanning every 0.5 m with the path
// heading, and a 4-view turn at each goal), until it reports finished.
LoopResult explore(const mapping::testing::Scene& scene, const Vector3d& box_min,
                   const Vector3d& box_max, const Vector3d& start, int max_cycles) {
  mapping::VoxelMapConfig mc;
  mc.box_min_m = box_min;
  mc.box_max_m = box_max;
  mc.pixel_stride = 2;
  auto map = std::move(mapping::VoxelMap::create(mc)).value();
  common::PinholeIntrinsics K;
  K.width = 160;
  K.height = 120;
  K.fx = K.fy = 80;
  K.cx = 79.5;
  K.cy = 59.5;
  auto scan = [&](const Vector3d& p, double yaw) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix() *
                 common::R_body_from_optical();
    T.translation() = p;
    auto img = mapping::testing::render_depth(scene, K, T);
    auto b = map.integrate_depth(img, K, T);
    ASSERT_TRUE(b.ok()) << b.error().message;
  };
  // Start: the vehicle knows the bubble it stands in, and looks around once.
  map.set_state(testing::voxels_in(map, start - Vector3d::Constant(0.4),
                                   start + Vector3d::Constant(0.4)),
                VoxelState::kFree);
  for (int k = 0; k < 4; ++k) scan(start, k * M_PI / 2);
  auto m = std::move(ExplorationManager::create(test_config(), map, test_clock())).value();
  GeometricCostPolicy policy;
  RobotState r;
  r.position_m = start;
  LoopResult out;
  int stuck = 0;
  for (; out.cycles < max_cycles; ++out.cycles) {
    auto u = m.update_map(map);
    EXPECT_TRUE(u.ok());
    auto p = m.plan(map, r, policy);
    EXPECT_TRUE(p.ok()) << p.error().message;
    if (!p.ok()) break;
    if (p->outcome == CycleOutcome::kFinished) {
      out.finished = true;
      break;
    }
    if (p->outcome == CycleOutcome::kNoReachableGoal && p->unplannable_frontiers > 0) {
      // As the explorer does: look around; after that, give up on what is left.
      if (++stuck > 2) {
        out.finished = true;
        break;
      }
      for (int k = 0; k < 4; ++k) scan(r.position_m, r.yaw_rad + k * M_PI / 2);
      continue;
    }
    if (p->outcome != CycleOutcome::kGoal) continue;  // blacklisted something; try again
    stuck = 0;
    out.goals.push_back(p->goal_m);
    for (size_t i = 1; i < p->path.size(); ++i) {
      const Vector3d a = p->path[i - 1], b = p->path[i];
      const double yaw = std::atan2(b.y() - a.y(), b.x() - a.x());
      const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.5)));
      for (int s = 1; s <= steps; ++s) scan(a + (b - a) * (static_cast<double>(s) / steps), yaw);
    }
    scan(p->goal_m, p->goal_yaw_rad);
    r.position_m = p->goal_m;
    r.yaw_rad = p->goal_yaw_rad;
  }
  out.explored_m3 = map.explored_m3();
  // Ground truth: voxel centres inside the room (walls are its faces), outside every solid.
  int64_t free_voxels = 0;
  for (int k = 0; k < map.dims().z(); ++k) {
    for (int j = 0; j < map.dims().y(); ++j) {
      for (int i = 0; i < map.dims().x(); ++i) {
        const Vector3d c = map.center_of({i, j, k});
        bool inside = (c.array() > scene.room->min.array()).all() &&
                      (c.array() < scene.room->max.array()).all();
        for (const auto& s : scene.solids) {
          if ((c.array() > s.min.array()).all() && (c.array() < s.max.array()).all()) {
            inside = false;
          }
        }
        free_voxels += inside ? 1 : 0;
      }
    }
  }
  out.free_m3 = static_cast<double>(free_voxels) * std::pow(map.resolution_m(), 3);
  return out;
}

// Two rooms and a door: a wall at x = 5 with a 1.2 m door; start in the left room.
TEST(ExplorationManagerLoop, TwoRoomsAndADoorAreExploredAndTheLoopFinishes) {
  mapping::testing::Scene scene;
  scene.room = {Vector3d(0, 0, 0), Vector3d(10, 5, 2.6)};
  scene.solids.push_back({Vector3d(4.9, 0, 0), Vector3d(5.1, 3.6, 2.6)});
  scene.solids.push_back({Vector3d(4.9, 4.8, 0), Vector3d(5.1, 5, 2.6)});
  scene.solids.push_back({Vector3d(7.5, 1.0, 0), Vector3d(8.3, 1.8, 0.8)});  // a table
  const auto res = explore(scene, Vector3d(-0.2, -0.2, -0.2), Vector3d(10.2, 5.2, 2.8),
                           Vector3d(2, 2.5, 1.2), 80);
  EXPECT_TRUE(res.finished) << "cycles " << res.cycles;
  // The known volume includes the walls' surfaces; compare against the free volume.
  EXPECT_GE(res.explored_m3, 0.95 * res.free_m3)
      << "explored " << res.explored_m3 << " of " << res.free_m3 << " m^3";
  bool visited_right = false;
  for (const auto& g : res.goals) visited_right |= g.x() > 5.2;
  EXPECT_TRUE(visited_right);
}

TEST(ExplorationManagerLoop, SameInputsGiveTheSameGoals) {
  mapping::testing::Scene scene;
  scene.room = {Vector3d(0, 0, 0), Vector3d(8, 6, 2.6)};
  scene.solids.push_back({Vector3d(3, 2, 0), Vector3d(4, 4, 2.6)});
  const auto a = explore(scene, Vector3d(-0.2, -0.2, -0.2), Vector3d(8.2, 6.2, 2.8),
                         Vector3d(1, 1, 1.2), 40);
  const auto b = explore(scene, Vector3d(-0.2, -0.2, -0.2), Vector3d(8.2, 6.2, 2.8),
                         Vector3d(1, 1, 1.2), 40);
  EXPECT_TRUE(a.finished);
  ASSERT_EQ(a.goals.size(), b.goals.size());
  for (size_t i = 0; i < a.goals.size(); ++i) EXPECT_EQ(a.goals[i], b.goals[i]) << i;
  EXPECT_EQ(a.explored_m3, b.explored_m3);
}

}  // namespace
}  // namespace sage::planning
