#include "components/common/frames.h"

#include <random>

#include <gtest/gtest.h>

namespace sage::common {
namespace {

constexpr double kTol = 1e-12;

TEST(Frames, NedToEnuPoints) {
  // 1 m north in NED (x) is y = 1 in ENU; 1 m east is x = 1; 1 m down is z = -1.
  EXPECT_TRUE(enu_from_ned(Vec3(1, 0, 0)).isApprox(Vec3(0, 1, 0), kTol));
  EXPECT_TRUE(enu_from_ned(Vec3(0, 1, 0)).isApprox(Vec3(1, 0, 0), kTol));
  EXPECT_TRUE(enu_from_ned(Vec3(0, 0, 1)).isApprox(Vec3(0, 0, -1), kTol));
  EXPECT_TRUE(ned_from_enu(enu_from_ned(Vec3(1, 2, 3))).isApprox(Vec3(1, 2, 3), kTol));
  EXPECT_NEAR(R_enu_from_ned().determinant(), 1.0, kTol);
}

TEST(Frames, FrdToFlu) {
  // FRD x forward = FLU x forward; FRD y right = FLU -y; FRD z down = FLU -z.
  EXPECT_TRUE(flu_from_frd(Vec3(1, 0, 0)).isApprox(Vec3(1, 0, 0), kTol));
  EXPECT_TRUE(flu_from_frd(Vec3(0, 1, 0)).isApprox(Vec3(0, -1, 0), kTol));
  EXPECT_TRUE(flu_from_frd(Vec3(0, 0, 1)).isApprox(Vec3(0, 0, -1), kTol));
  EXPECT_TRUE(frd_from_flu(flu_from_frd(Vec3(1, 2, 3))).isApprox(Vec3(1, 2, 3), kTol));
  EXPECT_NEAR(R_flu_from_frd().determinant(), 1.0, kTol);
}

TEST(Frames, VehiclePoseNedFrdToEnuFlu) {
  // Level vehicle in NED facing north (identity in NED/FRD), 2 m north, 1 m east, 3 m up.
  Isometry3d T_ned_frd = Isometry3d::Identity();
  T_ned_frd.translation() = Vec3(2, 1, -3);
  const Isometry3d T_enu_flu = T_enu_flu_from_T_ned_frd(T_ned_frd);
  EXPECT_TRUE(T_enu_flu.translation().isApprox(Vec3(1, 2, 3), kTol));
  // Facing north in ENU = yaw +90 deg.
  EXPECT_NEAR(yaw_from_quaternion(Quat(T_enu_flu.rotation())), kPi / 2, kTol);
  EXPECT_TRUE((T_enu_flu.linear() * Vec3::UnitZ()).isApprox(Vec3::UnitZ(), kTol));  // up is up

  // Facing east in NED (yaw +90 deg about down) = yaw 0 in ENU.
  Isometry3d T_east = Isometry3d::Identity();
  T_east.linear() = Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ()).toRotationMatrix();
  EXPECT_NEAR(yaw_from_quaternion(Quat(T_enu_flu_from_T_ned_frd(T_east).rotation())), 0.0, kTol);

  // A point 1 m ahead and 1 m right of the vehicle.
  const Vec3 p_frd(1, 1, 0);
  const Vec3 p_world_ned = T_ned_frd * p_frd;
  const Vec3 p_world_enu = T_enu_flu * flu_from_frd(p_frd);
  EXPECT_TRUE(p_world_enu.isApprox(enu_from_ned(p_world_ned), kTol));
}

TEST(Frames, PoseRoundTrips) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 50; ++i) {
    Pose p{Vec3(u(rng), u(rng), u(rng)) * 10, Quat(u(rng), u(rng), u(rng), u(rng)).normalized()};
    const Pose q = ned_frd_from_enu_flu(enu_flu_from_ned_frd(p));
    EXPECT_TRUE(q.position.isApprox(p.position, 1e-12));
    EXPECT_NEAR(std::abs(q.orientation.dot(p.orientation)), 1.0, 1e-12);

    const Isometry3d T = p.to_isometry();
    const Isometry3d T2 = T_ned_frd_from_T_enu_flu(T_enu_flu_from_T_ned_frd(T));
    EXPECT_TRUE(T2.matrix().isApprox(T.matrix(), 1e-12));
    // Quaternion and isometry versions agree.
    const Pose via_pose = enu_flu_from_ned_frd(p);
    EXPECT_TRUE(
        via_pose.to_isometry().matrix().isApprox(T_enu_flu_from_T_ned_frd(T).matrix(), 1e-12));
  }
}

TEST(Frames, BodyFromOptical) {
  const Mat3& R = R_body_from_optical();
  EXPECT_TRUE((R * Vec3::UnitZ()).isApprox(Vec3::UnitX(), kTol));   // optical z = body x
  EXPECT_TRUE((R * Vec3::UnitX()).isApprox(-Vec3::UnitY(), kTol));  // optical x = -body y
  EXPECT_TRUE((R * Vec3::UnitY()).isApprox(-Vec3::UnitZ(), kTol));  // optical y = -body z
  EXPECT_NEAR(R.determinant(), 1.0, kTol);
  EXPECT_TRUE((R_optical_from_body() * R).isApprox(Mat3::Identity(), kTol));

  // Pitched down 90 deg: the optical axis points down.
  const Isometry3d T = T_body_optical(Vec3(0.1, 0, 0), kPi / 2);
  EXPECT_TRUE((T.linear() * Vec3::UnitZ()).isApprox(-Vec3::UnitZ(), kTol));
  EXPECT_TRUE((T * Vec3::Zero()).isApprox(Vec3(0.1, 0, 0), kTol));
}

PinholeIntrinsics test_camera() {
  PinholeIntrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = 400;
  k.fy = 410;
  k.cx = 319.5;
  k.cy = 239.5;
  return k;
}

TEST(Pinhole, ProjectUnprojectRoundTrip) {
  const PinholeIntrinsics k = test_camera();
  ASSERT_TRUE(k.validate().ok());
  for (double u : {0.0, 100.25, 319.5, 639.0}) {
    for (double v : {0.0, 240.0, 479.0}) {
      for (double depth : {0.3, 2.0, 9.5}) {
        const Vec3 p = k.unproject(u, v, depth);
        EXPECT_NEAR(p.z(), depth, 1e-12);
        auto uv = k.project(p);
        ASSERT_TRUE(uv.has_value()) << u << "," << v;
        EXPECT_NEAR(uv->x(), u, 1e-9);
        EXPECT_NEAR(uv->y(), v, 1e-9);
      }
    }
  }
  EXPECT_TRUE(k.project(Vec3(0, 0, 1))->isApprox(Vec2(319.5, 239.5)));
  EXPECT_FALSE(k.project(Vec3(0, 0, -1)).has_value());  // behind
  EXPECT_FALSE(k.project(Vec3(0, 0, 0)).has_value());
  EXPECT_FALSE(k.project(Vec3(10, 0, 1)).has_value());  // outside
  EXPECT_TRUE(k.project_unbounded(Vec3(10, 0, 1)).has_value());
  EXPECT_NEAR(k.ray(319.5, 239.5).z(), 1.0, 1e-12);
  EXPECT_NEAR(k.ray(0, 0).norm(), 1.0, 1e-12);
  // Right in the image is +x optical = -y body (right of the vehicle).
  const Vec3 right_body = R_body_from_optical() * k.unproject(639, 239.5, 1.0);
  EXPECT_LT(right_body.y(), 0.0);
}

TEST(Pinhole, Validation) {
  PinholeIntrinsics k = test_camera();
  k.fx = 0;
  EXPECT_FALSE(k.validate().ok());
  k = test_camera();
  k.width = 0;
  EXPECT_NE(k.validate().error().message.find("0x480"), std::string::npos);
  k = test_camera();
  k.cx = 700;
  EXPECT_NE(k.validate().error().message.find("principal point"), std::string::npos);
  k = test_camera();
  k.fy = std::nan("");
  EXPECT_FALSE(k.validate().ok());

  auto f = PinholeIntrinsics::from_horizontal_fov(640, 480, kPi / 2);
  ASSERT_TRUE(f.ok());
  EXPECT_NEAR(f.value().fx, 320.0, 1e-9);
  EXPECT_NEAR(f.value().horizontal_fov_rad(), kPi / 2, 1e-12);
  EXPECT_FALSE(PinholeIntrinsics::from_horizontal_fov(640, 480, 0.0).ok());

  const double K[9] = {400, 0, 319.5, 0, 410, 239.5, 0, 0, 1};
  auto fk = PinholeIntrinsics::from_k(640, 480, K);
  ASSERT_TRUE(fk.ok());
  EXPECT_TRUE(fk.value().K().isApprox(test_camera().K()));
  const double bad[9] = {400, 0, 319.5, 0, 410, 239.5, 0, 0, 0};
  EXPECT_FALSE(PinholeIntrinsics::from_k(640, 480, bad).ok());
}

}  // namespace
}  // namespace sage::common
