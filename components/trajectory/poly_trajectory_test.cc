#include "components/trajectory/poly_trajectory.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace sage::trajectory {
namespace {

using common::Duration;
using common::Time;

PolySegment constant_segment(double duration_s, double x = 0.0) {
  PolySegment s;
  s.duration_s = duration_s;
  s.cx = {x};
  s.cy = {0.0};
  s.cz = {1.0};
  s.cyaw = {0.0};
  return s;
}

TEST(Polynomial, KnownQuinticValueAndDerivatives) {
  // p(t) = 1 + 2t + 3t^2 + 4t^3 + 5t^4 + 6t^5 at t = 0.5, by hand:
  //   p   = 1 + 1 + 0.75 + 0.5 + 0.3125 + 0.1875 = 3.75
  //   p'  = 2 + 6t + 12t^2 + 20t^3 + 30t^4 = 2 + 3 + 3 + 2.5 + 1.875 = 12.375
  //   p'' = 6 + 24t + 60t^2 + 120t^3 = 6 + 12 + 15 + 15 = 48
  const PolyValue v = evaluate_polynomial({1, 2, 3, 4, 5, 6}, 0.5);
  EXPECT_DOUBLE_EQ(v.value, 3.75);
  EXPECT_DOUBLE_EQ(v.d1, 12.375);
  EXPECT_DOUBLE_EQ(v.d2, 48.0);
  const PolyValue zero = evaluate_polynomial({}, 3.0);
  EXPECT_EQ(zero.value, 0.0);
  EXPECT_EQ(zero.d1, 0.0);
  EXPECT_EQ(zero.d2, 0.0);
}

TEST(PolySegment, MinimumJerkQuinticMidpoint) {
  // Rest-to-rest 0 -> 1 in 1 s: p = 10t^3 - 15t^4 + 6t^5; at t = 0.5: p = 0.5,
  // v = 30t^2 - 60t^3 + 30t^4 = 1.875, a = 60t - 180t^2 + 120t^3 = 0.
  PolySegment s;
  s.duration_s = 1.0;
  s.cx = {0, 0, 0, 10, -15, 6};
  s.cy = {2.0};
  s.cz = {1.0, 0.5};
  s.cyaw = {0.1, 0.2, 0.3};
  const Setpoint sp = s.sample(0.5);
  EXPECT_NEAR(sp.position.x(), 0.5, 1e-15);
  EXPECT_NEAR(sp.velocity.x(), 1.875, 1e-15);
  EXPECT_NEAR(sp.acceleration.x(), 0.0, 1e-13);
  EXPECT_EQ(sp.position.y(), 2.0);
  EXPECT_EQ(sp.velocity.y(), 0.0);
  EXPECT_DOUBLE_EQ(sp.position.z(), 1.25);
  EXPECT_DOUBLE_EQ(sp.velocity.z(), 0.5);
  EXPECT_DOUBLE_EQ(sp.yaw_rad, 0.1 + 0.1 + 0.075);
  EXPECT_DOUBLE_EQ(sp.yaw_rate_rad_s, 0.2 + 0.3);
  EXPECT_EQ(s.degree(), 5u);
  // End of the segment: at rest at 1.
  const Setpoint end = s.sample(1.0);
  EXPECT_NEAR(end.position.x(), 1.0, 1e-14);
  EXPECT_NEAR(end.velocity.x(), 0.0, 1e-13);
  EXPECT_NEAR(end.acceleration.x(), 0.0, 1e-12);
}

TEST(PolyTrajectory, SegmentBoundariesAndClamping) {
  PolyTrajectory t;
  t.t0 = Time::from_seconds(100.0);
  t.id = 3;
  PolySegment a = constant_segment(1.0);
  a.cx = {0.0, 1.0};  // x = t
  PolySegment b = constant_segment(2.0);
  b.cx = {1.0, 0.0, 1.0};  // x = 1 + t^2
  t.segments = {a, b};
  ASSERT_TRUE(t.validate().ok());
  EXPECT_DOUBLE_EQ(t.duration_s(), 3.0);
  EXPECT_EQ(t.end_time(), Time::from_seconds(103.0));

  EXPECT_DOUBLE_EQ(t.sample_at(0.5).position.x(), 0.5);
  EXPECT_DOUBLE_EQ(t.sample_at(0.5).velocity.x(), 1.0);
  // Just before the boundary: segment 0.
  EXPECT_NEAR(t.sample_at(1.0 - 1e-9).velocity.x(), 1.0, 1e-12);
  EXPECT_EQ(t.sample_at(1.0 - 1e-9).acceleration.x(), 0.0);
  // On the boundary: segment 1 at its local time 0.
  const Setpoint on = t.sample_at(1.0);
  EXPECT_DOUBLE_EQ(on.position.x(), 1.0);
  EXPECT_DOUBLE_EQ(on.velocity.x(), 0.0);
  EXPECT_DOUBLE_EQ(on.acceleration.x(), 2.0);
  // Inside segment 1, local time 1: x = 2, v = 2.
  EXPECT_DOUBLE_EQ(t.sample_at(2.0).position.x(), 2.0);
  EXPECT_DOUBLE_EQ(t.sample_at(2.0).velocity.x(), 2.0);
  // End and beyond: clamped to the end of segment 1 (x = 5, v = 4).
  EXPECT_DOUBLE_EQ(t.sample_at(3.0).position.x(), 5.0);
  EXPECT_DOUBLE_EQ(t.sample_at(3.0).velocity.x(), 4.0);
  EXPECT_DOUBLE_EQ(t.sample_at(10.0).position.x(), 5.0);
  // Before t0: clamped to the start.
  EXPECT_DOUBLE_EQ(t.sample_at(-1.0).position.x(), 0.0);
  // Absolute times and stamps.
  const Setpoint mid = t.sample(Time::from_seconds(102.0));
  EXPECT_DOUBLE_EQ(mid.position.x(), 2.0);
  EXPECT_EQ(mid.stamp, Time::from_seconds(102.0));
  EXPECT_EQ(t.sample(Time::from_seconds(200.0)).stamp, Time::from_seconds(103.0));
  EXPECT_EQ(t.sample(Time::from_seconds(50.0)).stamp, Time::from_seconds(100.0));
}

TEST(PolyTrajectory, ValidationErrors) {
  PolyTrajectory t;
  t.segments = {constant_segment(1.0)};
  EXPECT_TRUE(t.validate().ok());

  PolyTrajectory nan = t;
  nan.segments[0].cy = {0.0, std::numeric_limits<double>::quiet_NaN()};
  ASSERT_FALSE(nan.validate().ok());
  EXPECT_NE(nan.validate().error().message.find("segment 0 cy: coefficient 1 is not finite"),
            std::string::npos)
      << nan.validate().error().message;

  PolyTrajectory inf = t;
  inf.segments[0].cyaw = {std::numeric_limits<double>::infinity()};
  EXPECT_FALSE(inf.validate().ok());

  PolyTrajectory many = t;
  many.segments[0].cx.assign(PolyTrajectoryLimits::kMaxCoefficients + 1, 0.0);
  ASSERT_FALSE(many.validate().ok());
  EXPECT_NE(many.validate().error().message.find("13 coefficients, at most 12"), std::string::npos)
      << many.validate().error().message;
  PolyTrajectory twelve = t;
  twelve.segments[0].cx.assign(PolyTrajectoryLimits::kMaxCoefficients, 0.0);
  EXPECT_TRUE(twelve.validate().ok());

  PolyTrajectory negative = t;
  negative.segments.push_back(constant_segment(-1.0));
  ASSERT_FALSE(negative.validate().ok());
  EXPECT_NE(
      negative.validate().error().message.find("segment 1: duration_s must be finite and > 0"),
      std::string::npos)
      << negative.validate().error().message;

  PolyTrajectory zero = t;
  zero.segments[0].duration_s = 0.0;
  EXPECT_FALSE(zero.validate().ok());
  PolyTrajectory nan_duration = t;
  nan_duration.segments[0].duration_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(nan_duration.validate().ok());

  PolyTrajectory empty_axis = t;
  empty_axis.segments[0].cz.clear();
  EXPECT_FALSE(empty_axis.validate().ok());

  PolyTrajectory none;
  EXPECT_FALSE(none.validate().ok());

  PolyTrajectory twenty;
  twenty.segments.assign(PolyTrajectoryLimits::kMaxSegments, constant_segment(0.1));
  EXPECT_TRUE(twenty.validate().ok());
  twenty.segments.push_back(constant_segment(0.1));
  ASSERT_FALSE(twenty.validate().ok());
  EXPECT_NE(twenty.validate().error().message.find("21 segments, at most 20"), std::string::npos);
}

}  // namespace
}  // namespace sage::trajectory
