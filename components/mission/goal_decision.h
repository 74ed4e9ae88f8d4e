// What the planner decided in one replanning cycle (the goal trace, issue [W2 1/7]): the
// explorer emits one per replan (rt/sage/planner/decision), the simulator's evaluator
// records them and explains each mission's time to the first relevant object from them
// (sim/eval/goal_trace.h). Core: no DDS.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "components/common/result.h"
#include "components/common/time.h"

namespace sage::mission {

enum class GoalKind : uint8_t { kNone = 0, kFrontier = 1, kObject = 2 };  // = IDL constants
std::string_view to_string(GoalKind k);  // "none" | "frontier" | "object"

// How a replanning cycle ended.
enum class CycleEnd : uint8_t {
  kGoal = 0,              // a trajectory to the goal was published
  kFinished = 1,          // no frontier left (or none reachable after looking around)
  kNoReachableGoal = 2,   // no viewpoint reachable this cycle (retried)
  kTrajectoryFailed = 3,  // a goal, but no flyable trajectory to it (retried)
  kLookAround = 4,        // frontiers without a usable viewpoint: turning in place
  kError = 5,             // planning error (mission FAILED)
};
std::string_view to_string(CycleEnd e);  // "goal", "finished", ...

// An object-frontier viewpoint the policy offered to the local path (SAGE §3.4).
struct ObjectCandidate {
  uint64_t instance_id = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // viewpoint, world ENU
  float similarity = 0.0f;                               // instance-query cosine
  float similarity_normalized = 0.0f;                    // / running max
  Eigen::Vector3d box_min_m = Eigen::Vector3d::Zero();   // the instance's box, world ENU
  Eigen::Vector3d box_max_m = Eigen::Vector3d::Zero();
  double geometric_cost_s = 0.0;  // robot -> viewpoint arc of the local path, geometric
  double cost = 0.0;              // ... and as the policy costed it
  // 0 for an offered viewpoint; for a withheld instance why it got none
  // (semantics::Withheld: 1 out of range, 2 below the gate, 3 too small, 4 crowded out, 5 no
  // viewpoint, 6 viewpoint too far, 7 no line of sight, 8 visited, 9 deferred).
  uint8_t withheld = 0;
};
// The largest withheld reason code (semantics::Withheld::kDeferred).
inline constexpr uint8_t kWithheldCodeMax = 9;
// semantics::to_string(Withheld) for the codes above ("offered" for 0, "?" beyond the max).
std::string_view withheld_name(uint8_t code);

struct GoalDecision {
  common::Time stamp;   // the replan's time
  uint32_t replan = 0;  // replan count of the mission, 1 = first
  std::string trigger;  // why it replanned ("first plan", "period", ...)
  CycleEnd end = CycleEnd::kGoal;
  GoalKind kind = GoalKind::kNone;  // kNone unless end is kGoal / kTrajectoryFailed
  uint64_t frontier_id = 0;         // kFrontier
  uint64_t instance_id = 0;         // kObject: the semantic memory's instance
  Eigen::Vector3d start_m = Eigen::Vector3d::Zero();  // plan start, world ENU
  Eigen::Vector3d goal_m = Eigen::Vector3d::Zero();
  double goal_yaw_rad = 0.0;
  double path_length_m = 0.0;     // the goal path (robot -> goal), m
  double geometric_cost_s = 0.0;  // robot -> goal arc of the local path (SOP), geometric
  double cost = 0.0;              // ... and as the policy scaled it
  bool first_choice = false;      // the SOP's first node (else a fallback further down)
  // Semantic terms (sage / semantics; 0 for falcon).
  double frontier_similarity = 0.0;  // s_F of the goal frontier (normalised)
  double frontier_confidence = 0.0;  // c_F
  float instance_similarity = 0.0f;  // object goal: instance-query cosine
  float instance_similarity_normalized = 0.0f;
  Eigen::Vector3d instance_box_min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d instance_box_max_m = Eigen::Vector3d::Zero();
  bool has_zone = false;  // the first zone of the coverage path (after the robot)
  uint64_t zone_id = 0;
  double zone_similarity = 0.0;             // its s_R (normalised; 0 = no cue)
  uint32_t sop_frontiers = 0;               // frontier viewpoints in the local path
  uint32_t sop_objects = 0;                 // object viewpoints in the local path
  std::vector<ObjectCandidate> candidates;  // the object viewpoints offered this cycle
  // The strong instances (>= half the running max) that got no viewpoint, with the reason
  // (position = the instance's centroid; no costs).
  std::vector<ObjectCandidate> withheld;
};

// Finite numbers, a known end / kind, a goal kind only with a goal, boxes with min <= max.
common::Status validate(const GoalDecision& d);

}  // namespace sage::mission
