#include "sim/vehicle/flatness.h"

#include <cmath>

#include <gtest/gtest.h>

namespace sage::sim {
namespace {

using common::Mat3;
using common::Quat;
using common::Vec3;

// ZYX Euler angles of R_world_from_body.
struct Euler {
  double roll, pitch, yaw;
};
Euler euler_of(const Quat& q) {
  const Mat3 R = q.toRotationMatrix();
  return {std::atan2(R(2, 1), R(2, 2)), std::asin(-R(2, 0)), std::atan2(R(1, 0), R(0, 0))};
}

void expect_orthonormal(const Quat& q) {
  EXPECT_NEAR(q.norm(), 1.0, 1e-12);
  const Mat3 R = q.toRotationMatrix();
  EXPECT_TRUE((R.transpose() * R).isIdentity(1e-12));
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
}

TEST(Flatness, HoverIsLevel) {
  const Quat q = attitude_from_flat_outputs(Vec3::Zero(), 0.0);
  EXPECT_TRUE(q.toRotationMatrix().isIdentity(1e-15));
  const Quat q_yaw = attitude_from_flat_outputs(Vec3::Zero(), 1.0);
  EXPECT_NEAR(q_yaw.angularDistance(common::quaternion_from_yaw(1.0)), 0.0, 1e-12);
  const Euler e = euler_of(q_yaw);
  EXPECT_NEAR(e.roll, 0.0, 1e-12);
  EXPECT_NEAR(e.pitch, 0.0, 1e-12);
  EXPECT_NEAR(e.yaw, 1.0, 1e-12);
  // Vertical acceleration keeps the vehicle level.
  EXPECT_TRUE(
      attitude_from_flat_outputs(Vec3(0, 0, 2.0), 0.0).toRotationMatrix().isIdentity(1e-15));
}

TEST(Flatness, ForwardAccelerationPitchesNoseDown) {
  // FLU in ENU: accelerating toward +x tilts the thrust axis toward +x; the nose (body x)
  // points below the horizon; ZYX pitch = +atan2(a, g).
  const Quat q = attitude_from_flat_outputs(Vec3(3.0, 0, 0), 0.0);
  expect_orthonormal(q);
  const Mat3 R = q.toRotationMatrix();
  const Vec3 thrust = Vec3(3.0, 0.0, kGravity_m_s2).normalized();
  EXPECT_TRUE(R.col(2).isApprox(thrust, 1e-12));
  EXPECT_LT(R.col(0).z(), 0.0);  // nose down
  const Euler e = euler_of(q);
  EXPECT_NEAR(e.pitch, std::atan2(3.0, kGravity_m_s2), 1e-12);
  EXPECT_NEAR(e.roll, 0.0, 1e-12);
  EXPECT_NEAR(e.yaw, 0.0, 1e-12);
}

TEST(Flatness, LeftAccelerationRollsLeftSideDown) {
  // +y (left at yaw 0): thrust tilts toward +y; rotation about +x by a negative angle.
  const Quat q = attitude_from_flat_outputs(Vec3(0, 2.0, 0), 0.0);
  const Euler e = euler_of(q);
  EXPECT_NEAR(e.roll, -std::atan2(2.0, kGravity_m_s2), 1e-12);
  EXPECT_NEAR(e.pitch, 0.0, 1e-12);
  EXPECT_GT(q.toRotationMatrix().col(2).y(), 0.0);
}

TEST(Flatness, HeadingFollowsYawWhileTilted) {
  // Facing +y (yaw 90 deg) and accelerating toward +y: the same nose-down pitch.
  const Quat q = attitude_from_flat_outputs(Vec3(0, 3.0, 0), common::kPi / 2);
  const Euler e = euler_of(q);
  EXPECT_NEAR(e.yaw, common::kPi / 2, 1e-12);
  EXPECT_NEAR(e.pitch, std::atan2(3.0, kGravity_m_s2), 1e-12);
  EXPECT_NEAR(e.roll, 0.0, 1e-12);
}

TEST(Flatness, DegenerateInputsGiveValidRotations) {
  // Free fall: thrust axis undefined, kept vertical.
  const Quat fall = attitude_from_flat_outputs(Vec3(0, 0, -kGravity_m_s2), 0.3);
  expect_orthonormal(fall);
  EXPECT_TRUE(fall.toRotationMatrix().col(2).isApprox(Vec3::UnitZ(), 1e-12));
  // Thrust axis horizontal along the heading.
  const Quat side = attitude_from_flat_outputs(Vec3(1.0, 0, -kGravity_m_s2), 0.0);
  expect_orthonormal(side);
  EXPECT_TRUE(side.toRotationMatrix().col(2).isApprox(Vec3::UnitX(), 1e-12));
}

}  // namespace
}  // namespace sage::sim
