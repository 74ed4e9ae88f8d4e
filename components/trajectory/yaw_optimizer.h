// Yaw trajectory: a 1-D uniform cubic B-spline of num_intervals (12, FALCON) intervals over
// the position trajectory's duration, optimised with Ceres:
//   smoothness (3rd differences)                              smoothness_weight   1
//   waypoints (yaw at given times)                            waypoint_weight    10
//   goal: end yaw E vs the unwrapped goal                     waypoint_weight    10
//   yaw-rate limit on the rate control points R_i (except R_0, R_1)  rate_weight 10
// The start yaw / rate (acceleration 0) and the end at rest (rate and acceleration 0) are
// exact constraints, eliminated as for positions (internal::BoundaryModel).
//
// Unwrapping: yaw is not wrapped on the spline (Setpoint::yaw_rad is a polynomial's value).
// Waypoints are sorted by time and each (then the goal) is unwrapped to within pi of the
// previous one, starting from the start yaw as given: the vehicle always turns the short
// way, e.g. 170 deg -> -170 deg turns +20 deg to 190 deg.
#pragma once

#include <optional>
#include <vector>

#include "components/common/config_fwd.h"
#include "components/common/result.h"
#include "components/trajectory/dynamic_limits.h"
#include "components/trajectory/uniform_bspline.h"

namespace sage::trajectory {

struct YawOptimizerConfig {
  int num_intervals = 12;
  double smoothness_weight = 1.0;
  double waypoint_weight = 10.0;
  double rate_weight = 10.0;
  int max_num_iterations = 30;                     // deterministic cap
  std::optional<double> max_solve_time_s = 0.005;  // wall-clock cap; unset = none
};

void declare_config(YawOptimizerConfig& c, common::ConfigDeclarer& d);

struct YawWaypoint {
  double time_s = 0.0;  // from the trajectory start; outside [0, T] -> ignored
  double yaw_rad = 0.0;
};

struct YawPlan {
  UniformBspline1d spline;
  double goal_yaw_unwrapped_rad = 0.0;
  int iterations = 0;
};

class YawOptimizer {
 public:
  static common::Result<YawOptimizer> create(const YawOptimizerConfig& config,
                                             const DynamicLimits& limits);

  // Errors: non-finite input, duration <= 0, solver failure.
  common::Result<YawPlan> optimize(double start_yaw_rad, double start_rate_rad_s,
                                   double goal_yaw_rad, double duration_s,
                                   const std::vector<YawWaypoint>& waypoints = {}) const;

  // Shortest duration over which a smooth yaw profile can turn by |delta| within the rate
  // limit: 1.5 |delta| / max rate (a minimum-jerk-like profile peaks at ~1.5-1.9 x the
  // mean rate; the feasibility check retimes the remainder).
  double min_duration_s(double delta_yaw_rad) const;

  const YawOptimizerConfig& config() const { return config_; }

 private:
  YawOptimizer(const YawOptimizerConfig& c, const DynamicLimits& l) : config_(c), limits_(l) {}
  YawOptimizerConfig config_;
  DynamicLimits limits_;
};

// `yaw` unwrapped to within pi of `reference`.
double unwrap_near(double yaw_rad, double reference_rad);

}  // namespace sage::trajectory
