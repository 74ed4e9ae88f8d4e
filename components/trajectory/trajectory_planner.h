// TrajectoryPlanner: the front of the trajectory pipeline (FALCON §8).
//
//   path (A* / shortened) -> InitialSplineBuilder (truncate 7 m, min-jerk, B-spline fit)
//     -> BsplineOptimizer (Ceres) -> candidate "optimised"
//   each candidate: yaw plan (YawOptimizer, retimed first if the turn needs more time),
//     feasibility check (max |v|, |a|, yaw rate <= limits x (1 + feasibility_tolerance),
//     each limit raised to the start state's own |v|, |a|, yaw rate: the start is kept
//     exactly, so no re-timing could bring a replan during braking below it)
//     and re-timing (dt x s, up to max_retime_iterations, reported), conversion to one
//     PolyTrajectory (<= 20 segments), collision check (CollisionCheckConfig).
//   Fallback chain (PlanStatus):
//     kOptimized  the optimised spline passed,
//     kInitial    the optimiser failed or its result failed a check; the unoptimised
//                 initial spline passed,
//     kStop       no spline passed (or none could be built): brake at max deceleration
//                 along the current velocity, then hold (make_stop_trajectory). Used even
//                 when it also collides (PlanResult::stop_collision says so): stopping is
//                 the last resort.
//   reason says which was used and why (the failing check of each rejected candidate).
// Errors (Result error, no trajectory): invalid request (non-finite start state or yaw, a
// non-finite or empty path / goal).
//
// Deterministic when the wall-clock caps are unset (optimizer.max_solve_time_s,
// yaw.max_solve_time_s): the result then depends only on the request, the map and the
// iteration caps.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "components/common/config_fwd.h"
#include "components/common/result.h"
#include "components/common/time.h"
#include "components/mapping/voxel_map.h"
#include "components/trajectory/bspline_optimizer.h"
#include "components/trajectory/collision_check.h"
#include "components/trajectory/dynamic_limits.h"
#include "components/trajectory/feasibility.h"
#include "components/trajectory/initial_spline.h"
#include "components/trajectory/poly_trajectory.h"
#include "components/trajectory/uniform_bspline.h"
#include "components/trajectory/yaw_optimizer.h"

namespace sage::trajectory {

struct TrajectoryPlannerConfig {
  DynamicLimits limits;
  InitialSplineConfig initial;
  BsplineOptimizerConfig optimizer;
  YawOptimizerConfig yaw;
  CollisionCheckConfig collision;
  bool optimize = true;                 // false: skip the optimiser (baseline, debugging)
  double feasibility_tolerance = 0.05;  // fraction over the limits still accepted
  int max_retime_iterations = 4;
  double stop_hold_s = 2.0;  // hold duration of the stop trajectory after braking
};

void declare_config(TrajectoryPlannerConfig& c, common::ConfigDeclarer& d);

struct PlanRequest {
  common::Time t0;  // trajectory start time (the state below is the state at t0)
  uint32_t id = 0;
  BoundaryState start;
  double start_yaw_rad = 0.0;
  double start_yaw_rate_rad_s = 0.0;
  // Waypoints from (about) the start to the goal; see InitialSplineBuilder::build.
  std::vector<common::Vec3> path;
  double goal_yaw_rad = 0.0;
  common::Vec3 end_velocity = common::Vec3::Zero();  // used when the path is not truncated
  common::Vec3 end_acceleration = common::Vec3::Zero();
  std::vector<YawWaypoint> yaw_waypoints;  // optional, times from t0
};

enum class PlanStatus { kOptimized, kInitial, kStop };
std::string_view to_string(PlanStatus s);

struct CandidateReport {
  bool attempted = false;
  bool accepted = false;
  std::string failure;            // empty when accepted
  double time_scale = 1.0;        // total re-timing factor applied (1: none)
  FeasibilityReport feasibility;  // after re-timing
  CollisionReport collision;
};

struct PlanResult {
  PlanStatus status = PlanStatus::kStop;
  std::string reason;
  PolyTrajectory trajectory;  // validated, <= kMaxSegments segments
  // The splines behind `trajectory` (unset for kStop).
  std::optional<UniformBspline> position;
  std::optional<UniformBspline1d> yaw;
  double path_length_m = 0.0;  // after truncation
  bool truncated = false;
  OptimizerStats optimizer;
  CandidateReport optimized;
  CandidateReport initial;
  CollisionReport stop_collision;  // only for kStop
};

class TrajectoryPlanner {
 public:
  static common::Result<TrajectoryPlanner> create(const TrajectoryPlannerConfig& config);

  common::Result<PlanResult> plan(const PlanRequest& request, const mapping::VoxelMap& map) const;

  const TrajectoryPlannerConfig& config() const { return config_; }

 private:
  TrajectoryPlanner(const TrajectoryPlannerConfig& c, InitialSplineBuilder b, BsplineOptimizer o,
                    YawOptimizer y)
      : config_(c), builder_(std::move(b)), optimizer_(std::move(o)), yaw_(std::move(y)) {}
  // Yaw, feasibility / re-timing, conversion and collision check of one spline.
  CandidateReport finish(UniformBspline spline, const BoundaryState& end, const PlanRequest& req,
                         const mapping::VoxelMap& map, std::optional<UniformBspline>& pos_out,
                         std::optional<UniformBspline1d>& yaw_out, PolyTrajectory& traj_out) const;

  TrajectoryPlannerConfig config_;
  InitialSplineBuilder builder_;
  BsplineOptimizer optimizer_;
  YawOptimizer yaw_;
};

// Brake to rest at constant deceleration `max_deceleration_m_s2` against the current
// velocity (from `start.position`; the start acceleration is dropped), then hold the stop
// point for hold_s; yaw held at yaw_rad. One segment (hold only) when |v| < 1e-6 m/s.
PolyTrajectory make_stop_trajectory(const BoundaryState& start, double yaw_rad,
                                    double max_deceleration_m_s2, double hold_s, common::Time t0,
                                    uint32_t id);

}  // namespace sage::trajectory
