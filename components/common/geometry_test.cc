#include "components/common/geometry.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace sage::common {
namespace {

TEST(CheckedQuaternion, AcceptsUnitAndNormalisesWithinTolerance) {
  auto q = checked_quaternion(0, 0, 0, 1);
  ASSERT_TRUE(q.ok());
  EXPECT_TRUE(q.value().isApprox(Quat::Identity()));

  const double s = std::sqrt(0.5);
  auto q2 = checked_quaternion(0, 0, s * 1.0005, s * 1.0005);  // norm 1.0005
  ASSERT_TRUE(q2.ok()) << q2.error().message;
  EXPECT_NEAR(q2.value().norm(), 1.0, 1e-12);
  EXPECT_NEAR(q2.value().z(), s, 1e-12);
  EXPECT_NEAR(q2.value().w(), s, 1e-12);  // argument order x, y, z, w
}

TEST(CheckedQuaternion, RejectsNanInfAndUnnormalised) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  auto a = checked_quaternion(nan, 0, 0, 1);
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.error().message.find("not finite"), std::string::npos);
  EXPECT_FALSE(checked_quaternion(0, inf, 0, 1).ok());
  auto b = checked_quaternion(0, 0, 0, 0.5);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.error().message.find("norm 0.5"), std::string::npos) << b.error().message;
  EXPECT_FALSE(checked_quaternion(0, 0, 0, 0).ok());
  EXPECT_FALSE(checked_quaternion(0, 0, 0, 1.01).ok());
  EXPECT_TRUE(checked_quaternion(0, 0, 0, 1.01, 0.02).ok());
}

TEST(Yaw, RoundTripAndConvention) {
  for (double yaw : {0.0, 0.3, -1.2, 3.0, -3.0}) {
    EXPECT_NEAR(yaw_from_quaternion(quaternion_from_yaw(yaw)), yaw, 1e-12) << yaw;
  }
  // Yaw +90 deg: body x (forward) points along world +y (north).
  const Vec3 fwd = quaternion_from_yaw(kPi / 2) * Vec3::UnitX();
  EXPECT_TRUE(fwd.isApprox(Vec3::UnitY(), 1e-12));
  EXPECT_NEAR(yaw_from_quaternion(quaternion_from_yaw(2 * kPi + 0.1)), 0.1, 1e-12);
  // Yaw survives pitch.
  const Quat q = quaternion_from_yaw(0.7) * Quat(Eigen::AngleAxisd(0.2, Vec3::UnitY()));
  EXPECT_NEAR(yaw_from_quaternion(q), 0.7, 1e-12);
}

TEST(WrapAngle, Range) {
  EXPECT_NEAR(wrap_angle(3 * kPi), kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(-kPi), kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(-0.5), -0.5, 1e-15);
}

TEST(Pose, IsometryRoundTrip) {
  Pose p{Vec3(1, 2, 3), quaternion_from_yaw(0.5)};
  const Isometry3d T = p.to_isometry();
  EXPECT_TRUE((T * Vec3::Zero()).isApprox(Vec3(1, 2, 3)));
  const Pose back = Pose::from_isometry(T);
  EXPECT_TRUE(back.position.isApprox(p.position));
  EXPECT_TRUE(back.orientation.isApprox(p.orientation));
}

TEST(AxisAlignedBox, Basics) {
  AxisAlignedBox empty;
  EXPECT_TRUE(empty.is_empty());
  EXPECT_EQ(empty.volume(), 0.0);
  EXPECT_FALSE(empty.contains(Vec3::Zero()));

  AxisAlignedBox b{Vec3(0, 0, 0), Vec3(2, 3, 4)};
  EXPECT_FALSE(b.is_empty());
  EXPECT_DOUBLE_EQ(b.volume(), 24.0);
  EXPECT_TRUE(b.contains(Vec3(2, 3, 4)));  // inclusive
  EXPECT_FALSE(b.contains(Vec3(2.01, 1, 1)));
  EXPECT_TRUE(b.center().isApprox(Vec3(1, 1.5, 2)));

  AxisAlignedBox c{Vec3(2, 3, 4), Vec3(5, 5, 5)};
  EXPECT_TRUE(b.intersects(c));  // touching corner
  AxisAlignedBox d{Vec3(2.1, 0, 0), Vec3(5, 5, 5)};
  EXPECT_FALSE(b.intersects(d));
  EXPECT_FALSE(b.intersects(empty));
  EXPECT_TRUE(b.intersection(d).is_empty());

  AxisAlignedBox e;
  e.expand(Vec3(1, 1, 1));
  EXPECT_FALSE(e.is_empty());
  EXPECT_EQ(e.volume(), 0.0);
  e.expand(Vec3(-1, 2, 0));
  EXPECT_TRUE(e.min.isApprox(Vec3(-1, 1, 0)));
  EXPECT_TRUE(e.max.isApprox(Vec3(1, 2, 1)));
  EXPECT_DOUBLE_EQ(e.inflated(0.5).volume(), 3.0 * 2.0 * 2.0);
  EXPECT_TRUE(b.contains(AxisAlignedBox{Vec3(1, 1, 1), Vec3(2, 2, 2)}));
  EXPECT_TRUE(b.clamp(Vec3(-1, 10, 2)).isApprox(Vec3(0, 3, 2)));
  EXPECT_EQ(to_string(b), "{min [0, 0, 0], max [2, 3, 4]}");
}

}  // namespace
}  // namespace sage::common
