// Test fixture (not part of any library): a one-segment straight-line trajectory.
#pragma once

#include <Eigen/Core>

#include "components/trajectory/poly_trajectory.h"

namespace sage::trajectory::testing {

// Straight line at constant velocity v from p0 for T seconds, yaw 0.
inline PolyTrajectory line(const Eigen::Vector3d& p0, const Eigen::Vector3d& v, double T) {
  PolyTrajectory t;
  PolySegment s;
  s.duration_s = T;
  s.cx = {p0.x(), v.x()};
  s.cy = {p0.y(), v.y()};
  s.cz = {p0.z(), v.z()};
  s.cyaw = {0.0};
  t.segments = {s};
  return t;
}

}  // namespace sage::trajectory::testing
