// Geometry basics on Eigen: aliases, Pose, checked quaternions, yaw, axis-aligned boxes.
// Frame conventions and conversions are in frames.h.
#pragma once

#include <limits>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "components/common/result.h"

namespace sage::common {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Vec3f = Eigen::Vector3f;
using Vec3i = Eigen::Vector3i;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;
using Isometry3d = Eigen::Isometry3d;

inline constexpr double kPi = 3.14159265358979323846;

// A rigid pose: position and orientation of a child frame in a parent frame. As a
// transform it maps points from child to parent: p_parent = T * p_child (see frames.h).
struct Pose {
  Vec3 position = Vec3::Zero();
  Quat orientation = Quat::Identity();  // unit quaternion

  static Pose from_isometry(const Isometry3d& T);
  Isometry3d to_isometry() const;
};

bool is_finite(const Vec3& v);

// Quaternion from ROS / message order (x, y, z, w; Eigen's constructor takes w first).
// Rejects NaN/Inf and |norm - 1| > tol; normalises within tol.
Result<Quat> checked_quaternion(double x, double y, double z, double w, double tol = 1e-3);

// Wraps an angle to (-pi, pi].
double wrap_angle(double rad);

// Yaw (rotation about +z, counter-clockwise from +x, ENU) of the ZYX Euler decomposition,
// in (-pi, pi]. For a level vehicle this is its heading.
double yaw_from_quaternion(const Quat& q);
// Pure rotation by `yaw_rad` about +z.
Quat quaternion_from_yaw(double yaw_rad);

// Closed box [min, max] on every axis. The default box is empty (min = +inf, max = -inf),
// so expand() builds a bounding box from points.
struct AxisAlignedBox {
  Vec3 min = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 max = Vec3::Constant(-std::numeric_limits<double>::infinity());

  // True if min > max on some axis. A single point (min == max) is not empty.
  bool is_empty() const;
  bool contains(const Vec3& p) const;              // inclusive bounds
  bool contains(const AxisAlignedBox& b) const;    // b entirely inside; empty b is inside
  bool intersects(const AxisAlignedBox& b) const;  // touching faces count
  double volume() const;                           // 0 for an empty box
  Vec3 size() const;                               // zero for an empty box
  Vec3 center() const;                             // asserts !is_empty()
  // Grows the box to include p / b.
  void expand(const Vec3& p);
  void expand(const AxisAlignedBox& b);
  // A copy grown by `margin_m` on every side (shrunk if negative).
  AxisAlignedBox inflated(double margin_m) const;
  // Intersection (may be empty).
  AxisAlignedBox intersection(const AxisAlignedBox& b) const;
  Vec3 clamp(const Vec3& p) const;  // nearest point inside; asserts !is_empty()
};

std::string to_string(const Vec3& v);  // "[1, 2, 3]"
std::string to_string(const AxisAlignedBox& b);

}  // namespace sage::common
