#include "sim/eval/goal_trace.h"

#include <cstring>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace sage::sim::eval {
namespace {

using common::Time;
using Eigen::Vector3d;

// A chair (the target, id 3) and a sofa (id 4, not a target).
Scene room() {
  Scene s;
  SceneObject chair;
  chair.instance_id = 3;
  chair.category = "Chair";
  chair.bounds = OrientedBox::FromMinMax({4.0, 1.0, 0.0}, {4.5, 1.5, 0.9});
  SceneObject sofa;
  sofa.instance_id = 4;
  sofa.category = "Sofa";
  sofa.bounds = OrientedBox::FromMinMax({1.0, 3.0, 0.0}, {3.0, 4.0, 0.9});
  s.objects = {chair, sofa};
  return s;
}

mission::GoalDecision frontier_goal(double t, uint64_t id) {
  mission::GoalDecision d;
  d.stamp = Time::from_seconds(t);
  d.end = mission::CycleEnd::kGoal;
  d.kind = mission::GoalKind::kFrontier;
  d.frontier_id = id;
  d.first_choice = true;
  d.path_length_m = 2.0;
  d.geometric_cost_s = 2.0;
  d.cost = 1.0;
  return d;
}

mission::GoalDecision object_goal(double t, uint64_t inst, Vector3d lo, Vector3d hi) {
  mission::GoalDecision d = frontier_goal(t, 0);
  d.kind = mission::GoalKind::kObject;
  d.frontier_id = 0;
  d.instance_id = inst;
  d.instance_box_min_m = lo;
  d.instance_box_max_m = hi;
  d.instance_similarity_normalized = 0.9f;
  return d;
}

// Trajectory: at rest at the origin until 9 s, then to the chair at 1 m/s (within 1 m of its
// box, x = 3, at 12 s).
MissionMetrics metrics_of(const std::vector<TargetObject>& targets) {
  MissionInputs in;
  in.trajectory = {{Time::from_seconds(0), {0, 1.25, 0.5}},
                   {Time::from_seconds(9), {0, 1.25, 0.5}},
                   {Time::from_seconds(13), {4.0, 1.25, 0.5}},
                   {Time::from_seconds(20), {4.0, 1.25, 0.5}}};
  in.targets = targets;
  in.completed = true;
  return compute_mission_metrics(in).value();
}

TEST(GoalTrace, RecordsMatchesTimelineAndBreaksDownTheTimeBeforeTheFirstReach) {
  const Scene scene = room();
  const std::vector<TargetObject> targets = relevant_targets(scene, {"Chair"});
  ASSERT_EQ(targets.size(), 1u);
  TraceRecorder rec(scene, targets, Time::from_seconds(0));

  // A colour frame where the chair covers 500 pixels (>= 400) at 2 s; an earlier one with 100.
  const int w = 40, h = 20;
  std::vector<int32_t> ids(static_cast<size_t>(w * h), 0);
  for (int i = 0; i < 100; ++i) ids[static_cast<size_t>(i)] = 3;
  rec.on_color_frame(Time::from_seconds(1), reinterpret_cast<const uint8_t*>(ids.data()), w, h,
                     w * 4, {0, 1.25, 0.5});
  for (int i = 0; i < 500; ++i) ids[static_cast<size_t>(i)] = 3;
  rec.on_color_frame(Time::from_seconds(2), reinterpret_cast<const uint8_t*>(ids.data()), w, h,
                     w * 4, {0, 1.25, 0.5});
  // In memory at 3 s (an instance on the chair at 0.8 of the max; one on the sofa too).
  FoundObject on_chair;
  on_chair.box_min_m = {4.05, 1.05, 0.1};
  on_chair.box_max_m = {4.4, 1.4, 0.8};
  on_chair.normalized_similarity = 0.8;
  FoundObject on_sofa = on_chair;
  on_sofa.box_min_m = {1.5, 3.2, 0.1};
  on_sofa.box_max_m = {2.5, 3.8, 0.8};
  const std::vector<FoundObject> snapshot = {on_chair, on_sofa};
  rec.on_objects(Time::from_seconds(3), snapshot);

  // 0.5 s: frontier; 4 s: object goal on the sofa while the chair is offered; 9 s: the chair.
  mission::GoalDecision first = frontier_goal(0.5, 11);
  mission::ObjectCandidate crowded{1,    {4.2, 1.2, 0.4},    0.2f,
                                   0.7f, on_chair.box_min_m, on_chair.box_max_m};
  crowded.withheld = 4;  // crowded out
  first.withheld.push_back(crowded);
  rec.on_decision(first);
  mission::GoalDecision sofa_goal = object_goal(4.0, 2, on_sofa.box_min_m, on_sofa.box_max_m);
  sofa_goal.candidates.push_back(
      {2, {2, 2.5, 1}, 0.2f, 0.95f, on_sofa.box_min_m, on_sofa.box_max_m});
  sofa_goal.candidates.push_back(
      {1, {3, 1.25, 1}, 0.2f, 0.8f, on_chair.box_min_m, on_chair.box_max_m});
  rec.on_decision(sofa_goal);
  mission::GoalDecision retry = frontier_goal(8.0, 0);
  retry.end = mission::CycleEnd::kTrajectoryFailed;
  retry.kind = mission::GoalKind::kFrontier;
  rec.on_decision(retry);
  rec.on_decision(object_goal(9.0, 1, on_chair.box_min_m, on_chair.box_max_m));
  rec.on_decision(frontier_goal(15.0, 12));  // after the reach: not in the breakdown

  const GoalTrace t = rec.finish({"hand", "chair", "sage", 0, 7}, metrics_of(targets));
  ASSERT_EQ(t.decisions.size(), 5u);
  EXPECT_TRUE(t.decisions[1].goal_match.instance_id == 4);
  EXPECT_FALSE(t.decisions[1].goal_match.target);
  EXPECT_TRUE(t.decisions[1].candidate_matches[1].target);
  EXPECT_TRUE(t.decisions[3].goal_match.target);
  ASSERT_EQ(t.targets.size(), 1u);
  EXPECT_EQ(t.targets[0].first_visible_s, 2.0);
  EXPECT_NEAR(t.targets[0].first_visible_distance_m, 4.0, 1e-9);  // (0, 1.25, 0.5) -> x = 4
  EXPECT_EQ(t.targets[0].first_in_memory_s, 3.0);
  EXPECT_EQ(t.targets[0].first_candidate_s, 4.0);
  EXPECT_EQ(t.targets[0].first_goal_s, 9.0);
  ASSERT_TRUE(t.t_first_s[0].has_value());
  EXPECT_NEAR(*t.t_first_s[0], 12.0, 1e-6);

  const T1stBreakdown b = breakdown(t, 1.0);
  EXPECT_NEAR(b.horizon_s, 12.0, 1e-6);
  EXPECT_NEAR(b.idle_s, 0.5 + 1.0, 1e-6);     // before the first decision + the retry
  EXPECT_NEAR(b.frontier_s, 3.5, 1e-6);       // 0.5 .. 4
  EXPECT_NEAR(b.object_other_s, 4.0, 1e-6);   // the sofa, 4 .. 8
  EXPECT_NEAR(b.object_target_s, 3.0, 1e-6);  // 9 .. 12
  EXPECT_EQ(b.object_goals_other, 1);
  EXPECT_EQ(b.object_goals_target, 1);
  EXPECT_EQ(b.target_offered_not_chosen, 1);
  EXPECT_EQ(b.first_visible_s, 2.0);

  // Round trip through JSON gives the same breakdown.
  const std::string text = to_json(t).dump();
  auto back = parse_goal_trace(text);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(to_json(*back).dump(), text);
  EXPECT_FALSE(parse_goal_trace("{}").ok());
  EXPECT_FALSE(parse_goal_trace("nope").ok());

  const std::string md = explain(t);
  EXPECT_NE(md.find("Chair #3"), std::string::npos) << md;
  EXPECT_NE(md.find("on other objects 4.0 s"), std::string::npos) << md;
  EXPECT_NE(md.find("| 4.0 | goal | object 2 | Sofa #4 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 2 (1) | 0.0 -> 0.0 (0.80) |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 1: crowded out (0.70) |"), std::string::npos) << md;
  EXPECT_EQ(b.target_withheld.at("crowded out"), 1);
  const std::vector<GoalTrace> all = {t};
  const std::string table = breakdown_table(all, 1.0);
  EXPECT_NE(table.find("| hand | chair | sage | 0 | 12.0 | 2.0 | 3.0 | 4.0 | 9.0 | 3.5 | 3.0 | "
                       "4.0 | 0.0 | 1.5 | 1 | 1 | 1 (crowded out) |"),
            std::string::npos)
      << table;
}

TEST(GoalTrace, NeverReachedCoversTheWholeMission) {
  const Scene scene = room();
  const std::vector<TargetObject> targets = relevant_targets(scene, {"Chair"});
  TraceRecorder rec(scene, targets, Time::from_seconds(10));
  rec.on_decision(frontier_goal(10.0, 1));
  MissionInputs in;
  in.trajectory = {{Time::from_seconds(10), {0, 5, 1}}, {Time::from_seconds(30), {0, 6, 1}}};
  in.targets = targets;
  const GoalTrace t =
      rec.finish({"hand", "chair", "falcon", 1, 8}, compute_mission_metrics(in).value());
  const T1stBreakdown b = breakdown(t, 1.0);
  EXPECT_FALSE(b.t_first_s.has_value());
  EXPECT_NEAR(b.horizon_s, 20.0, 1e-9);
  EXPECT_NEAR(b.frontier_s, 20.0, 1e-9);
  EXPECT_NE(breakdown_table(std::vector<GoalTrace>{t}, 1.0).find("20.0 (never)"),
            std::string::npos);
}

}  // namespace
}  // namespace sage::sim::eval
