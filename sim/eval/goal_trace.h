// Goal traces (issue [W2 1/7]): what the planner chose at every replanning cycle, matched on
// the simulator's side to the ground truth, and the report that explains a mission's time
// to the first relevant object (T_1st) from it. Nothing here feeds back into any planner:
// the ground truth is only used to explain, after the fact.
//
//   TraceRecorder rec(scene, targets, mission_start);
//   rec.on_decision(d);                 // every GoalDecision_ of the explorer
//   rec.on_objects(stamp, instances);   // every ObjectInstances_ snapshot
//   rec.on_color_frame(stamp, instance_image, camera_position);  // every colour frame
//   GoalTrace t = rec.finish(info, metrics);
//   std::string md = explain(t);        // why T_1st is what it is
//
// Matching: an instance box (a goal's or a candidate's) is matched to the scene object whose
// axis-aligned hull holds the largest share of its volume, at least 25 % (found.h).
// Timeline of each target: first visible (>= min_visible_pixels of it in a colour frame's
// instance image), first in the semantic memory (an instance with normalised similarity >=
// 0.5 matching it), first offered as an object viewpoint, first chosen as an object goal,
// first reached (per threshold, metrics.h).
// Time attribution: a decision holds from its stamp until the next decision (the last until
// the mission end); the seconds before T_1st are split by what the vehicle was flying to:
// a frontier, an object viewpoint on a target, on another object, on no object (structure),
// or nothing (look around, retries).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "components/common/result.h"
#include "components/mission/goal_decision.h"
#include "sim/eval/found.h"
#include "sim/eval/metrics.h"
#include "sim/scene/scene.h"

namespace sage::sim::eval {

// A ground-truth match of an instance box ({0, "", 0, false} = none).
using GtMatch = FoundMatch;

struct TraceDecision {
  double t_s = 0.0;  // decision.stamp, s from the mission start
  mission::GoalDecision decision;
  GtMatch goal_match;                      // object goals
  std::vector<GtMatch> candidate_matches;  // same order as decision.candidates
  std::vector<GtMatch> withheld_matches;   // same order as decision.withheld
};

struct TargetTimeline {
  int32_t instance_id = 0;
  std::string category;
  std::optional<double> first_visible_s;  // s from mission start
  double first_visible_distance_m = 0.0;  // camera to the object's box then
  std::optional<double> first_in_memory_s;
  std::optional<double> first_candidate_s;
  std::optional<double> first_goal_s;
  std::vector<std::optional<double>> reach_s;  // per threshold (GoalTrace::thresholds_m)
};

struct GoalTrace {
  std::string scene, query, planner;
  int32_t trial = 0;
  uint64_t seed = 0;
  double duration_s = 0.0;
  std::vector<double> thresholds_m;
  std::vector<std::optional<double>> t_first_s;  // per threshold; 0 within at start
  std::vector<bool> within_at_start;             // per threshold
  std::vector<int32_t> first_target;             // per threshold: the instance reached first (0)
  std::vector<TraceDecision> decisions;          // in stamp order, times from mission start
  std::vector<TargetTimeline> targets;
};

struct TraceRecorderConfig {
  int min_visible_pixels = 400;        // of a target in the instance image
  double min_memory_similarity = 0.5;  // normalised, for "in memory"
};

class TraceRecorder {
 public:
  TraceRecorder(const Scene& scene, std::vector<TargetObject> targets, common::Time mission_start,
                TraceRecorderConfig config = {});
  // Decisions with a stamp before the mission start (none in practice) count from 0.
  void on_decision(const mission::GoalDecision& d);
  void on_objects(common::Time stamp, std::span<const FoundObject> objects);
  // A 32SC1 instance image (row stride in bytes); camera position for the distance.
  void on_color_frame(common::Time stamp, const uint8_t* instance_data, int width, int height,
                      size_t step_bytes, const Eigen::Vector3d& camera_position_m);

  struct Info {
    std::string scene, query, planner;
    int32_t trial = 0;
    uint64_t seed = 0;
  };
  GoalTrace finish(const Info& info, const MissionMetrics& metrics) const;

 private:
  double since_start(common::Time t) const;
  GtMatch match(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) const;

  const Scene* scene_;
  std::vector<TargetObject> targets_;
  common::Time start_;
  TraceRecorderConfig config_;
  std::vector<TraceDecision> decisions_;
  std::vector<TargetTimeline> timeline_;
  std::vector<int> pixel_counts_;  // scratch
};

// What the vehicle did before T_1st at one threshold.
struct T1stBreakdown {
  double threshold_m = 0.0;
  std::optional<double> t_first_s;  // nullopt: never reached (the breakdown covers the mission)
  bool within_at_start = false;
  double horizon_s = 0.0;  // T_1st, or the duration
  // Seconds before the horizon by what the vehicle was flying to.
  double frontier_s = 0.0, object_target_s = 0.0, object_other_s = 0.0, object_none_s = 0.0,
         idle_s = 0.0;
  int object_goals_other = 0;  // object goals on non-targets (other objects or none)
  int object_goals_target = 0;
  int frontier_goals = 0;
  // The earliest target events (over every target), s from start.
  std::optional<double> first_visible_s, first_in_memory_s, first_candidate_s, first_goal_s;
  // Cycles before the horizon that offered an object viewpoint on a target but chose
  // something else.
  int target_offered_not_chosen = 0;
  // Cycles before the horizon in which a strong instance on a target got no viewpoint, by
  // reason (mission::withheld_name), and the most frequent one ("" = none).
  std::map<std::string, int> target_withheld;
  std::string main_withheld_reason() const;
};
T1stBreakdown breakdown(const GoalTrace& t, double threshold_m);

nlohmann::ordered_json to_json(const GoalTrace& t);
common::Result<GoalTrace> parse_goal_trace(std::string_view text);
// A mission's trace file: {"traces": [one per scored query]} (query-agnostic planners are
// scored for several queries, each with its own targets).
common::Status write_goal_traces(const std::string& path, std::span<const GoalTrace> traces);
common::Result<std::vector<GoalTrace>> read_goal_traces(const std::string& path);

// Markdown: one mission explained (T_1st per threshold, the target timeline, the breakdown
// and the decisions before the first reach).
std::string explain(const GoalTrace& t);
// Markdown: one row per mission (scene, query, planner, trial) at `threshold_m`, then the
// mean per (planner) over missions: T_1st (censored), first visible / in memory / candidate /
// goal, seconds before T_1st on frontiers / target objects / other objects / no object /
// idle, object goals on non-targets, target offered but not chosen.
std::string breakdown_table(std::span<const GoalTrace> traces, double threshold_m);

}  // namespace sage::sim::eval
