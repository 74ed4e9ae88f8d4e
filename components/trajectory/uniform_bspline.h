// Uniform cubic B-splines (position: 3-D, yaw: 1-D) and their exact conversion to
// PolyTrajectory.
//
// N >= 4 control points P_0..P_{N-1}, knot span dt; the spline covers t in [0, (N-3) dt]
// (knots t_j = (j - 3) dt). On interval i (t in [i dt, (i+1) dt], u = t / dt - i):
//   p(t) = [1 u u^2 u^3] M [P_i P_{i+1} P_{i+2} P_{i+3}]^T,
//   M = 1/6 [[1 4 1 0], [-3 0 3 0], [3 -6 3 0], [-1 3 -3 1]]
// Derivatives are splines of lower degree on the difference points (used for the limit
// checks through the convex-hull property):
//   V_i = (P_{i+1} - P_i) / dt            (N-1 points, quadratic: |v(t)| <= max |V_i|)
//   A_i = (P_{i+2} - 2 P_{i+1} + P_i) / dt^2  (N-2 points, linear: max |a(t)| = max |A_i|)
// Boundary state (t = 0 from P_0..P_2, t = T from P_{N-3}..P_{N-1}):
//   p = (Q0 + 4 Q1 + Q2) / 6,  v = (Q2 - Q0) / (2 dt),  a = (Q0 - 2 Q1 + Q2) / dt^2
// and its inverse boundary_control_points().
//
// PolyTrajectory conversion: each knot interval becomes one cubic segment (exact, time
// restarting at 0). A trajectory_t holds at most PolyTrajectoryLimits::kMaxSegments (20)
// segments: to_poly_trajectories() emits consecutive trajectories of <= 20 intervals
// (trajectory k starts at t0 + 20 k dt and has id + k); to_poly_trajectory() returns only
// the first one (the first 20 dt seconds; the planner sizes splines to <= 20 intervals).
//
// Yaw is its own 1-D spline with its own knots. On each position segment [a, b] the cyaw
// polynomial is the quintic Hermite interpolant of the yaw spline's value, rate and
// acceleration at a and b: exact (up to rounding) when no yaw knot lies inside (a, b)
// (a cubic is its own quintic Hermite interpolant), C2-continuous across segments always,
// otherwise an approximation whose error the tests bound. Outside [0, T_yaw] the yaw
// holds its end value with zero rate.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "components/common/result.h"
#include "components/common/time.h"
#include "components/trajectory/poly_trajectory.h"

namespace sage::trajectory {

template <int Dim>
class UniformBsplineT {
 public:
  using Point = Eigen::Matrix<double, Dim, 1>;

  // N >= 4 finite control points, knot span finite and > 0.
  static common::Result<UniformBsplineT> create(std::vector<Point> control_points,
                                                double knot_span_s);

  int num_control_points() const { return static_cast<int>(points_.size()); }
  int num_intervals() const { return num_control_points() - 3; }
  double knot_span_s() const { return dt_; }
  double duration_s() const { return dt_ * num_intervals(); }
  const std::vector<Point>& control_points() const { return points_; }

  // Derivative `order` (0..3) at t, clamped to [0, duration_s()]. A time on a knot
  // belongs to the later interval (the last knot to the last interval).
  Point evaluate(double t_s, int order) const;
  Point position(double t_s) const { return evaluate(t_s, 0); }
  Point velocity(double t_s) const { return evaluate(t_s, 1); }
  Point acceleration(double t_s) const { return evaluate(t_s, 2); }
  Point jerk(double t_s) const { return evaluate(t_s, 3); }

  // V_i and A_i above.
  std::vector<Point> velocity_control_points() const;
  std::vector<Point> acceleration_control_points() const;

  // Coefficients c_0..c_3 (increasing order) of interval i in local time tau in [0, dt].
  std::array<Point, 4> interval_coefficients(int i) const;

  // Mutators keep the invariants (asserted): finite values, dt > 0.
  void set_control_point(int i, const Point& p);
  void set_knot_span_s(double dt_s);

 private:
  UniformBsplineT(std::vector<Point> points, double dt) : points_(std::move(points)), dt_(dt) {}

  std::vector<Point> points_;
  double dt_ = 1.0;
};

using UniformBspline = UniformBsplineT<3>;
using UniformBspline1d = UniformBsplineT<1>;

extern template class UniformBsplineT<1>;
extern template class UniformBsplineT<3>;

// Control points Q0, Q1, Q2 giving position p, velocity v, acceleration a at the spline end
// they belong to, for knot span dt (formulas above). Same at t = 0 and t = T.
template <typename Vec>
std::array<Vec, 3> boundary_control_points(const Vec& p, const Vec& v, const Vec& a, double dt) {
  const double dt2 = dt * dt;
  return {p - v * dt + a * (dt2 / 3.0), p - a * (dt2 / 6.0), p + v * dt + a * (dt2 / 3.0)};
}

// Coefficients (increasing order) of the quintic with the given value, first and second
// derivative at 0 and at T > 0.
std::array<double, 6> quintic_hermite(double p0, double v0, double a0, double p1, double v1,
                                      double a1, double T);

// Exact per-interval conversion (see the header comment). `yaw` may have a different
// duration and knot span; without one, cyaw = {constant_yaw_rad}.
std::vector<PolyTrajectory> to_poly_trajectories(const UniformBspline& position,
                                                 const UniformBspline1d& yaw, common::Time t0,
                                                 uint32_t id);
std::vector<PolyTrajectory> to_poly_trajectories(const UniformBspline& position,
                                                 double constant_yaw_rad, common::Time t0,
                                                 uint32_t id);
// The first <= kMaxSegments intervals only (everything when the spline fits).
PolyTrajectory to_poly_trajectory(const UniformBspline& position, const UniformBspline1d& yaw,
                                  common::Time t0, uint32_t id);

// Yaw value, rate and acceleration of the spline at t, holding the end values (rate and
// acceleration zero) outside [0, duration_s()].
struct YawState {
  double yaw_rad = 0.0, rate_rad_s = 0.0, acc_rad_s2 = 0.0;
};
YawState yaw_state(const UniformBspline1d& yaw, double t_s);

}  // namespace sage::trajectory
