#include "platform/voxl/voxl_frames.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "platform/voxl/extrinsics.h"

namespace sage::voxl {
namespace {

using common::Isometry3d;
using common::kPi;
using common::Mat3;
using common::Quat;
using common::Vec3;

constexpr double kDeg = kPi / 180.0;

std::array<float, 9> row_major(const Mat3& R) {
  std::array<float, 9> r{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r[static_cast<size_t>(3 * i + j)] = static_cast<float>(R(i, j));
  }
  return r;
}
std::array<float, 3> f3(const Vec3& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}

Mat3 Rz(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }

PoseVel6Dof pose(const Vec3& t_ned, const Mat3& R_ned_frd, const Vec3& v_ned = Vec3::Zero(),
                 const Vec3& w_frd = Vec3::Zero()) {
  PoseVel6Dof p;
  p.timestamp_ns = 1000;
  p.T_child_wrt_parent = f3(t_ned);
  p.R_child_to_parent = row_major(R_ned_frd);
  p.v_child_wrt_parent = f3(v_ned);
  p.w_child_wrt_child = f3(w_frd);
  return p;
}

TEST(VoxlFrames, FacingNorthIsYaw90InEnu) {
  auto o = odometry_from_pose_vel_6dof(pose(Vec3(1, 2, -3), Mat3::Identity()));
  ASSERT_TRUE(o.ok()) << o.error().message;
  EXPECT_NEAR(common::yaw_from_quaternion(o->T_world_body.orientation), kPi / 2, 1e-6);
  EXPECT_TRUE(o->T_world_body.position.isApprox(Vec3(2, 1, 3), 1e-6));
  // Body forward (FLU +x) points north = ENU +y; body left points west; up is up.
  const Mat3 R = o->T_world_body.orientation.toRotationMatrix();
  EXPECT_TRUE((R * Vec3::UnitX()).isApprox(Vec3(0, 1, 0), 1e-6));
  EXPECT_TRUE((R * Vec3::UnitY()).isApprox(Vec3(-1, 0, 0), 1e-6));
  EXPECT_TRUE((R * Vec3::UnitZ()).isApprox(Vec3(0, 0, 1), 1e-6));
}

TEST(VoxlFrames, FacingEastIsYaw0) {
  auto o = odometry_from_pose_vel_6dof(pose(Vec3::Zero(), Rz(90 * kDeg)));
  ASSERT_TRUE(o.ok());
  EXPECT_NEAR(common::yaw_from_quaternion(o->T_world_body.orientation), 0.0, 1e-6);
  EXPECT_NEAR(yaw_enu_from_yaw_ned(0.0), kPi / 2, 1e-12);
  EXPECT_NEAR(yaw_enu_from_yaw_ned(kPi / 2), 0.0, 1e-12);
  EXPECT_NEAR(yaw_enu_from_yaw_ned(kPi), -kPi / 2, 1e-12);
  for (double y = -3.0; y < 3.1; y += 0.37) {
    EXPECT_NEAR(common::wrap_angle(yaw_ned_from_yaw_enu(yaw_enu_from_yaw_ned(y)) - y), 0.0, 1e-12);
  }
}

TEST(VoxlFrames, VelocityNorthDownAndBodyRates) {
  // Facing north, moving north and down: world ENU (0, 1, -1); body FLU (1, 0, -1).
  auto o = odometry_from_pose_vel_6dof(
      pose(Vec3::Zero(), Mat3::Identity(), Vec3(1, 0, 1), Vec3(0.1, 0.2, 0.3)));
  ASSERT_TRUE(o.ok());
  EXPECT_TRUE(o->linear_velocity_body.isApprox(Vec3(1, 0, -1), 1e-6));
  const Vec3 v_world = o->T_world_body.orientation * o->linear_velocity_body;
  EXPECT_TRUE(v_world.isApprox(Vec3(0, 1, -1), 1e-6));
  // FRD rates (roll right, pitch up, yaw right) -> FLU (x, -y, -z).
  EXPECT_TRUE(o->angular_velocity_body.isApprox(Vec3(0.1, -0.2, -0.3), 1e-6));
  // Facing east, moving east: pure forward in the body.
  auto e = odometry_from_pose_vel_6dof(pose(Vec3::Zero(), Rz(90 * kDeg), Vec3(0, 2, 0)));
  ASSERT_TRUE(e.ok());
  EXPECT_TRUE(e->linear_velocity_body.isApprox(Vec3(2, 0, 0), 1e-6));
}

TEST(VoxlFrames, BodyPointsAndCamera) {
  EXPECT_TRUE(flu_from_body_frd(Vec3(1, 0, 0)).isApprox(Vec3(1, 0, 0)));
  EXPECT_TRUE(flu_from_body_frd(Vec3(0, 1, 0)).isApprox(Vec3(0, -1, 0)));
  EXPECT_TRUE(flu_from_body_frd(Vec3(0, 0, 1)).isApprox(Vec3(0, 0, -1)));
  EXPECT_TRUE(enu_from_local_ned(Vec3(1, 2, 3)).isApprox(Vec3(2, 1, -3)));
  EXPECT_TRUE(optical_from_voxl_camera(Vec3(1, 2, 3)).isApprox(Vec3(1, 2, 3)));
  // Forward camera from extrinsics RPY [90, 0, 90] on FRD -> SAGE's forward-looking optical.
  Isometry3d T_frd_cam = Isometry3d::Identity();
  T_frd_cam.linear() = rotation_from_rpy_deg(Vec3(90, 0, 90));
  T_frd_cam.translation() = Vec3(0.1, 0.02, -0.03);
  const Isometry3d T = T_flu_optical_from_T_frd_camera(T_frd_cam);
  EXPECT_TRUE(T.linear().isApprox(common::R_body_from_optical(), 1e-12));
  EXPECT_TRUE(T.translation().isApprox(Vec3(0.1, -0.02, 0.03), 1e-12));
  // A point 2 m in front of the lens is 2 m ahead of the camera in FLU.
  EXPECT_TRUE((T * Vec3(0, 0, 2)).isApprox(Vec3(2.1, -0.02, 0.03), 1e-12));
}

// Independent oracle: the conversions written out component by component.
common::Odometry oracle(const Vec3& t_ned, const Mat3& R_ned_frd, const Vec3& v_ned,
                        const Vec3& w_frd) {
  auto enu = [](const Vec3& n) { return Vec3(n.y(), n.x(), -n.z()); };
  auto flu = [](const Vec3& f) { return Vec3(f.x(), -f.y(), -f.z()); };
  Mat3 R;  // columns: body FLU axes in ENU
  R.col(0) = enu(R_ned_frd * Vec3(1, 0, 0));
  R.col(1) = enu(R_ned_frd * Vec3(0, -1, 0));
  R.col(2) = enu(R_ned_frd * Vec3(0, 0, -1));
  common::Odometry o;
  o.T_world_body.position = enu(t_ned);
  o.T_world_body.orientation = Quat(R);
  o.linear_velocity_body = flu(R_ned_frd.transpose() * v_ned);
  o.angular_velocity_body = flu(w_frd);
  return o;
}

TEST(VoxlFrames, RandomPosesMatchOracleAndRoundTrip) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 200; ++i) {
    const Mat3 R = Quat(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    const Vec3 t(10 * u(rng), 10 * u(rng), 10 * u(rng));
    const Vec3 v(u(rng), u(rng), u(rng)), w(u(rng), u(rng), u(rng));
    auto o = odometry_from_pose_vel_6dof(pose(t, R, v, w), common::Duration::from_nanoseconds(5));
    ASSERT_TRUE(o.ok()) << o.error().message;
    const auto ref = oracle(t, R, v, w);
    EXPECT_TRUE(o->T_world_body.position.isApprox(ref.T_world_body.position, 1e-5));
    EXPECT_NEAR(o->T_world_body.orientation.angularDistance(ref.T_world_body.orientation), 0.0,
                1e-5);
    EXPECT_LT((o->linear_velocity_body - ref.linear_velocity_body).norm(), 1e-5);
    EXPECT_LT((o->angular_velocity_body - ref.angular_velocity_body).norm(), 1e-5);
    EXPECT_EQ(o->stamp.nanoseconds(), 1005);
    // Back to NED/FRD with the common functions.
    const Isometry3d back = common::T_ned_frd_from_T_enu_flu(o->T_world_body.to_isometry());
    EXPECT_TRUE(back.translation().isApprox(t, 1e-5));
    EXPECT_TRUE(back.linear().isApprox(R, 1e-5));
    EXPECT_TRUE(
        R_enu_flu_from_R_ned_frd(R).isApprox(o->T_world_body.orientation.toRotationMatrix(), 1e-5));
  }
}

TEST(VoxlFrames, RejectsBadPoses) {
  auto p = pose(Vec3::Zero(), Mat3::Identity());
  p.T_child_wrt_parent[1] = std::nanf("");
  auto r = odometry_from_pose_vel_6dof(p);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("T_child_wrt_parent"), std::string::npos);
  p = pose(Vec3::Zero(), 2.0 * Mat3::Identity());
  EXPECT_NE(odometry_from_pose_vel_6dof(p).error().message.find("not a rotation"),
            std::string::npos);
  p = pose(Vec3::Zero(), -Mat3::Identity());  // reflection
  EXPECT_FALSE(odometry_from_pose_vel_6dof(p).ok());
  p = pose(Vec3::Zero(), Mat3::Identity());
  p.w_child_wrt_child[2] = INFINITY;
  EXPECT_FALSE(odometry_from_pose_vel_6dof(p).ok());
}

VioData vio(const Vec3& t, const Mat3& R, const Vec3& v, const Vec3& w) {
  VioData d;
  d.timestamp_ns = 2000;
  d.state = VioState::kOk;
  d.T_imu_wrt_vio = f3(t);
  d.R_imu_to_vio = row_major(R);
  d.vel_imu_wrt_vio = f3(v);
  d.imu_angular_vel = f3(w);
  return d;
}

TEST(VoxlFrames, VioIdentityExtrinsicEqualsPoseVel) {
  const Mat3 R = Rz(30 * kDeg);
  const Vec3 t(1, 2, -1.5), v(0.5, -0.2, 0.1), w(0.01, 0.02, 0.3);
  auto a = odometry_from_vio(vio(t, R, v, w));
  ASSERT_TRUE(a.ok()) << a.error().message;
  // vio velocity is in the local frame, as pose_vel_6dof's.
  auto b = odometry_from_pose_vel_6dof(pose(t, R, v, w));
  ASSERT_TRUE(b.ok());
  EXPECT_TRUE(a->T_world_body.position.isApprox(b->T_world_body.position, 1e-6));
  EXPECT_TRUE(a->linear_velocity_body.isApprox(b->linear_velocity_body, 1e-6));
  EXPECT_TRUE(a->angular_velocity_body.isApprox(b->angular_velocity_body, 1e-6));
  EXPECT_EQ(a->stamp.nanoseconds(), 2000);
}

TEST(VoxlFrames, VioLeverArm) {
  // IMU 0.1 m ahead of the CoM; the vehicle faces north, spins at 1 rad/s about FRD +z
  // (yawing right) with the CoM at rest at the origin: the IMU moves east at 0.1 m/s.
  VioConversion conv;
  conv.T_body_imu.translation() = Vec3(0.1, 0, 0);
  auto o = odometry_from_vio(vio(Vec3(0.1, 0, 0), Mat3::Identity(), Vec3(0, 0.1, 0), Vec3(0, 0, 1)),
                             conv);
  ASSERT_TRUE(o.ok());
  EXPECT_LT(o->T_world_body.position.norm(), 1e-6);
  EXPECT_LT(o->linear_velocity_body.norm(), 1e-6);
  EXPECT_TRUE(o->angular_velocity_body.isApprox(Vec3(0, 0, -1), 1e-6));
  // IMU mounted rotated 90 deg about body z: its rates are expressed in its own axes.
  VioConversion rot;
  rot.T_body_imu.linear() = Rz(90 * kDeg);
  auto r = odometry_from_vio(vio(Vec3::Zero(), Rz(90 * kDeg), Vec3::Zero(), Vec3(0.5, 0, 0)), rot);
  ASSERT_TRUE(r.ok());
  // R_local_body = R_local_imu * R_imu_body = identity -> facing north (ENU yaw 90).
  EXPECT_NEAR(common::yaw_from_quaternion(r->T_world_body.orientation), kPi / 2, 1e-6);
  // IMU x = body y (right) in FRD -> FLU -y.
  EXPECT_TRUE(r->angular_velocity_body.isApprox(Vec3(0, -0.5, 0), 1e-6));
}

TEST(VoxlFrames, VioStateChecked) {
  auto d = vio(Vec3::Zero(), Mat3::Identity(), Vec3::Zero(), Vec3::Zero());
  d.state = VioState::kFailed;
  d.error_code = 0x20;
  auto r = odometry_from_vio(d);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("FAILED (error_code 0x20)"), std::string::npos)
      << r.error().message;
  VioConversion c;
  c.require_state_ok = false;
  EXPECT_TRUE(odometry_from_vio(d, c).ok());
  d.state = VioState::kOk;
  d.R_imu_to_vio[0] = std::nanf("");
  EXPECT_NE(odometry_from_vio(d).error().message.find("R_imu_to_vio"), std::string::npos);
}

}  // namespace
}  // namespace sage::voxl
