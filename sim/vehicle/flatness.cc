#include "sim/vehicle/flatness.h"

#include <cmath>

namespace sage::sim {

common::Quat attitude_from_flat_outputs(const common::Vec3& acceleration_m_s2, double yaw_rad) {
  using common::Vec3;
  Vec3 thrust = acceleration_m_s2 + Vec3(0.0, 0.0, kGravity_m_s2);
  const double n = thrust.norm();
  const Vec3 z_b = n > 1e-9 ? Vec3(thrust / n) : Vec3::UnitZ();
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  const Vec3 x_c(c, s, 0.0);   // heading in the horizontal plane
  const Vec3 y_c(-s, c, 0.0);  // its left
  Vec3 y_b = z_b.cross(x_c);
  Vec3 x_b;
  if (y_b.norm() > 1e-9) {
    y_b.normalize();
    x_b = y_b.cross(z_b);
  } else {
    x_b = y_c.cross(z_b).normalized();
    y_b = z_b.cross(x_b);
  }
  common::Mat3 R;
  R.col(0) = x_b;
  R.col(1) = y_b;
  R.col(2) = z_b;
  return common::Quat(R).normalized();
}

}  // namespace sage::sim
