#include "components/trajectory/feasibility.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace sage::trajectory {

FeasibilityReport check_feasibility(const UniformBspline& position, const UniformBspline1d* yaw,
                                    const DynamicLimits& limits, double tolerance) {
  FeasibilityReport r;
  const std::vector<Eigen::Vector3d> V = position.velocity_control_points();
  for (size_t i = 2; i < V.size(); ++i)
    r.max_velocity_m_s = std::max(r.max_velocity_m_s, V[i].norm());
  const std::vector<Eigen::Vector3d> A = position.acceleration_control_points();
  for (size_t i = 1; i < A.size(); ++i) {
    r.max_acceleration_m_s2 = std::max(r.max_acceleration_m_s2, A[i].norm());
  }
  if (yaw) {
    const std::vector<Eigen::Matrix<double, 1, 1>> R = yaw->velocity_control_points();
    for (size_t i = 2; i < R.size(); ++i) {
      r.max_yaw_rate_rad_s = std::max(r.max_yaw_rate_rad_s, std::abs(R[i][0]));
    }
  }
  const double v_ratio = r.max_velocity_m_s / limits.max_velocity_m_s;
  const double a_ratio = r.max_acceleration_m_s2 / limits.max_acceleration_m_s2;
  const double y_ratio = r.max_yaw_rate_rad_s / limits.max_yaw_rate_rad_s();
  const double worst = std::max({v_ratio, a_ratio, y_ratio});
  r.feasible = worst <= 1.0 + tolerance;
  r.time_scale = std::max({1.0, v_ratio, std::sqrt(a_ratio), y_ratio});
  return r;
}

}  // namespace sage::trajectory
