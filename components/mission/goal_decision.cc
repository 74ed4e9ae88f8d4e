#include "components/mission/goal_decision.h"

#include <cmath>
#include <iterator>

namespace sage::mission {

std::string_view to_string(GoalKind k) {
  switch (k) {
    case GoalKind::kNone:
      return "none";
    case GoalKind::kFrontier:
      return "frontier";
    case GoalKind::kObject:
      return "object";
  }
  return "?";
}

std::string_view to_string(CycleEnd e) {
  switch (e) {
    case CycleEnd::kGoal:
      return "goal";
    case CycleEnd::kFinished:
      return "finished";
    case CycleEnd::kNoReachableGoal:
      return "no_reachable_goal";
    case CycleEnd::kTrajectoryFailed:
      return "trajectory_failed";
    case CycleEnd::kLookAround:
      return "look_around";
    case CycleEnd::kError:
      return "error";
  }
  return "?";
}

std::string_view withheld_name(uint8_t code) {
  static constexpr std::string_view kNames[] = {
      "offered",      "out of range",      "below the gate",   "too small", "crowded out",
      "no viewpoint", "viewpoint too far", "no line of sight", "visited",   "deferred"};
  static_assert(std::size(kNames) == kWithheldCodeMax + 1);
  return code <= kWithheldCodeMax ? kNames[code] : "?";
}

common::Status validate(const GoalDecision& d) {
  using common::Error;
  if (static_cast<uint8_t>(d.end) > static_cast<uint8_t>(CycleEnd::kError)) {
    return Error{"unknown cycle end " + std::to_string(static_cast<int>(d.end))};
  }
  if (static_cast<uint8_t>(d.kind) > static_cast<uint8_t>(GoalKind::kObject)) {
    return Error{"unknown goal kind " + std::to_string(static_cast<int>(d.kind))};
  }
  const bool with_goal = d.end == CycleEnd::kGoal || d.end == CycleEnd::kTrajectoryFailed;
  if (!with_goal && d.kind != GoalKind::kNone) {
    return Error{"a goal kind without a goal (cycle end " + std::string(to_string(d.end)) + ")"};
  }
  if (d.end == CycleEnd::kGoal && d.kind == GoalKind::kNone) {
    return Error{"cycle end 'goal' without a goal kind"};
  }
  if (!d.start_m.allFinite() || !d.goal_m.allFinite() || !std::isfinite(d.goal_yaw_rad)) {
    return Error{"non-finite start or goal"};
  }
  for (double v : {d.path_length_m, d.geometric_cost_s, d.cost}) {
    if (!std::isfinite(v) || v < 0.0) return Error{"path length and costs must be finite and >= 0"};
  }
  if (!std::isfinite(d.frontier_similarity) || !std::isfinite(d.frontier_confidence) ||
      !std::isfinite(d.instance_similarity) || !std::isfinite(d.instance_similarity_normalized) ||
      !std::isfinite(d.zone_similarity)) {
    return Error{"non-finite similarity"};
  }
  auto box_ok = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return a.allFinite() && b.allFinite() && (a.array() <= b.array()).all();
  };
  if (d.kind == GoalKind::kObject && !box_ok(d.instance_box_min_m, d.instance_box_max_m)) {
    return Error{"object goal with an invalid instance box"};
  }
  for (const ObjectCandidate& c : d.withheld) {
    if (c.withheld == 0 || c.withheld > kWithheldCodeMax) {
      return Error{"withheld instance " + std::to_string(c.instance_id) + ": reason code " +
                   std::to_string(c.withheld)};
    }
  }
  for (const auto* list : {&d.candidates, &d.withheld})
    for (const ObjectCandidate& c : *list) {
      if (!c.position_m.allFinite() || !std::isfinite(c.similarity) ||
          !std::isfinite(c.geometric_cost_s) || !std::isfinite(c.cost) ||
          !std::isfinite(c.similarity_normalized) || !box_ok(c.box_min_m, c.box_max_m)) {
        return Error{"object candidate " + std::to_string(c.instance_id) +
                     ": non-finite values or an invalid box"};
      }
    }
  return common::ok_status();
}

}  // namespace sage::mission
