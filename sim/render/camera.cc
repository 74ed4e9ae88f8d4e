#include "sim/render/camera.h"

#include <cmath>

namespace sage::sim::render {

std::vector<std::string> PinholeCamera::validate() const {
  std::vector<std::string> errors;
  if (width <= 0 || height <= 0) errors.push_back("width and height must be > 0 px");
  if (!(fx > 0.0) || !(fy > 0.0) || !std::isfinite(fx) || !std::isfinite(fy)) {
    errors.push_back("fx and fy must be finite and > 0 px");
  }
  if (!std::isfinite(cx) || !std::isfinite(cy)) errors.push_back("cx and cy must be finite");
  if (!(min_range_m >= 0.0)) errors.push_back("min_range_m must be >= 0");
  if (!(max_range_m > min_range_m)) errors.push_back("max_range_m must be > min_range_m");
  if (!(max_range_m <= 65.535)) {
    errors.push_back("max_range_m must be <= 65.535 (16UC1 depth in mm)");
  }
  if (!T_body_camera.matrix().allFinite()) errors.push_back("T_body_camera must be finite");
  const Eigen::Matrix3d R = T_body_camera.linear();
  if (!((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-6) ||
      !(R.determinant() > 0.0)) {
    errors.push_back("T_body_camera rotation must be orthonormal and right-handed");
  }
  return errors;
}

Eigen::Matrix3d PinholeCamera::K() const {
  Eigen::Matrix3d k;
  k << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return k;
}

double PinholeCamera::horizontal_fov_rad() const {
  return std::atan((cx + 0.5) / fx) + std::atan((width - 0.5 - cx) / fx);
}

double PinholeCamera::vertical_fov_rad() const {
  return std::atan((cy + 0.5) / fy) + std::atan((height - 0.5 - cy) / fy);
}

Eigen::Vector3d PinholeCamera::ray_direction(double u, double v) const {
  return {(u - cx) / fx, (v - cy) / fy, 1.0};
}

std::vector<std::string> CameraRig::validate() const {
  std::vector<std::string> errors;
  for (const auto& e : depth.validate()) errors.push_back("depth: " + e);
  for (const auto& e : color.validate()) errors.push_back("color: " + e);
  return errors;
}

Eigen::Matrix3d R_body_optical_forward() {
  Eigen::Matrix3d R;
  // Columns: optical x, y, z expressed in body FLU.
  R.col(0) = Eigen::Vector3d(0.0, -1.0, 0.0);
  R.col(1) = Eigen::Vector3d(0.0, 0.0, -1.0);
  R.col(2) = Eigen::Vector3d(1.0, 0.0, 0.0);
  return R;
}

namespace {

PinholeCamera centred_camera(int width, int height, double f, double min_range_m,
                             double max_range_m, const Eigen::Vector3d& t_body_camera) {
  PinholeCamera cam;
  cam.width = width;
  cam.height = height;
  cam.fx = f;
  cam.fy = f;
  cam.cx = (width - 1) / 2.0;
  cam.cy = (height - 1) / 2.0;
  cam.min_range_m = min_range_m;
  cam.max_range_m = max_range_m;
  cam.T_body_camera = Eigen::Isometry3d::Identity();
  cam.T_body_camera.linear() = R_body_optical_forward();
  cam.T_body_camera.translation() = t_body_camera;
  return cam;
}

}  // namespace

PinholeCamera epee_camera() {
  return centred_camera(640, 480, 320.0, 0.1, 5.0, Eigen::Vector3d::Zero());
}

CameraRig epee_rig() {
  CameraRig rig;
  rig.depth = epee_camera();
  rig.color = epee_camera();
  rig.color.max_range_m = 30.0;
  return rig;
}

CameraRig starling2_rig() {
  CameraRig rig;
  rig.depth = centred_camera(240, 180, 110.0, 0.1, 6.0, Eigen::Vector3d(0.10, 0.0, 0.0));
  rig.color = centred_camera(1024, 768, 620.0, 0.1, 30.0, Eigen::Vector3d(0.10, -0.03, 0.01));
  return rig;
}

}  // namespace sage::sim::render
