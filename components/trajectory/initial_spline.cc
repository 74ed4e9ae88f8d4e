#include "components/trajectory/initial_spline.h"

#include "components/common/config.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include <Eigen/Dense>

namespace sage::trajectory {

using common::Error;
using common::Result;
using common::Vec3;

void declare_config(InitialSplineConfig& c, common::ConfigDeclarer& d) {
  d.name("InitialSplineConfig");
  d.field("max_length_m", c.max_length_m, "m").greater_than(0.0);
  d.field("control_point_spacing_m", c.control_point_spacing_m, "m").in_range(0.05, 5.0);
  d.field("min_intervals", c.min_intervals, "intervals").in_range(4, 20);
  d.field("max_intervals", c.max_intervals, "intervals")
      .in_range(4, static_cast<int>(PolyTrajectoryLimits::kMaxSegments));
  d.field("min_path_length_m", c.min_path_length_m, "m").greater_than(0.0);
  d.field("start_snap_m", c.start_snap_m, "m").at_least(0.0);
  d.field("time_allocation_iterations", c.time_allocation_iterations, "iterations").in_range(0, 50);
  d.check(c.min_intervals <= c.max_intervals, "min_intervals must be <= max_intervals");
  d.check(c.min_path_length_m < c.max_length_m, "min_path_length_m must be < max_length_m");
}

namespace {

constexpr double kMergeDistanceM = 1e-3;

// d^k/dtau^k of tau^j for j = 0..5, as a row.
std::array<double, 6> derivative_row(int k, double tau) {
  std::array<double, 6> row{};
  for (int j = k; j < 6; ++j) {
    double f = 1.0;
    for (int m = 0; m < k; ++m) f *= static_cast<double>(j - m);
    row[static_cast<size_t>(j)] = f * std::pow(tau, j - k);
  }
  return row;
}

struct Extremes {
  double max_speed = 0.0;
  double max_acc = 0.0;
};

Extremes sample_extremes(const PolyTrajectory& p) {
  constexpr int kSamplesPerSegment = 32;
  Extremes e;
  for (const PolySegment& s : p.segments) {
    for (int k = 0; k <= kSamplesPerSegment; ++k) {
      const Setpoint sp = s.sample(s.duration_s * k / kSamplesPerSegment);
      e.max_speed = std::max(e.max_speed, sp.velocity.norm());
      e.max_acc = std::max(e.max_acc, sp.acceleration.norm());
    }
  }
  return e;
}

}  // namespace

TruncatedPath truncate_path(const std::vector<Vec3>& path, double max_length_m) {
  TruncatedPath out;
  if (path.empty()) return out;
  out.points.push_back(path.front());
  for (size_t i = 1; i < path.size(); ++i) {
    const Vec3& a = out.points.back();
    const double seg = (path[i] - a).norm();
    if (seg < kMergeDistanceM) {
      // Keep the later point when it is the last one (it is the goal).
      if (i + 1 == path.size() && out.points.size() > 1) out.points.back() = path[i];
      continue;
    }
    if (out.length_m + seg > max_length_m) {
      const double f = (max_length_m - out.length_m) / seg;
      const Vec3 cut = a + f * (path[i] - a);
      if ((cut - a).norm() >= kMergeDistanceM) {
        out.points.push_back(cut);
      } else if (out.points.size() > 1) {
        out.points.back() = cut;
      }
      out.length_m = max_length_m;
      out.truncated = true;
      return out;
    }
    out.points.push_back(path[i]);
    out.length_m += seg;
  }
  return out;
}

std::vector<double> trapezoid_segment_times(const std::vector<Vec3>& waypoints,
                                            const DynamicLimits& limits) {
  const double v = limits.max_velocity_m_s;
  const double a = limits.max_acceleration_m_s2;
  std::vector<double> t;
  for (size_t i = 1; i < waypoints.size(); ++i) {
    const double L = (waypoints[i] - waypoints[i - 1]).norm();
    t.push_back(L >= v * v / a ? L / v + v / a : 2.0 * std::sqrt(L / a));
  }
  return t;
}

Result<PolyTrajectory> solve_min_jerk(const std::vector<Vec3>& waypoints,
                                      const std::vector<double>& durations_s,
                                      const Vec3& start_velocity, const Vec3& start_acceleration,
                                      const Vec3& end_velocity, const Vec3& end_acceleration) {
  if (waypoints.size() < 2) return Error{"min-jerk: need >= 2 waypoints"};
  const int m = static_cast<int>(waypoints.size()) - 1;
  if (durations_s.size() != static_cast<size_t>(m)) {
    return Error{"min-jerk: " + std::to_string(durations_s.size()) + " durations for " +
                 std::to_string(m) + " segments"};
  }
  for (double d : durations_s) {
    if (!std::isfinite(d) || d <= 0.0) {
      return Error{"min-jerk: segment durations must be finite and > 0"};
    }
  }
  const int n = 6 * m;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(n, 3);
  int r = 0;
  auto put = [&](int seg, int k, double tau, double sign) {
    const std::array<double, 6> row = derivative_row(k, tau);
    for (int j = 0; j < 6; ++j) A(r, 6 * seg + j) += sign * row[static_cast<size_t>(j)];
  };
  const Vec3 start_state[3] = {waypoints.front(), start_velocity, start_acceleration};
  const Vec3 end_state[3] = {waypoints.back(), end_velocity, end_acceleration};
  for (int k = 0; k < 3; ++k, ++r) {
    put(0, k, 0.0, 1.0);
    b.row(r) = start_state[k].transpose();
  }
  for (int s = 0; s + 1 < m; ++s) {
    const double T = durations_s[static_cast<size_t>(s)];
    const Vec3& w = waypoints[static_cast<size_t>(s) + 1];
    put(s, 0, T, 1.0);
    b.row(r++) = w.transpose();
    put(s + 1, 0, 0.0, 1.0);
    b.row(r++) = w.transpose();
    for (int k = 1; k <= 4; ++k, ++r) {
      put(s, k, T, 1.0);
      put(s + 1, k, 0.0, -1.0);
    }
  }
  for (int k = 0; k < 3; ++k, ++r) {
    put(m - 1, k, durations_s.back(), 1.0);
    b.row(r) = end_state[k].transpose();
  }
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(A);
  if (!lu.isInvertible()) return Error{"min-jerk: singular system"};
  const Eigen::MatrixXd x = lu.solve(b);
  if (!x.allFinite()) return Error{"min-jerk: non-finite solution"};

  PolyTrajectory out;
  for (int s = 0; s < m; ++s) {
    PolySegment seg;
    seg.duration_s = durations_s[static_cast<size_t>(s)];
    for (int j = 0; j < 6; ++j) {
      seg.cx.push_back(x(6 * s + j, 0));
      seg.cy.push_back(x(6 * s + j, 1));
      seg.cz.push_back(x(6 * s + j, 2));
    }
    seg.cyaw = {0.0};
    out.segments.push_back(std::move(seg));
  }
  return out;
}

Result<UniformBspline> fit_uniform_bspline(const PolyTrajectory& poly, int num_intervals) {
  if (poly.segments.empty()) return Error{"B-spline fit: empty polynomial"};
  if (num_intervals < 4) return Error{"B-spline fit: need >= 4 intervals"};
  const int n = num_intervals;
  const double T = poly.duration_s();
  const double dt = T / n;
  if (!std::isfinite(dt) || dt <= 0.0) return Error{"B-spline fit: non-positive duration"};
  const Setpoint s0 = poly.sample_at(0.0);
  // The last segment's own end (sample_at clamps to it as well).
  const PolySegment& last = poly.segments.back();
  const Setpoint s1 = last.sample(last.duration_s);

  const int N = n + 3;
  std::vector<Vec3> P(static_cast<size_t>(N), Vec3::Zero());
  const std::array<Vec3, 3> head =
      boundary_control_points(s0.position, s0.velocity, s0.acceleration, dt);
  const std::array<Vec3, 3> tail =
      boundary_control_points(s1.position, s1.velocity, s1.acceleration, dt);
  for (int k = 0; k < 3; ++k) {
    P[static_cast<size_t>(k)] = head[static_cast<size_t>(k)];
    P[static_cast<size_t>(n + k)] = tail[static_cast<size_t>(k)];
  }
  // Unknowns P_3 .. P_{n-1}; rows at knots k dt (k = 1..n-1) and midpoints (k + 0.5) dt.
  const int unknowns = n - 3;
  if (unknowns > 0) {
    constexpr double kKnot[3] = {1.0 / 6.0, 4.0 / 6.0, 1.0 / 6.0};
    constexpr double kMid[4] = {1.0 / 48.0, 23.0 / 48.0, 23.0 / 48.0, 1.0 / 48.0};
    const int rows = (n - 1) + n;
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(rows, unknowns);
    Eigen::MatrixXd b = Eigen::MatrixXd::Zero(rows, 3);
    int r = 0;
    auto add_row = [&](int first, const double* w, int count, double t) {
      Vec3 rhs = poly.sample_at(t).position;
      for (int j = 0; j < count; ++j) {
        const int idx = first + j;
        if (idx >= 3 && idx <= n - 1) {
          A(r, idx - 3) = w[j];
        } else {
          rhs -= w[j] * P[static_cast<size_t>(idx)];
        }
      }
      b.row(r++) = rhs.transpose();
    };
    for (int k = 1; k <= n - 1; ++k) add_row(k, kKnot, 3, k * dt);
    for (int k = 0; k < n; ++k) add_row(k, kMid, 4, (k + 0.5) * dt);
    const Eigen::MatrixXd x = A.colPivHouseholderQr().solve(b);
    if (!x.allFinite()) return Error{"B-spline fit: non-finite solution"};
    for (int i = 0; i < unknowns; ++i) P[static_cast<size_t>(i + 3)] = x.row(i).transpose();
  }
  return UniformBspline::create(std::move(P), dt);
}

Result<InitialSplineBuilder> InitialSplineBuilder::create(const InitialSplineConfig& config,
                                                          const DynamicLimits& limits) {
  if (common::Status s = common::validate(config); !s.ok()) {
    return Error{"InitialSplineConfig: " + s.error().message};
  }
  if (common::Status s = common::validate(limits); !s.ok()) {
    return Error{"DynamicLimits: " + s.error().message};
  }
  return InitialSplineBuilder(config, limits);
}

Result<InitialSpline> InitialSplineBuilder::build(const BoundaryState& start,
                                                  const std::vector<Vec3>& path,
                                                  const Vec3& end_velocity,
                                                  const Vec3& end_acceleration) const {
  if (!common::is_finite(start.position) || !common::is_finite(start.velocity) ||
      !common::is_finite(start.acceleration)) {
    return Error{"initial spline: start state is not finite"};
  }
  if (!common::is_finite(end_velocity) || !common::is_finite(end_acceleration)) {
    return Error{"initial spline: end velocity / acceleration is not finite"};
  }
  if (path.empty()) return Error{"initial spline: empty path"};
  for (size_t i = 0; i < path.size(); ++i) {
    if (!common::is_finite(path[i])) {
      return Error{"initial spline: path waypoint " + std::to_string(i) +
                   (i + 1 == path.size() ? " (the goal)" : "") + " is not finite"};
    }
  }
  std::vector<Vec3> snapped;
  snapped.reserve(path.size() + 1);
  snapped.push_back(start.position);
  const bool snap = (path.front() - start.position).norm() <= config_.start_snap_m;
  snapped.insert(snapped.end(), path.begin() + (snap ? 1 : 0), path.end());
  if (snap && path.size() == 1) snapped.push_back(path.front());  // goal == path[0]

  TruncatedPath tp = truncate_path(snapped, config_.max_length_m);
  if (tp.points.size() < 2 || tp.length_m < config_.min_path_length_m) {
    return Error{"initial spline: path length " + std::to_string(tp.length_m) + " m is below " +
                 std::to_string(config_.min_path_length_m) + " m"};
  }
  const Vec3 v_end = tp.truncated ? Vec3::Zero() : end_velocity;
  const Vec3 a_end = tp.truncated ? Vec3::Zero() : end_acceleration;

  std::vector<double> times = trapezoid_segment_times(tp.points, limits_);
  Result<PolyTrajectory> poly =
      solve_min_jerk(tp.points, times, start.velocity, start.acceleration, v_end, a_end);
  if (!poly.ok()) return Error{"initial spline: " + poly.error().message};
  for (int it = 0; it < config_.time_allocation_iterations; ++it) {
    const Extremes e = sample_extremes(*poly);
    const double s = std::max(e.max_speed / limits_.max_velocity_m_s,
                              std::sqrt(e.max_acc / limits_.max_acceleration_m_s2));
    if (std::abs(s - 1.0) < 0.02) break;
    const double f = std::clamp(s, 0.5, 4.0);
    for (double& t : times) t *= f;
    Result<PolyTrajectory> next =
        solve_min_jerk(tp.points, times, start.velocity, start.acceleration, v_end, a_end);
    if (!next.ok()) return Error{"initial spline: " + next.error().message};
    poly = std::move(next);
  }
  const int n =
      std::clamp(static_cast<int>(std::ceil(tp.length_m / config_.control_point_spacing_m - 1e-9)),
                 config_.min_intervals, config_.max_intervals);
  Result<UniformBspline> spline = fit_uniform_bspline(*poly, n);
  if (!spline.ok()) return Error{"initial spline: " + spline.error().message};
  BoundaryState end;
  end.position = tp.points.back();
  end.velocity = v_end;
  end.acceleration = a_end;
  return InitialSpline{std::move(spline).value(),
                       std::move(poly).value(),
                       std::move(tp.points),
                       tp.length_m,
                       tp.truncated,
                       end};
}

}  // namespace sage::trajectory
