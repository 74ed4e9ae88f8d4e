#include "components/common/frames.h"

#include <cmath>
#include <sstream>

namespace sage::common {
namespace {

Mat3 make(double a00, double a01, double a02, double a10, double a11, double a12, double a20,
          double a21, double a22) {
  Mat3 m;
  m << a00, a01, a02, a10, a11, a12, a20, a21, a22;
  return m;
}

Isometry3d rotation_only(const Mat3& R) {
  Isometry3d T = Isometry3d::Identity();
  T.linear() = R;
  return T;
}

}  // namespace

const Mat3& R_enu_from_ned() {
  static const Mat3 R = make(0, 1, 0, 1, 0, 0, 0, 0, -1);
  return R;
}
const Mat3& R_ned_from_enu() { return R_enu_from_ned(); }

const Mat3& R_flu_from_frd() {
  static const Mat3 R = make(1, 0, 0, 0, -1, 0, 0, 0, -1);
  return R;
}
const Mat3& R_frd_from_flu() { return R_flu_from_frd(); }

Vec3 enu_from_ned(const Vec3& v_ned) { return R_enu_from_ned() * v_ned; }
Vec3 ned_from_enu(const Vec3& v_enu) { return R_ned_from_enu() * v_enu; }
Vec3 flu_from_frd(const Vec3& v_frd) { return R_flu_from_frd() * v_frd; }
Vec3 frd_from_flu(const Vec3& v_flu) { return R_frd_from_flu() * v_flu; }

Isometry3d T_enu_flu_from_T_ned_frd(const Isometry3d& T_ned_frd) {
  return rotation_only(R_enu_from_ned()) * T_ned_frd * rotation_only(R_frd_from_flu());
}

Isometry3d T_ned_frd_from_T_enu_flu(const Isometry3d& T_enu_flu) {
  return rotation_only(R_ned_from_enu()) * T_enu_flu * rotation_only(R_flu_from_frd());
}

Quat q_enu_flu_from_q_ned_frd(const Quat& q_ned_frd) {
  return (Quat(R_enu_from_ned()) * q_ned_frd * Quat(R_frd_from_flu())).normalized();
}

Quat q_ned_frd_from_q_enu_flu(const Quat& q_enu_flu) {
  return (Quat(R_ned_from_enu()) * q_enu_flu * Quat(R_flu_from_frd())).normalized();
}

Pose enu_flu_from_ned_frd(const Pose& pose_ned_frd) {
  return Pose{enu_from_ned(pose_ned_frd.position),
              q_enu_flu_from_q_ned_frd(pose_ned_frd.orientation)};
}

Pose ned_frd_from_enu_flu(const Pose& pose_enu_flu) {
  return Pose{ned_from_enu(pose_enu_flu.position),
              q_ned_frd_from_q_enu_flu(pose_enu_flu.orientation)};
}

const Mat3& R_body_from_optical() {
  // Columns: optical x = -body y, optical y = -body z, optical z = body x.
  static const Mat3 R = make(0, 0, 1, -1, 0, 0, 0, -1, 0);
  return R;
}

const Mat3& R_optical_from_body() {
  static const Mat3 R = R_body_from_optical().transpose();
  return R;
}

Isometry3d T_body_optical(const Vec3& t_body_optical_m, double pitch_down_rad) {
  Isometry3d T = Isometry3d::Identity();
  // A positive rotation about body +y (left) tips body +x (forward) down.
  T.linear() =
      Eigen::AngleAxisd(pitch_down_rad, Vec3::UnitY()).toRotationMatrix() * R_body_from_optical();
  T.translation() = t_body_optical_m;
  return T;
}

// ---------------------------------------------------------------- PinholeIntrinsics

Status PinholeIntrinsics::validate() const {
  std::ostringstream s;
  if (width <= 0 || height <= 0) {
    s << "camera size " << width << "x" << height << " must be positive";
  } else if (!std::isfinite(fx) || !std::isfinite(fy) || fx <= 0.0 || fy <= 0.0) {
    s << "focal lengths fx=" << fx << ", fy=" << fy << " must be positive and finite";
  } else if (!std::isfinite(cx) || !std::isfinite(cy) || cx < -0.5 || cy < -0.5 ||
             cx > width - 0.5 || cy > height - 0.5) {
    s << "principal point (" << cx << ", " << cy << ") is outside the " << width << "x" << height
      << " image";
  } else {
    return ok_status();
  }
  return Error{s.str()};
}

Result<PinholeIntrinsics> PinholeIntrinsics::from_horizontal_fov(int width, int height,
                                                                 double hfov_rad) {
  if (!(hfov_rad > 0.0 && hfov_rad < kPi)) {
    std::ostringstream s;
    s << "horizontal field of view " << hfov_rad << " rad must be in (0, pi)";
    return Error{s.str()};
  }
  PinholeIntrinsics k;
  k.width = width;
  k.height = height;
  k.fx = 0.5 * width / std::tan(0.5 * hfov_rad);
  k.fy = k.fx;
  k.cx = 0.5 * (width - 1);
  k.cy = 0.5 * (height - 1);
  if (Status s = k.validate(); !s.ok()) return s.error();
  return k;
}

Result<PinholeIntrinsics> PinholeIntrinsics::from_k(int width, int height, const double (&k)[9]) {
  PinholeIntrinsics p;
  p.width = width;
  p.height = height;
  p.fx = k[0];
  p.cx = k[2];
  p.fy = k[4];
  p.cy = k[5];
  if (k[1] != 0.0 || k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0 || k[8] != 1.0) {
    return Error{"K is not a pinhole matrix [fx 0 cx; 0 fy cy; 0 0 1]"};
  }
  if (Status s = p.validate(); !s.ok()) return s.error();
  return p;
}

std::optional<Vec2> PinholeIntrinsics::project_unbounded(const Vec3& p_optical) const {
  if (!(p_optical.z() > 0.0) || !is_finite(p_optical)) return std::nullopt;
  return Vec2(fx * p_optical.x() / p_optical.z() + cx, fy * p_optical.y() / p_optical.z() + cy);
}

std::optional<Vec2> PinholeIntrinsics::project(const Vec3& p_optical) const {
  auto uv = project_unbounded(p_optical);
  if (!uv || !in_image(*uv)) return std::nullopt;
  return uv;
}

Vec3 PinholeIntrinsics::unproject(double u, double v, double depth_m) const {
  return Vec3((u - cx) / fx * depth_m, (v - cy) / fy * depth_m, depth_m);
}

Vec3 PinholeIntrinsics::ray(double u, double v) const {
  return Vec3((u - cx) / fx, (v - cy) / fy, 1.0).normalized();
}

bool PinholeIntrinsics::in_image(const Vec2& uv) const {
  return uv.x() >= -0.5 && uv.x() < width - 0.5 && uv.y() >= -0.5 && uv.y() < height - 0.5;
}

double PinholeIntrinsics::horizontal_fov_rad() const { return 2.0 * std::atan(0.5 * width / fx); }

double PinholeIntrinsics::vertical_fov_rad() const { return 2.0 * std::atan(0.5 * height / fy); }

Mat3 PinholeIntrinsics::K() const { return make(fx, 0, cx, 0, fy, cy, 0, 0, 1); }

}  // namespace sage::common
