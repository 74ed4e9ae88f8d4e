#include "components/common/geometry.h"

#include <cassert>
#include <cmath>
#include <sstream>

namespace sage::common {

Pose Pose::from_isometry(const Isometry3d& T) {
  Pose p;
  p.position = T.translation();
  p.orientation = Quat(T.rotation()).normalized();
  return p;
}

Isometry3d Pose::to_isometry() const {
  Isometry3d T = Isometry3d::Identity();
  T.linear() = orientation.normalized().toRotationMatrix();
  T.translation() = position;
  return T;
}

bool is_finite(const Vec3& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

Result<Quat> checked_quaternion(double x, double y, double z, double w, double tol) {
  if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z) || !std::isfinite(w)) {
    std::ostringstream s;
    s << "quaternion (x, y, z, w) = (" << x << ", " << y << ", " << z << ", " << w
      << ") is not finite";
    return Error{s.str()};
  }
  const double norm = std::sqrt(x * x + y * y + z * z + w * w);
  if (!(std::abs(norm - 1.0) <= tol)) {
    std::ostringstream s;
    s << "quaternion norm " << norm << " is not 1 (tolerance " << tol << ")";
    return Error{s.str()};
  }
  return Quat(w / norm, x / norm, y / norm, z / norm);
}

double wrap_angle(double rad) {
  double a = std::remainder(rad, 2.0 * kPi);  // [-pi, pi]
  if (a <= -kPi) a += 2.0 * kPi;
  return a;
}

double yaw_from_quaternion(const Quat& q) {
  const Quat n = q.normalized();
  const double siny_cosp = 2.0 * (n.w() * n.z() + n.x() * n.y());
  const double cosy_cosp = 1.0 - 2.0 * (n.y() * n.y() + n.z() * n.z());
  return wrap_angle(std::atan2(siny_cosp, cosy_cosp));
}

Quat quaternion_from_yaw(double yaw_rad) {
  return Quat(std::cos(0.5 * yaw_rad), 0.0, 0.0, std::sin(0.5 * yaw_rad));
}

bool AxisAlignedBox::is_empty() const { return (min.array() > max.array()).any(); }

bool AxisAlignedBox::contains(const Vec3& p) const {
  return (p.array() >= min.array()).all() && (p.array() <= max.array()).all();
}

bool AxisAlignedBox::contains(const AxisAlignedBox& b) const {
  if (b.is_empty()) return true;
  return contains(b.min) && contains(b.max);
}

bool AxisAlignedBox::intersects(const AxisAlignedBox& b) const {
  if (is_empty() || b.is_empty()) return false;
  return (min.array() <= b.max.array()).all() && (b.min.array() <= max.array()).all();
}

Vec3 AxisAlignedBox::size() const {
  if (is_empty()) return Vec3::Zero();
  return max - min;
}

double AxisAlignedBox::volume() const { return size().prod(); }

Vec3 AxisAlignedBox::center() const {
  assert(!is_empty());
  return 0.5 * (min + max);
}

void AxisAlignedBox::expand(const Vec3& p) {
  min = min.cwiseMin(p);
  max = max.cwiseMax(p);
}

void AxisAlignedBox::expand(const AxisAlignedBox& b) {
  if (b.is_empty()) return;
  expand(b.min);
  expand(b.max);
}

AxisAlignedBox AxisAlignedBox::inflated(double margin_m) const {
  if (is_empty()) return *this;
  return AxisAlignedBox{min - Vec3::Constant(margin_m), max + Vec3::Constant(margin_m)};
}

AxisAlignedBox AxisAlignedBox::intersection(const AxisAlignedBox& b) const {
  return AxisAlignedBox{min.cwiseMax(b.min), max.cwiseMin(b.max)};
}

Vec3 AxisAlignedBox::clamp(const Vec3& p) const {
  assert(!is_empty());
  return p.cwiseMax(min).cwiseMin(max);
}

std::string to_string(const Vec3& v) {
  std::ostringstream s;
  s << "[" << v.x() << ", " << v.y() << ", " << v.z() << "]";
  return s.str();
}

std::string to_string(const AxisAlignedBox& b) {
  if (b.is_empty()) return "{empty}";
  return "{min " + to_string(b.min) + ", max " + to_string(b.max) + "}";
}

}  // namespace sage::common
