#include "sim/render/camera.h"

#include <cmath>

#include <gtest/gtest.h>

namespace sage::sim::render {
namespace {

constexpr double kDeg = 3.141592653589793 / 180.0;

TEST(Camera, EpeePresetMatchesFalconReference) {
  const PinholeCamera cam = epee_camera();
  EXPECT_TRUE(cam.validate().empty());
  EXPECT_EQ(cam.width, 640);
  EXPECT_EQ(cam.height, 480);
  EXPECT_DOUBLE_EQ(cam.fx, 320.0);
  EXPECT_DOUBLE_EQ(cam.cx, 319.5);
  EXPECT_DOUBLE_EQ(cam.cy, 239.5);
  EXPECT_NEAR(cam.horizontal_fov_rad() / kDeg, 90.0, 1e-9);
  EXPECT_NEAR(cam.vertical_fov_rad() / kDeg, 73.74, 0.01);
  EXPECT_DOUBLE_EQ(cam.min_range_m, 0.1);
  EXPECT_DOUBLE_EQ(cam.max_range_m, 5.0);
  // Optical axis along body +x, optical x along body -y (right), optical y along body -z.
  const Eigen::Matrix3d R = cam.T_body_camera.linear();
  EXPECT_TRUE((R * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_TRUE((R * Eigen::Vector3d::UnitX()).isApprox(-Eigen::Vector3d::UnitY()));
  EXPECT_TRUE((R * Eigen::Vector3d::UnitY()).isApprox(-Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
}

TEST(Camera, RigPresetsAreValid) {
  EXPECT_TRUE(epee_rig().validate().empty());
  const CameraRig s = starling2_rig();
  EXPECT_TRUE(s.validate().empty());
  EXPECT_EQ(s.depth.width, 240);
  EXPECT_EQ(s.color.width, 1024);
  EXPECT_DOUBLE_EQ(s.depth.max_range_m, 6.0);
  const Eigen::Vector3d offset =
      s.color.T_body_camera.translation() - s.depth.T_body_camera.translation();
  EXPECT_NEAR(offset.norm(), std::hypot(0.03, 0.01), 1e-12);
}

TEST(Camera, RayDirectionAndK) {
  const PinholeCamera cam = epee_camera();
  EXPECT_TRUE(cam.ray_direction(cam.cx, cam.cy).isApprox(Eigen::Vector3d(0, 0, 1)));
  const Eigen::Vector3d d = cam.ray_direction(639.5, 239.5);  // right image border
  EXPECT_NEAR(std::atan2(d.x(), d.z()) / kDeg, 45.0, 1e-9);
  const Eigen::Vector3d p = cam.K() * cam.ray_direction(12.0, 34.0);
  EXPECT_NEAR(p.x(), 12.0, 1e-12);
  EXPECT_NEAR(p.y(), 34.0, 1e-12);
}

TEST(Camera, ValidationRejectsBadValues) {
  PinholeCamera cam = epee_camera();
  cam.fx = 0;
  EXPECT_FALSE(cam.validate().empty());
  cam = epee_camera();
  cam.max_range_m = 0.05;
  EXPECT_FALSE(cam.validate().empty());
  cam = epee_camera();
  cam.max_range_m = 70.0;  // does not fit 16UC1 mm
  EXPECT_FALSE(cam.validate().empty());
  cam = epee_camera();
  cam.T_body_camera.linear() *= 2.0;
  EXPECT_FALSE(cam.validate().empty());
  cam = epee_camera();
  cam.width = 0;
  EXPECT_FALSE(cam.validate().empty());
}

}  // namespace
}  // namespace sage::sim::render
