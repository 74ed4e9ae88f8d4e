// Conversions from VOXL frames to SAGE frames (components/common/frames.h), built on the
// common NED/FRD <-> ENU/FLU functions (no duplicate matrices here).
//
// VOXL conventions (voxl-mpa-reference.md, "Frames"):
//   local     FRD/NED-like: origin on the ground under the CoM at VIO start, z down
//             (MAV_FRAME_LOCAL_NED); SAGE world = ENU: p_enu = (p_ned.y, p_ned.x, -p_ned.z).
//   body      FRD at the CoM; SAGE body = FLU: (x, -y, -z).
//   camera    x right, y down, z out of the lens = already SAGE's optical frame (identity).
// Rotations R_child_to_parent (VOXL) are SAGE's R_parent_from_child.
//   R_enu_flu = R_enu_from_ned * R_ned_frd * R_frd_from_flu.
// Yaw: NED yaw is clockwise from north, ENU yaw counter-clockwise from east:
//   yaw_enu = pi/2 - yaw_ned (wrapped to (-pi, pi]).
//
// pose_vel_6dof_t (vvhub_body_wrt_local): T/R of body FRD in local NED, v in local NED,
// w in body FRD -> Odometry: T_world_body (ENU/FLU), body-frame FLU linear and angular
// velocity. vio_data_t: pose/velocity of the IMU in the VIO frame (taken as local NED-like,
// z down, gravity-aligned), angular velocity in the IMU frame; the body pose follows from the
// IMU-in-body extrinsic, with the lever-arm term in the velocity.
#pragma once

#include <array>

#include "components/common/frames.h"
#include "components/common/geometry.h"
#include "components/common/odometry.h"
#include "components/common/result.h"
#include "components/common/time.h"
#include "platform/voxl/mpa_packets.h"

namespace sage::voxl {

// Vectors and rotations (thin, named wrappers over common/frames.h).
common::Vec3 enu_from_local_ned(const common::Vec3& p_ned);
common::Vec3 flu_from_body_frd(const common::Vec3& v_frd);
// VOXL camera frame -> optical frame: identity (named so call sites say what they mean).
common::Vec3 optical_from_voxl_camera(const common::Vec3& p_cam);
// R_ned_from_frd (VOXL R_child_to_parent for body wrt local) -> R_enu_from_flu.
common::Mat3 R_enu_flu_from_R_ned_frd(const common::Mat3& R_ned_frd);
double yaw_enu_from_yaw_ned(double yaw_ned_rad);
double yaw_ned_from_yaw_enu(double yaw_enu_rad);

// Camera extrinsic: T_body(FRD)_camera (from extrinsics.conf, camera frame already optical)
// -> T_body(FLU)_optical, SAGE's T_body_optical.
common::Isometry3d T_flu_optical_from_T_frd_camera(const common::Isometry3d& T_frd_camera);

// A row-major float[3][3] as a rotation matrix. Fails on non-finite entries or when it is not
// a rotation within `tol` (|R^T R - I|_max > tol or det < 0); the result is re-orthonormalised
// (float storage loses ~1e-7).
common::Result<common::Mat3> rotation_from_row_major(const std::array<float, 9>& r,
                                                     double tol = 1e-3);
common::Result<common::Vec3> finite_vec3(const std::array<float, 3>& v, const char* field);

// Body FRD pose in local NED from a pose_vel_6dof_t (T_local_body, VOXL units).
common::Result<common::Isometry3d> T_ned_frd_from_pose_vel_6dof(const PoseVel6Dof& p);

// pose_vel_6dof_t (body wrt local) -> Odometry. stamp = timestamp_ns + stamp_offset (the
// VOXL monotonic -> SAGE clock offset, injected by the caller). Rejects non-finite values
// and non-rotation matrices.
common::Result<common::Odometry> odometry_from_pose_vel_6dof(
    const PoseVel6Dof& p, common::Duration stamp_offset = common::Duration::zero());

struct VioConversion {
  // Pose of the IMU in body FRD (extrinsics lookup("body", "imu")); identity by default.
  common::Isometry3d T_body_imu = common::Isometry3d::Identity();
  // Reject packets whose state is not OK (FAILED / INITIALIZING).
  bool require_state_ok = true;
  common::Duration stamp_offset = common::Duration::zero();
};

// vio_data_t -> Odometry of the body (ENU/FLU). With T_local_imu from the packet and
// T_body_imu from the extrinsics: T_local_body = T_local_imu * T_body_imu^-1;
// w_body = R_body_imu * w_imu; v_body_origin = v_imu + (R_local_imu w_imu) x (p_body - p_imu)
// in local, then rotated into body FLU.
common::Result<common::Odometry> odometry_from_vio(const VioData& vio,
                                                   const VioConversion& conv = {});

}  // namespace sage::voxl
