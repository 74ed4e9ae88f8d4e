#include "platform/voxl/voxl_frames.h"

#include <cmath>
#include <cstdio>
#include <string>

namespace sage::voxl {

using common::Error;
using common::Isometry3d;
using common::Mat3;
using common::Result;
using common::Vec3;

Vec3 enu_from_local_ned(const Vec3& p_ned) { return common::enu_from_ned(p_ned); }
Vec3 flu_from_body_frd(const Vec3& v_frd) { return common::flu_from_frd(v_frd); }
Vec3 optical_from_voxl_camera(const Vec3& p_cam) { return p_cam; }

Mat3 R_enu_flu_from_R_ned_frd(const Mat3& R_ned_frd) {
  return common::R_enu_from_ned() * R_ned_frd * common::R_frd_from_flu();
}

double yaw_enu_from_yaw_ned(double yaw_ned_rad) {
  return common::wrap_angle(common::kPi / 2 - yaw_ned_rad);
}
double yaw_ned_from_yaw_enu(double yaw_enu_rad) {
  return common::wrap_angle(common::kPi / 2 - yaw_enu_rad);
}

Isometry3d T_flu_optical_from_T_frd_camera(const Isometry3d& T_frd_camera) {
  Isometry3d R = Isometry3d::Identity();
  R.linear() = common::R_flu_from_frd();
  return R * T_frd_camera;
}

Result<Mat3> rotation_from_row_major(const std::array<float, 9>& r, double tol) {
  Mat3 R;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double v = static_cast<double>(r[static_cast<size_t>(3 * i + j)]);
      if (!std::isfinite(v)) {
        return Error{"rotation: entry (" + std::to_string(i) + ", " + std::to_string(j) +
                     ") is not finite"};
      }
      R(i, j) = v;
    }
  }
  const double ortho = (R.transpose() * R - Mat3::Identity()).cwiseAbs().maxCoeff();
  const double det = R.determinant();
  if (ortho > tol || det < 0.0) {
    return Error{"rotation: not a rotation matrix (max |R^T R - I| = " + std::to_string(ortho) +
                 ", det = " + std::to_string(det) + ", tol " + std::to_string(tol) + ")"};
  }
  return common::Quat(R).normalized().toRotationMatrix();
}

Result<Vec3> finite_vec3(const std::array<float, 3>& v, const char* field) {
  Vec3 out(static_cast<double>(v[0]), static_cast<double>(v[1]), static_cast<double>(v[2]));
  if (!common::is_finite(out)) {
    return Error{std::string(field) + " " + common::to_string(out) + " is not finite"};
  }
  return out;
}

Result<Isometry3d> T_ned_frd_from_pose_vel_6dof(const PoseVel6Dof& p) {
  auto t = finite_vec3(p.T_child_wrt_parent, "pose_vel_6dof: T_child_wrt_parent");
  if (!t.ok()) return t.error();
  auto R = rotation_from_row_major(p.R_child_to_parent);
  if (!R.ok()) return Error{"pose_vel_6dof: R_child_to_parent: " + R.error().message};
  Isometry3d T = Isometry3d::Identity();
  T.linear() = *R;
  T.translation() = *t;
  return T;
}

Result<common::Odometry> odometry_from_pose_vel_6dof(const PoseVel6Dof& p,
                                                     common::Duration stamp_offset) {
  auto T = T_ned_frd_from_pose_vel_6dof(p);
  if (!T.ok()) return T.error();
  auto v = finite_vec3(p.v_child_wrt_parent, "pose_vel_6dof: v_child_wrt_parent");
  if (!v.ok()) return v.error();
  auto w = finite_vec3(p.w_child_wrt_child, "pose_vel_6dof: w_child_wrt_child");
  if (!w.ok()) return w.error();
  common::Odometry odom;
  odom.stamp = common::Time::from_nanoseconds(p.timestamp_ns) + stamp_offset;
  odom.T_world_body = common::Pose::from_isometry(common::T_enu_flu_from_T_ned_frd(*T));
  // v is in local NED: into body FRD, then FLU.
  odom.linear_velocity_body = common::flu_from_frd(T->linear().transpose() * *v);
  odom.angular_velocity_body = common::flu_from_frd(*w);
  return odom;
}

Result<common::Odometry> odometry_from_vio(const VioData& vio, const VioConversion& conv) {
  if (conv.require_state_ok && vio.state != VioState::kOk) {
    char code[16];
    std::snprintf(code, sizeof(code), "0x%X", vio.error_code);
    return Error{std::string("vio: state ") + to_string(vio.state) + " (error_code " + code +
                 "), expected OK"};
  }
  auto t = finite_vec3(vio.T_imu_wrt_vio, "vio: T_imu_wrt_vio");
  if (!t.ok()) return t.error();
  auto R = rotation_from_row_major(vio.R_imu_to_vio);
  if (!R.ok()) return Error{"vio: R_imu_to_vio: " + R.error().message};
  auto v_imu = finite_vec3(vio.vel_imu_wrt_vio, "vio: vel_imu_wrt_vio");
  if (!v_imu.ok()) return v_imu.error();
  auto w_imu = finite_vec3(vio.imu_angular_vel, "vio: imu_angular_vel");
  if (!w_imu.ok()) return w_imu.error();
  if (!conv.T_body_imu.matrix().allFinite()) {
    return Error{"vio: T_body_imu is not finite"};
  }

  Isometry3d T_local_imu = Isometry3d::Identity();
  T_local_imu.linear() = *R;
  T_local_imu.translation() = *t;
  const Isometry3d T_imu_body = conv.T_body_imu.inverse();
  const Isometry3d T_local_body = T_local_imu * T_imu_body;

  const Vec3 w_local = *R * *w_imu;
  const Vec3 lever_local = *R * T_imu_body.translation();  // p_body - p_imu, in local
  const Vec3 v_body_local = *v_imu + w_local.cross(lever_local);

  common::Odometry odom;
  odom.stamp = common::Time::from_nanoseconds(vio.timestamp_ns) + conv.stamp_offset;
  odom.T_world_body = common::Pose::from_isometry(common::T_enu_flu_from_T_ned_frd(T_local_body));
  odom.linear_velocity_body =
      common::flu_from_frd(T_local_body.linear().transpose() * v_body_local);
  odom.angular_velocity_body = common::flu_from_frd(conv.T_body_imu.linear() * *w_imu);
  return odom;
}

}  // namespace sage::voxl
