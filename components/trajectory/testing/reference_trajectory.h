// Test-only oracles for the trajectory component (not part of any library):
//   - de_boor(): textbook de Boor evaluation of a B-spline of any degree on an explicit
//     knot vector, derivatives through the derivative-spline control points
//     Q_i = p (P_{i+1} - P_i) / (t_{i+p+1} - t_{i+1}) (independent of the matrix form used
//     by UniformBsplineT),
//   - integrate_jerk_squared(): numeric integral of |jerk|^2 of a PolyTrajectory.
#pragma once

#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "components/trajectory/poly_trajectory.h"

namespace sage::trajectory::testing {

// Value of the degree-p spline with control points P (dim x N) and knots t (N + p + 1
// entries) at x, for derivative `order`; x must be in [t_p, t_N].
inline Eigen::VectorXd de_boor(const Eigen::MatrixXd& P, const std::vector<double>& t, int p,
                               double x, int order) {
  if (order > 0) {
    // Derivative spline: degree p - 1, knots t[1 .. end-1].
    const int N = static_cast<int>(P.cols());
    Eigen::MatrixXd Q(P.rows(), N - 1);
    for (int i = 0; i + 1 < N; ++i) {
      Q.col(i) = p * (P.col(i + 1) - P.col(i)) /
                 (t[static_cast<size_t>(i + p + 1)] - t[static_cast<size_t>(i + 1)]);
    }
    const std::vector<double> tq(t.begin() + 1, t.end() - 1);
    return de_boor(Q, tq, p - 1, x, order - 1);
  }
  const int N = static_cast<int>(P.cols());
  // Knot interval k with t_k <= x < t_{k+1}, k in [p, N - 1].
  int k = p;
  while (k + 1 < N && x >= t[static_cast<size_t>(k + 1)]) ++k;
  std::vector<Eigen::VectorXd> d;
  for (int j = 0; j <= p; ++j) d.push_back(P.col(j + k - p));
  for (int r = 1; r <= p; ++r) {
    for (int j = p; j >= r; --j) {
      const double lo = t[static_cast<size_t>(j + k - p)];
      const double hi = t[static_cast<size_t>(j + 1 + k - r)];
      const double a = (x - lo) / (hi - lo);
      d[static_cast<size_t>(j)] =
          (1.0 - a) * d[static_cast<size_t>(j - 1)] + a * d[static_cast<size_t>(j)];
    }
  }
  return d[static_cast<size_t>(p)];
}

// Integral of |third derivative|^2 of the trajectory (Simpson, `n` even steps per segment).
inline double integrate_jerk_squared(const PolyTrajectory& traj, int n = 200) {
  auto jerk = [](const std::vector<double>& c, double t) {
    double j = 0.0;
    for (size_t k = 3; k < c.size(); ++k) {
      j += static_cast<double>(k * (k - 1) * (k - 2)) * c[k] *
           std::pow(t, static_cast<double>(k - 3));
    }
    return j;
  };
  double total = 0.0;
  for (const PolySegment& s : traj.segments) {
    const double h = s.duration_s / n;
    for (int i = 0; i <= n; ++i) {
      const double t = i * h;
      const double w = (i == 0 || i == n) ? 1.0 : (i % 2 ? 4.0 : 2.0);
      const double jx = jerk(s.cx, t), jy = jerk(s.cy, t), jz = jerk(s.cz, t);
      total += w * (jx * jx + jy * jy + jz * jz) * h / 3.0;
    }
  }
  return total;
}

}  // namespace sage::trajectory::testing
