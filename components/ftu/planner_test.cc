// One FTU iteration on a hand-built map: the current pose (turn in place) against a frontier
// viewpoint, partial paths to an unreachable object centre, the stop rule, the closed set.
#include "components/ftu/planner.h"

#include <numbers>

#include <gtest/gtest.h>

#include "components/common/config.h"
#include "components/planning/testing/hand_built_maps.h"

namespace sage::ftu {
namespace {

using mapping::VoxelState;
using planning::testing::fill;
using planning::testing::fill_free;
using planning::testing::make_map;
constexpr double kPi = std::numbers::pi;
const double kHfov = kPi / 2, kVfov = 2 * std::atan(0.75);

planning::Frontier frontier_at(planning::FrontierId id, Eigen::Vector3d viewpoint) {
  planning::Frontier f;
  f.id = id;
  planning::Viewpoint v;
  v.position_m = viewpoint;
  f.viewpoints.push_back(v);
  return f;
}

struct World {
  mapping::VoxelMap map = make_map({0, 0, 0}, {16, 6, 3});
  ObjectMap objects = ObjectMap::create(ObjectMapConfig{}).value();
  PoseHistory history{0.5, FtuConfig{}.gains, kVfov, 4};
  common::ManualClock clock;
  World() {
    fill_free(map);
    fill(map, {11, 0, 0}, {16, 6, 3}, VoxelState::kUnknown);  // unexplored beyond x = 11
    map.update_esdf();
  }
};

TEST(FtuPlanner, TurnsInPlaceWhenTheGainIsBehindAndFliesWhenItIsOutOfReach) {
  World w;
  auto p = FtuPlanner::create(FtuConfig{}, w.clock).value();
  // At x = 8 facing -x: the unknown space 3 m away along +x is in range (5 m); the only
  // frontier viewpoint sees nothing unknown within range -> turn around.
  const auto far = frontier_at(2, {1, 3, 1.5});
  std::vector<const planning::Frontier*> behind{&far};
  auto it = p.plan(w.map, behind, w.objects, w.history, {8, 3, 1.5}, kPi, kHfov, kVfov);
  ASSERT_TRUE(it.ok()) << it.error().message;
  ASSERT_TRUE(it->choice.has_value()) << it->message;
  EXPECT_EQ(it->candidates, 2);
  EXPECT_EQ(it->choice->candidate.kind, CandidateKind::kCurrent);
  EXPECT_NEAR(std::remainder(it->choice->yaw_rad, 2 * kPi), 0.0, 0.2);  // faces +x
  // At x = 2: nothing unknown within 5 m; the frontier viewpoint at x = 9 is the goal.
  const auto f = frontier_at(1, {9, 3, 1.5});
  std::vector<const planning::Frontier*> fs{&f};
  it = p.plan(w.map, fs, w.objects, w.history, {2, 3, 1.5}, 0.0, kHfov, kVfov);
  ASSERT_TRUE(it.ok());
  ASSERT_TRUE(it->choice.has_value()) << it->message;
  EXPECT_EQ(it->choice->candidate.kind, CandidateKind::kFrontier);
  EXPECT_EQ(it->choice->candidate.id, 1u);
  EXPECT_FALSE(it->choice->partial);
  EXPECT_NEAR(it->choice->path_length_m, 7.0, 0.3);
  EXPECT_NEAR(it->choice->time_s, it->choice->path_length_m / 1.5, 1e-9);
  EXPECT_NEAR(it->choice->utility, it->choice->gain / it->choice->time_s, 1e-12);
  EXPECT_EQ(it->choice->path.front(), Eigen::Vector3d(2, 3, 1.5));
}

TEST(FtuPlanner, PartialPathsEndNearAnUnreachableGoal) {
  World w;
  // A pillar at x = 9: a frontier "viewpoint" inside it is replaced by the nearest free
  // point with clearance on the way back to the robot.
  fill(w.map, {8.5, 2.9, 0}, {9.5, 3.1, 3}, VoxelState::kOccupied);
  w.map.update_esdf();
  auto p = FtuPlanner::create(FtuConfig{}, w.clock).value();
  const auto f = frontier_at(7, {9, 3, 1.5});
  std::vector<const planning::Frontier*> fs{&f};
  auto it = p.plan(w.map, fs, w.objects, w.history, {4, 3, 1.5}, 0.0, kHfov, kVfov);
  ASSERT_TRUE(it.ok());
  ASSERT_TRUE(it->choice.has_value()) << it->message;
  EXPECT_TRUE(it->choice->partial);
  EXPECT_LT(it->choice->goal_m.x(), 8.5 - 0.3 + 1e-9);
  EXPECT_GT(it->choice->goal_m.x(), 7.5);
}

TEST(FtuPlanner, ARejectedGoalIsNotChosenAgainUntilItsIterationsPass) {
  World w;
  FtuConfig c;
  c.rejected_goal_iterations = 2;
  auto p = FtuPlanner::create(c, w.clock).value();
  const auto near = frontier_at(1, {9, 3, 1.5});
  const auto other = frontier_at(2, {9, 1, 1.5});
  std::vector<const planning::Frontier*> fs{&near, &other};
  auto it = p.plan(w.map, fs, w.objects, w.history, {2, 3, 1.5}, 0.0, kHfov, kVfov);
  ASSERT_TRUE(it.ok() && it->choice) << it->message;
  const uint64_t first = it->choice->candidate.id;
  const int reachable = it->reachable;  // both frontiers and the current pose
  p.reject_goal(it->choice->goal_m);
  EXPECT_EQ(p.rejected_goals(), 1u);
  for (int i = 0; i < 2; ++i) {  // the next two iterations draw the other frontier
    it = p.plan(w.map, fs, w.objects, w.history, {2, 3, 1.5}, 0.0, kHfov, kVfov);
    ASSERT_TRUE(it.ok() && it->choice) << it->message;
    EXPECT_NE(it->choice->candidate.id, first) << i;
    EXPECT_EQ(it->reachable, reachable - 1) << i;
  }
  it = p.plan(w.map, fs, w.objects, w.history, {2, 3, 1.5}, 0.0, kHfov, kVfov);
  ASSERT_TRUE(it.ok() && it->choice);
  EXPECT_EQ(p.rejected_goals(), 0u);  // expired
  EXPECT_EQ(it->reachable, reachable);
}

TEST(FtuPlanner, PathsKeepTheirPreferredClearanceAndFallBackInADoorway) {
  World w;
  // A wall at x = 6 with a 0.8 m doorway (y 2.6 .. 3.4): the door's centre has 0.4 m
  // clearance, less than path_clearance_m (0.45), more than min_path_clearance_m (0.3).
  fill(w.map, {6, 0, 0}, {6.2, 2.6, 3}, VoxelState::kOccupied);
  fill(w.map, {6, 3.4, 0}, {6.2, 6, 3}, VoxelState::kOccupied);
  w.map.update_esdf();
  auto p = FtuPlanner::create(FtuConfig{}, w.clock).value();
  const auto f = frontier_at(1, {9, 3, 1.5});
  std::vector<const planning::Frontier*> fs{&f};
  auto it = p.plan(w.map, fs, w.objects, w.history, {2, 3, 1.5}, 0.0, kHfov, kVfov);
  ASSERT_TRUE(it.ok() && it->choice) << it->message;
  EXPECT_FALSE(it->choice->partial);  // through the door at the fallback clearance
  FtuConfig strict;
  strict.min_path_clearance_m = strict.path_clearance_m;  // no fallback: the door is closed
  auto q = FtuPlanner::create(strict, w.clock).value();
  it = q.plan(w.map, fs, w.objects, w.history, {2, 3, 1.5}, 0.0, kHfov, kVfov);
  ASSERT_TRUE(it.ok());
  EXPECT_TRUE(!it->choice || it->choice->goal_m.x() < 6.0);
  // In the open the path keeps the preferred clearance: away from a wall 0.4 m beside it.
  World open;
  fill(open.map, {0, 0, 0}, {16, 2.6, 3}, VoxelState::kOccupied);
  open.map.update_esdf();
  auto r = FtuPlanner::create(FtuConfig{}, open.clock).value();
  const auto g = frontier_at(1, {9, 3.5, 1.5});
  std::vector<const planning::Frontier*> gs{&g};
  it = r.plan(open.map, gs, open.objects, open.history, {2, 3.5, 1.5}, 0.0, kHfov, kVfov);
  ASSERT_TRUE(it.ok() && it->choice) << it->message;
  for (const auto& pt : it->choice->path) {
    EXPECT_GE(*open.map.distance(pt), 0.45 - 0.1) << pt.transpose();
  }
}

TEST(FtuPlanner, FinishedWhenNoFrontierAndNoUnfinishedObjectIsLeft) {
  World w;
  auto p = FtuPlanner::create(FtuConfig{}, w.clock).value();
  auto it = p.plan(w.map, {}, w.objects, w.history, {2, 3, 1.5}, 0.0, kHfov, kVfov);
  ASSERT_TRUE(it.ok());
  EXPECT_TRUE(it->finished);
  EXPECT_FALSE(it->choice.has_value());
}

TEST(FtuPlanner, AFrontierWithoutAViewpointYetIsNotTheEnd) {
  // At the start every frontier may be dormant (no viewpoint yet): not finished; only the
  // current pose is a candidate (turn towards the unknown).
  World w;
  auto p = FtuPlanner::create(FtuConfig{}, w.clock).value();
  planning::Frontier dormant;
  dormant.id = 3;
  dormant.dormant = true;
  std::vector<const planning::Frontier*> fs{&dormant};
  auto it = p.plan(w.map, fs, w.objects, w.history, {8, 3, 1.5}, kPi, kHfov, kVfov);
  ASSERT_TRUE(it.ok());
  EXPECT_FALSE(it->finished);
  EXPECT_EQ(it->frontiers_left, 1);
  EXPECT_EQ(it->frontier_samples, 0);
  EXPECT_EQ(it->candidates, 1);
  ASSERT_TRUE(it->choice.has_value()) << it->message;
  EXPECT_EQ(it->choice->candidate.kind, CandidateKind::kCurrent);
  // A tiny one is no frontier at all.
  planning::Frontier tiny;
  tiny.id = 4;
  tiny.tiny = true;
  std::vector<const planning::Frontier*> ts{&tiny};
  it = p.plan(w.map, ts, w.objects, w.history, {8, 3, 1.5}, kPi, kHfov, kVfov);
  ASSERT_TRUE(it.ok());
  EXPECT_TRUE(it->finished);
}

TEST(FtuPlanner, TheClosedSetRefusesOtherQueries) {
  const FtuConfig c;
  EXPECT_TRUE(check_query(c, "chair").ok());
  auto s = check_query(c, "plant");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("ftu is closed-set: 'plant' is not one of"), std::string::npos);
  EXPECT_TRUE(common::validate(c).ok());
}

}  // namespace
}  // namespace sage::ftu
