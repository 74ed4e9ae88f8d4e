// Initial trajectory for the B-spline optimiser (FALCON §8): an A* / shortened waypoint
// path -> truncated to max_length_m -> minimum-jerk piecewise quintic through the
// waypoints -> uniform cubic B-spline fitted to it.
//
//   1. Path: path[0] is replaced by the start position when within start_snap_m of it
//      (A* starts at the start's cell centre), else the start is prepended; consecutive
//      points closer than 1 mm are merged; the path is cut at max_length_m (the cut point
//      is interpolated on the crossing segment).
//   2. Times: per segment the rest-to-rest trapezoid time (L / v + v / a, or 2 sqrt(L / a)
//      when v is never reached); then up to time_allocation_iterations times the min-jerk
//      solution is sampled and all durations are scaled by
//      max(max|v| / v_max, sqrt(max|a| / a_max)) (stops within 2 %).
//   3. Min-jerk: per segment a quintic; start p, v, a and end p, v, a fixed; at each interior
//      waypoint the position is fixed and derivatives 1..4 are continuous. That is the
//      exact minimiser of the integral of |jerk|^2 (one dense linear solve, 6 x segments
//      unknowns, the three axes as right-hand sides).
//   4. Fit: n = clamp(ceil(length / control_point_spacing_m), min_intervals, max_intervals)
//      intervals, dt = T / n. The first and last three control points are fixed exactly by
//      the start state and the end state (boundary_control_points); the others minimise
//      the squared position error at every knot and interval midpoint.
// End state: the requested end velocity / acceleration (default rest) when the whole path
// is used; rest when the path was truncated (the vehicle must be able to stop there).
#pragma once

#include <vector>

#include "components/common/config_fwd.h"
#include "components/common/geometry.h"
#include "components/common/result.h"
#include "components/trajectory/dynamic_limits.h"
#include "components/trajectory/poly_trajectory.h"
#include "components/trajectory/uniform_bspline.h"

namespace sage::trajectory {

// Position, velocity and acceleration at one end of a trajectory (m, m/s, m/s^2; ENU).
struct BoundaryState {
  common::Vec3 position = common::Vec3::Zero();
  common::Vec3 velocity = common::Vec3::Zero();
  common::Vec3 acceleration = common::Vec3::Zero();
};

struct InitialSplineConfig {
  double max_length_m = 7.0;             // path truncation (FALCON)
  double control_point_spacing_m = 0.5;  // target path length per knot interval
  int min_intervals = 8;                 // knot intervals, at least
  int max_intervals = 20;                // at most (<= kMaxSegments: one trajectory_t)
  double min_path_length_m = 0.05;       // shorter paths are rejected (nothing to plan)
  double start_snap_m = 0.5;             // path[0] within this of the start is replaced
  int time_allocation_iterations = 5;    // min-jerk re-timing passes against the limits
};

void declare_config(InitialSplineConfig& c, common::ConfigDeclarer& d);

struct TruncatedPath {
  std::vector<common::Vec3> points;
  double length_m = 0.0;
  bool truncated = false;
};

// Cuts `path` at arc length max_length_m (interpolating the last point) and merges
// consecutive points closer than 1 mm. Points must be finite (not checked here).
TruncatedPath truncate_path(const std::vector<common::Vec3>& path, double max_length_m);

// Rest-to-rest trapezoid time of each segment of `waypoints` under the limits.
std::vector<double> trapezoid_segment_times(const std::vector<common::Vec3>& waypoints,
                                            const DynamicLimits& limits);

// Minimum-jerk piecewise quintic through `waypoints` (>= 2) with the given segment
// durations (> 0), start and end state (start.position / end.position are replaced by the
// first / last waypoint). Returned as a PolyTrajectory with t0 = 0; it may have more than
// kMaxSegments segments (it is not meant for publishing).
common::Result<PolyTrajectory> solve_min_jerk(const std::vector<common::Vec3>& waypoints,
                                              const std::vector<double>& durations_s,
                                              const common::Vec3& start_velocity,
                                              const common::Vec3& start_acceleration,
                                              const common::Vec3& end_velocity,
                                              const common::Vec3& end_acceleration);

// Least-squares B-spline fit of `poly` with `num_intervals` (>= 4) uniform intervals over
// its duration; start and end states of `poly` are met exactly (step 4 above).
common::Result<UniformBspline> fit_uniform_bspline(const PolyTrajectory& poly, int num_intervals);

struct InitialSpline {
  UniformBspline spline;
  PolyTrajectory min_jerk;              // t0 = 0
  std::vector<common::Vec3> waypoints;  // after snapping, merging and truncation
  double path_length_m = 0.0;           // of `waypoints`
  bool truncated = false;
  BoundaryState end;  // the end state the spline meets
};

class InitialSplineBuilder {
 public:
  static common::Result<InitialSplineBuilder> create(const InitialSplineConfig& config,
                                                     const DynamicLimits& limits);

  // Errors: non-finite input (naming the waypoint; the last one is "the goal"), empty
  // path, a path shorter than min_path_length_m, a singular min-jerk system.
  common::Result<InitialSpline> build(
      const BoundaryState& start, const std::vector<common::Vec3>& path,
      const common::Vec3& end_velocity = common::Vec3::Zero(),
      const common::Vec3& end_acceleration = common::Vec3::Zero()) const;

  const InitialSplineConfig& config() const { return config_; }
  const DynamicLimits& limits() const { return limits_; }

 private:
  InitialSplineBuilder(const InitialSplineConfig& c, const DynamicLimits& l)
      : config_(c), limits_(l) {}
  InitialSplineConfig config_;
  DynamicLimits limits_;
};

}  // namespace sage::trajectory
