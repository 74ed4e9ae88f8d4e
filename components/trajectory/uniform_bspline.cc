#include "components/trajectory/uniform_bspline.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <string>
#include <utility>

namespace sage::trajectory {

namespace {

// Basis matrix M (rows: powers of u, columns: P_i..P_{i+3}).
constexpr double kM[4][4] = {{1.0 / 6.0, 4.0 / 6.0, 1.0 / 6.0, 0.0},
                             {-3.0 / 6.0, 0.0, 3.0 / 6.0, 0.0},
                             {3.0 / 6.0, -6.0 / 6.0, 3.0 / 6.0, 0.0},
                             {-1.0 / 6.0, 3.0 / 6.0, -3.0 / 6.0, 1.0 / 6.0}};

}  // namespace

template <int Dim>
common::Result<UniformBsplineT<Dim>> UniformBsplineT<Dim>::create(std::vector<Point> control_points,
                                                                  double knot_span_s) {
  if (control_points.size() < 4) {
    return common::Error{"B-spline: need >= 4 control points, got " +
                         std::to_string(control_points.size())};
  }
  if (!std::isfinite(knot_span_s) || knot_span_s <= 0.0) {
    return common::Error{"B-spline: knot span must be finite and > 0, got " +
                         std::to_string(knot_span_s)};
  }
  for (size_t i = 0; i < control_points.size(); ++i) {
    if (!control_points[i].allFinite()) {
      return common::Error{"B-spline: control point " + std::to_string(i) + " is not finite"};
    }
  }
  return UniformBsplineT(std::move(control_points), knot_span_s);
}

template <int Dim>
typename UniformBsplineT<Dim>::Point UniformBsplineT<Dim>::evaluate(double t_s, int order) const {
  assert(order >= 0 && order <= 3);
  const int n = num_intervals();
  const double s = std::clamp(t_s / dt_, 0.0, static_cast<double>(n));
  const int i = std::min(static_cast<int>(std::floor(s)), n - 1);
  const double u = s - i;
  // d^order/du^order of [1 u u^2 u^3], then chain rule 1 / dt^order.
  double pw[4] = {0.0, 0.0, 0.0, 0.0};
  switch (order) {
    case 0:
      pw[0] = 1.0;
      pw[1] = u;
      pw[2] = u * u;
      pw[3] = u * u * u;
      break;
    case 1:
      pw[1] = 1.0;
      pw[2] = 2.0 * u;
      pw[3] = 3.0 * u * u;
      break;
    case 2:
      pw[2] = 2.0;
      pw[3] = 6.0 * u;
      break;
    default:
      pw[3] = 6.0;
      break;
  }
  Point out = Point::Zero();
  for (int j = 0; j < 4; ++j) {
    double b = 0.0;
    for (int k = 0; k < 4; ++k) b += pw[k] * kM[k][j];
    out += b * points_[static_cast<size_t>(i + j)];
  }
  return out / std::pow(dt_, order);
}

template <int Dim>
std::vector<typename UniformBsplineT<Dim>::Point> UniformBsplineT<Dim>::velocity_control_points()
    const {
  std::vector<Point> v;
  v.reserve(points_.size() - 1);
  for (size_t i = 0; i + 1 < points_.size(); ++i) v.push_back((points_[i + 1] - points_[i]) / dt_);
  return v;
}

template <int Dim>
std::vector<typename UniformBsplineT<Dim>::Point>
UniformBsplineT<Dim>::acceleration_control_points() const {
  std::vector<Point> a;
  a.reserve(points_.size() - 2);
  const double inv = 1.0 / (dt_ * dt_);
  for (size_t i = 0; i + 2 < points_.size(); ++i) {
    a.push_back((points_[i + 2] - 2.0 * points_[i + 1] + points_[i]) * inv);
  }
  return a;
}

template <int Dim>
std::array<typename UniformBsplineT<Dim>::Point, 4> UniformBsplineT<Dim>::interval_coefficients(
    int i) const {
  assert(i >= 0 && i < num_intervals());
  std::array<Point, 4> c;
  double scale = 1.0;  // 1 / dt^k
  for (int k = 0; k < 4; ++k) {
    c[static_cast<size_t>(k)] = Point::Zero();
    for (int j = 0; j < 4; ++j)
      c[static_cast<size_t>(k)] += kM[k][j] * points_[static_cast<size_t>(i + j)];
    c[static_cast<size_t>(k)] *= scale;
    scale /= dt_;
  }
  return c;
}

template <int Dim>
void UniformBsplineT<Dim>::set_control_point(int i, const Point& p) {
  assert(i >= 0 && i < num_control_points() && p.allFinite());
  points_[static_cast<size_t>(i)] = p;
}

template <int Dim>
void UniformBsplineT<Dim>::set_knot_span_s(double dt_s) {
  assert(std::isfinite(dt_s) && dt_s > 0.0);
  dt_ = dt_s;
}

template class UniformBsplineT<1>;
template class UniformBsplineT<3>;

std::array<double, 6> quintic_hermite(double p0, double v0, double a0, double p1, double v1,
                                      double a1, double T) {
  const double T2 = T * T;
  const double T3 = T2 * T;
  const double dp = p1 - p0;
  return {p0,
          v0,
          0.5 * a0,
          (20.0 * dp - (8.0 * v1 + 12.0 * v0) * T - (3.0 * a0 - a1) * T2) / (2.0 * T3),
          (-30.0 * dp + (14.0 * v1 + 16.0 * v0) * T + (3.0 * a0 - 2.0 * a1) * T2) / (2.0 * T3 * T),
          (12.0 * dp - 6.0 * (v1 + v0) * T - (a0 - a1) * T2) / (2.0 * T3 * T2)};
}

YawState yaw_state(const UniformBspline1d& yaw, double t_s) {
  YawState s;
  if (t_s < 0.0) {
    s.yaw_rad = yaw.position(0.0)[0];
    return s;
  }
  if (t_s > yaw.duration_s()) {
    s.yaw_rad = yaw.position(yaw.duration_s())[0];
    return s;
  }
  s.yaw_rad = yaw.position(t_s)[0];
  s.rate_rad_s = yaw.velocity(t_s)[0];
  s.acc_rad_s2 = yaw.acceleration(t_s)[0];
  return s;
}

namespace {

// One PolyTrajectory per chunk of <= kMaxSegments intervals; yaw_of(a, b) gives cyaw for
// the global time interval [a, b].
template <typename YawFn>
std::vector<PolyTrajectory> convert(const UniformBspline& position, common::Time t0, uint32_t id,
                                    YawFn yaw_of) {
  const int n = position.num_intervals();
  const double dt = position.knot_span_s();
  const int chunk = static_cast<int>(PolyTrajectoryLimits::kMaxSegments);
  std::vector<PolyTrajectory> out;
  for (int first = 0; first < n; first += chunk) {
    PolyTrajectory traj;
    traj.t0 = t0 + common::Duration::from_seconds(first * dt);
    traj.id = id + static_cast<uint32_t>(out.size());
    for (int i = first; i < std::min(n, first + chunk); ++i) {
      const std::array<Eigen::Vector3d, 4> c = position.interval_coefficients(i);
      PolySegment seg;
      seg.duration_s = dt;
      for (const Eigen::Vector3d& ck : c) {
        seg.cx.push_back(ck.x());
        seg.cy.push_back(ck.y());
        seg.cz.push_back(ck.z());
      }
      seg.cyaw = yaw_of(i * dt, (i + 1) * dt);
      traj.segments.push_back(std::move(seg));
    }
    out.push_back(std::move(traj));
  }
  return out;
}

}  // namespace

std::vector<PolyTrajectory> to_poly_trajectories(const UniformBspline& position,
                                                 const UniformBspline1d& yaw, common::Time t0,
                                                 uint32_t id) {
  return convert(position, t0, id, [&yaw](double a, double b) {
    const YawState s0 = yaw_state(yaw, a);
    const YawState s1 = yaw_state(yaw, b);
    const std::array<double, 6> c = quintic_hermite(
        s0.yaw_rad, s0.rate_rad_s, s0.acc_rad_s2, s1.yaw_rad, s1.rate_rad_s, s1.acc_rad_s2, b - a);
    return std::vector<double>(c.begin(), c.end());
  });
}

std::vector<PolyTrajectory> to_poly_trajectories(const UniformBspline& position,
                                                 double constant_yaw_rad, common::Time t0,
                                                 uint32_t id) {
  return convert(position, t0, id, [constant_yaw_rad](double, double) {
    return std::vector<double>{constant_yaw_rad};
  });
}

PolyTrajectory to_poly_trajectory(const UniformBspline& position, const UniformBspline1d& yaw,
                                  common::Time t0, uint32_t id) {
  return to_poly_trajectories(position, yaw, t0, id).front();
}

}  // namespace sage::trajectory
