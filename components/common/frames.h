// Frame conventions, frame conversions and the pinhole camera model.
//
// Conventions (one everywhere in SAGE; the VOXL bridge converts NED/FRD at the edge):
//   world   ENU: x east, y north, z up. Yaw is about +z, counter-clockwise from +x.
//   body    FLU: x forward, y left, z up (REP 103).
//   optical camera optical frame: x right, y down, z forward (along the optical axis).
//   PX4 / VOXL use NED world (x north, y east, z down) and FRD body (x forward, y right,
//   z down).
//
// Naming: frames in names, read right to left.
//   R_a_from_b  rotation taking a vector expressed in b to the same vector expressed in a.
//   T_a_b       transform (Isometry3d) taking points from b to a: p_a = T_a_b * p_b;
//               equivalently, the pose of frame b in frame a. T_world_body is the
//               vehicle pose. T_a_c = T_a_b * T_b_c.
#pragma once

#include <optional>

#include "components/common/geometry.h"
#include "components/common/result.h"

namespace sage::common {

// ---------------------------------------------------------------- world and body frames

// p_enu = (p_ned.y, p_ned.x, -p_ned.z). Its own inverse.
const Mat3& R_enu_from_ned();
const Mat3& R_ned_from_enu();
// FLU <-> FRD: y and z flip. Its own inverse.
const Mat3& R_flu_from_frd();
const Mat3& R_frd_from_flu();

// Vectors (positions, velocities) between world conventions.
Vec3 enu_from_ned(const Vec3& v_ned);
Vec3 ned_from_enu(const Vec3& v_enu);
// Body-frame vectors (body rates, accelerations) between body conventions.
Vec3 flu_from_frd(const Vec3& v_frd);
Vec3 frd_from_flu(const Vec3& v_flu);

// Vehicle pose conversions: T_ned_frd (FRD body in the NED world, as PX4/VOXL report)
// <-> T_enu_flu (FLU body in the ENU world, SAGE's T_world_body).
//   T_enu_flu = R_enu_from_ned * T_ned_frd * R_frd_from_flu
Isometry3d T_enu_flu_from_T_ned_frd(const Isometry3d& T_ned_frd);
Isometry3d T_ned_frd_from_T_enu_flu(const Isometry3d& T_enu_flu);
Pose enu_flu_from_ned_frd(const Pose& pose_ned_frd);
Pose ned_frd_from_enu_flu(const Pose& pose_enu_flu);
Quat q_enu_flu_from_q_ned_frd(const Quat& q_ned_frd);
Quat q_ned_frd_from_q_enu_flu(const Quat& q_enu_flu);

// ---------------------------------------------------------------- camera frames

// Forward-looking camera: optical z = body x, optical x = -body y, optical y = -body z.
// Columns are the optical axes expressed in the body frame.
const Mat3& R_body_from_optical();
const Mat3& R_optical_from_body();

// Pose of a forward-looking camera's optical frame in the body frame, mounted at
// `t_body_optical_m` and pitched down by `pitch_down_rad` (positive = looking down).
Isometry3d T_body_optical(const Vec3& t_body_optical_m, double pitch_down_rad = 0.0);

// ---------------------------------------------------------------- pinhole camera

// Undistorted pinhole model in the optical frame. Pixel coordinates follow OpenCV / ROS
// CameraInfo: (u, v) = (column, row), integer values at pixel centres, so the image spans
// u in [-0.5, width - 0.5), v in [-0.5, height - 0.5).
struct PinholeIntrinsics {
  int width = 0;    // px
  int height = 0;   // px
  double fx = 0.0;  // px
  double fy = 0.0;  // px
  double cx = 0.0;  // px
  double cy = 0.0;  // px

  // width, height > 0; fx, fy > 0 and finite; cx, cy finite and inside the image.
  Status validate() const;

  // Pinhole from a horizontal field of view, square pixels, centred principal point.
  static Result<PinholeIntrinsics> from_horizontal_fov(int width, int height, double hfov_rad);
  // From a row-major 3x3 K (CameraInfo.k).
  static Result<PinholeIntrinsics> from_k(int width, int height, const double (&k)[9]);

  // Pixel of a point in the optical frame; nullopt if z <= 0, not finite, or outside the
  // image.
  std::optional<Vec2> project(const Vec3& p_optical) const;
  // Pixel without the image-bounds check (still nullopt if z <= 0).
  std::optional<Vec2> project_unbounded(const Vec3& p_optical) const;
  // Point in the optical frame at pixel (u, v) with z = depth_m (depth along the optical
  // axis, as in depth images; not the ray length).
  Vec3 unproject(double u, double v, double depth_m) const;
  // Unit-length viewing ray through pixel (u, v), in the optical frame.
  Vec3 ray(double u, double v) const;
  bool in_image(const Vec2& uv) const;

  double horizontal_fov_rad() const;
  double vertical_fov_rad() const;
  Mat3 K() const;
};

}  // namespace sage::common
