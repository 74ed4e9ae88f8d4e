#include "sim/eval/metrics.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

namespace sage::sim::eval {
namespace {

using common::Duration;
using common::Time;
using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;

TEST(EvalDistanceToBox, InsideFaceEdgeCorner) {
  const OrientedBox box = OrientedBox::FromCenterSizeYaw(Vector3d::Zero(), {2.0, 1.0, 0.5}, 0.0);
  EXPECT_DOUBLE_EQ(distance_to_box(box, {0.5, 0.2, 0.1}), 0.0);
  EXPECT_DOUBLE_EQ(distance_to_box(box, {1.0, 0.5, 0.25}), 0.0);               // on a corner
  EXPECT_DOUBLE_EQ(distance_to_box(box, {2.0, 0.0, 0.0}), 1.0);                // face
  EXPECT_DOUBLE_EQ(distance_to_box(box, {0.0, -1.5, 0.0}), 1.0);               // face
  EXPECT_DOUBLE_EQ(distance_to_box(box, {2.0, 1.5, 0.0}), std::sqrt(2.0));     // edge
  EXPECT_DOUBLE_EQ(distance_to_box(box, {-2.0, 1.5, -1.25}), std::sqrt(3.0));  // corner
}

TEST(EvalDistanceToBox, RotatedBox) {
  // Size 2 x 1 x 0.5 turned by 90 deg: its long axis is world y.
  const OrientedBox box = OrientedBox::FromCenterSizeYaw({1.0, 1.0, 0.0}, {2.0, 1.0, 0.5}, kPi / 2);
  EXPECT_NEAR(distance_to_box(box, {1.0, 4.0, 0.0}), 2.0, 1e-12);
  EXPECT_NEAR(distance_to_box(box, {4.0, 1.0, 0.0}), 2.5, 1e-12);
  EXPECT_NEAR(distance_to_box(box, {1.4, 1.9, 0.0}), 0.0, 1e-12);
  // A 2 x 2 square turned by 45 deg: its corner points along +x at sqrt(2).
  const OrientedBox diamond =
      OrientedBox::FromCenterSizeYaw(Vector3d::Zero(), {2.0, 2.0, 2.0}, kPi / 4);
  EXPECT_NEAR(distance_to_box(diamond, {2.0, 0.0, 0.0}), 2.0 - std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(distance_to_box(diamond, {2.0, 2.0, 0.0}), 2.0 * std::sqrt(2.0) - 1.0, 1e-12);
}

// Straight line along +x at y = 0, z = 1, 1 m/s, 10 Hz, from x = 0 at t0 to x = 10.
Trajectory straight_path(Time t0) {
  Trajectory traj;
  for (int i = 0; i <= 100; ++i) {
    traj.push_back({t0 + Duration::from_milliseconds(100 * i), Vector3d(0.1 * i, 0.0, 1.0)});
  }
  return traj;
}

std::vector<TargetObject> two_boxes() {
  // A: x in [2.75, 3.25], 0.9 m to the left of the path. B: x in [6.75, 7.25], 1.2 m right.
  return {{1, "Chair", OrientedBox::FromMinMax({2.75, 0.9, 0.75}, {3.25, 1.4, 1.25})},
          {2, "Chair", OrientedBox::FromMinMax({6.75, -1.7, 0.75}, {7.25, -1.2, 1.25})}};
}

TEST(EvalThresholdMetrics, StraightPathPastTwoBoxes) {
  const Time t0 = Time::from_seconds(100.0);
  const Trajectory traj = straight_path(t0);
  const std::vector<TargetObject> targets = two_boxes();
  // 1.0 m: A when sqrt(dx^2 + 0.9^2) = 1, dx = sqrt(0.19), x = 2.75 - sqrt(0.19); B never.
  const ThresholdMetrics m1 = threshold_metrics(traj, targets, 1.0, t0);
  ASSERT_TRUE(m1.t_first_s.has_value());
  EXPECT_NEAR(*m1.t_first_s, 2.75 - std::sqrt(0.19), 1e-6);
  EXPECT_FALSE(m1.within_at_start);
  EXPECT_EQ(m1.reached, 1);
  EXPECT_EQ(m1.total, 2);
  EXPECT_FALSE(m1.all_reached());
  EXPECT_EQ(m1.first_instance_id, 1);
  ASSERT_TRUE(m1.first_reach_position_m.has_value());
  EXPECT_NEAR(m1.first_reach_position_m->x(), 2.75 - std::sqrt(0.19), 1e-6);
  ASSERT_EQ(m1.target_reach_s.size(), 2u);
  EXPECT_FALSE(m1.target_reach_s[1].has_value());
  // 1.5 m: A at x = 2.75 - sqrt(2.25 - 0.81) = 1.55, B at 6.75 - sqrt(2.25 - 1.44) = 5.85.
  const ThresholdMetrics m15 = threshold_metrics(traj, targets, 1.5, t0);
  ASSERT_TRUE(m15.t_first_s.has_value());
  EXPECT_NEAR(*m15.t_first_s, 1.55, 1e-6);
  EXPECT_EQ(m15.reached, 2);
  EXPECT_TRUE(m15.all_reached());
  ASSERT_TRUE(m15.target_reach_s[1].has_value());
  EXPECT_NEAR(*m15.target_reach_s[1], 5.85, 1e-6);
}

TEST(EvalThresholdMetrics, SparseSamplesUseTheExactCrossing) {
  // Two samples only: the crossing is interpolated, not snapped to a sample.
  const Time t0 = Time::from_seconds(0.0);
  const Trajectory traj = {{t0, {0.0, 0.0, 1.0}},
                           {t0 + Duration::from_seconds(10.0), {10.0, 0.0, 1.0}}};
  const ThresholdMetrics m = threshold_metrics(traj, two_boxes(), 1.5, t0);
  EXPECT_NEAR(*m.t_first_s, 1.55, 1e-6);
  EXPECT_NEAR(*m.target_reach_s[1], 5.85, 1e-6);
  // A segment passing a box at 1.2 m never reaches it at 1.0 m.
  EXPECT_EQ(threshold_metrics(traj, two_boxes(), 1.0, t0).reached, 1);
}

TEST(EvalThresholdMetrics, WithinThresholdAtStart) {
  const Time t0 = Time::from_seconds(5.0);
  // Start 1.2 m from a box, then fly away from it.
  const std::vector<TargetObject> targets = {
      {7, "Picture", OrientedBox::FromMinMax({-0.25, 1.2, 0.75}, {0.25, 1.7, 1.25})}};
  const Trajectory traj = {{t0, {0.0, 0.0, 1.0}},
                           {t0 + Duration::from_seconds(4.0), {0.0, -4.0, 1.0}}};
  const ThresholdMetrics m15 = threshold_metrics(traj, targets, 1.5, t0);
  ASSERT_TRUE(m15.t_first_s.has_value());
  EXPECT_DOUBLE_EQ(*m15.t_first_s, 0.0);
  EXPECT_TRUE(m15.within_at_start);
  EXPECT_EQ(m15.reached, 1);
  const ThresholdMetrics m1 = threshold_metrics(traj, targets, 1.0, t0);
  EXPECT_FALSE(m1.t_first_s.has_value());
  EXPECT_FALSE(m1.within_at_start);
  EXPECT_EQ(m1.reached, 0);
}

TEST(EvalSampleStats, MeanP95Max) {
  EXPECT_FALSE(sample_stats({}).mean.has_value());
  const std::vector<double> v = {5.0, 1.0, 3.0, 2.0, 4.0};  // sorted 1..5, h = 3.8
  const SampleStats s = sample_stats(v);
  EXPECT_DOUBLE_EQ(*s.mean, 3.0);
  EXPECT_DOUBLE_EQ(*s.max, 5.0);
  EXPECT_NEAR(*s.p95, 4.8, 1e-12);
  const std::vector<double> one = {7.0};
  EXPECT_DOUBLE_EQ(*sample_stats(one).p95, 7.0);
}

TEST(EvalMissionMetrics, CombinesEverything) {
  MissionInputs in;
  in.trajectory = straight_path(Time::from_seconds(100.0));
  in.targets = two_boxes();
  in.collisions = 2;
  in.completed = true;
  in.wall_s = 3.5;
  in.explored_m3 = 40.0;
  in.explored_gt_m3 = 41.0;
  in.reachable_m3 = 50.0;
  in.replan_ms = {10.0, 20.0};
  auto m = compute_mission_metrics(in);
  ASSERT_TRUE(m.ok()) << m.error().message;
  EXPECT_NEAR(m->duration_s, 10.0, 1e-9);
  EXPECT_NEAR(m->path_m, 10.0, 1e-9);
  EXPECT_EQ(m->total, 2);
  ASSERT_EQ(m->thresholds.size(), 2u);
  EXPECT_EQ(m->thresholds[0].threshold_m, 1.0);
  EXPECT_EQ(m->thresholds[1].reached, 2);
  EXPECT_DOUBLE_EQ(*m->replan_ms.mean, 15.0);
  in.end = Time::from_seconds(112.0);
  EXPECT_NEAR(compute_mission_metrics(in)->duration_s, 12.0, 1e-9);
}

TEST(EvalMissionMetrics, RejectsBadInput) {
  MissionInputs in;
  EXPECT_FALSE(compute_mission_metrics(in).ok());  // empty
  in.trajectory = {{Time::from_seconds(2.0), Vector3d::Zero()},
                   {Time::from_seconds(1.0), Vector3d::Ones()}};
  EXPECT_FALSE(compute_mission_metrics(in).ok());  // not ordered
  in.trajectory = straight_path(Time::from_seconds(0.0));
  MetricsConfig bad;
  bad.thresholds_m = {1.5, 1.0};
  EXPECT_FALSE(compute_mission_metrics(in, bad).ok());
}

TEST(EvalRelevantTargets, FiltersByCategory) {
  Scene scene;
  for (int i = 1; i <= 3; ++i) {
    SceneObject o;
    o.instance_id = i;
    o.category = i == 2 ? "Bed" : "Chair";
    o.bounds = OrientedBox::FromMinMax(Vector3d::Zero(), Vector3d::Ones());
    scene.objects.push_back(o);
  }
  const std::vector<TargetObject> t = relevant_targets(scene, {"Chair"});
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].instance_id, 1);
  EXPECT_EQ(t[1].instance_id, 3);
}

}  // namespace
}  // namespace sage::sim::eval
