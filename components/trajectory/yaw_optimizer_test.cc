#include "components/trajectory/yaw_optimizer.h"

#include <cmath>
#include <cstring>
#include <limits>

#include <gtest/gtest.h>

#include "components/common/geometry.h"
#include "components/trajectory/feasibility.h"

namespace sage::trajectory {
namespace {

constexpr double kDeg = common::kPi / 180.0;

YawOptimizerConfig deterministic() {
  YawOptimizerConfig c;
  c.max_solve_time_s.reset();
  return c;
}

double max_rate(const UniformBspline1d& s) {
  double m = 0.0;
  for (double t = 0.0; t <= s.duration_s(); t += 0.005) m = std::max(m, std::abs(s.velocity(t)[0]));
  return m;
}

TEST(UnwrapNear, PicksTheEquivalentAngleWithinPi) {
  EXPECT_NEAR(unwrap_near(-170 * kDeg, 170 * kDeg), 190 * kDeg, 1e-12);
  EXPECT_NEAR(unwrap_near(170 * kDeg, -170 * kDeg), -190 * kDeg, 1e-12);
  EXPECT_NEAR(unwrap_near(0.1, 4 * common::kPi), 4 * common::kPi + 0.1, 1e-12);
  EXPECT_NEAR(unwrap_near(0.5, 0.2), 0.5, 1e-15);
}

TEST(YawOptimizer, TurnsTheShortWayAndMeetsStartAndGoal) {
  const YawOptimizer opt =
      std::move(YawOptimizer::create(deterministic(), DynamicLimits{})).value();
  // 170 deg -> -170 deg: +20 deg through 180, not -340 deg.
  const auto r = opt.optimize(170 * kDeg, 0.1, -170 * kDeg, 4.0);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const UniformBspline1d& s = r->spline;
  EXPECT_EQ(s.num_intervals(), 12);
  EXPECT_NEAR(s.duration_s(), 4.0, 1e-12);
  EXPECT_NEAR(r->goal_yaw_unwrapped_rad, 190 * kDeg, 1e-12);
  EXPECT_NEAR(s.position(0.0)[0], 170 * kDeg, 1e-12);
  EXPECT_NEAR(s.velocity(0.0)[0], 0.1, 1e-12);
  EXPECT_NEAR(s.acceleration(0.0)[0], 0.0, 1e-10);
  EXPECT_NEAR(s.position(4.0)[0], 190 * kDeg, 0.01);
  EXPECT_NEAR(s.velocity(4.0)[0], 0.0, 1e-12);
  for (double t = 0.0; t <= 4.0; t += 0.05) {
    EXPECT_GT(s.position(t)[0], 165 * kDeg);
    EXPECT_LT(s.position(t)[0], 195 * kDeg);
  }
}

TEST(YawOptimizer, RespectsTheRateLimitWhenTheTimeAllows) {
  DynamicLimits real;
  real.max_yaw_rate_deg_s = 60.0;
  const YawOptimizer opt = std::move(YawOptimizer::create(deterministic(), real)).value();
  const double turn = 150 * kDeg;
  const double T = opt.min_duration_s(turn);
  EXPECT_NEAR(T, 1.5 * 150.0 / 60.0, 1e-12);
  const auto r = opt.optimize(0.0, 0.0, turn, T);
  ASSERT_TRUE(r.ok());
  const FeasibilityReport f = check_feasibility(
      std::move(
          UniformBspline::create(std::vector<Eigen::Vector3d>(5, Eigen::Vector3d::Zero()), 1.0))
          .value(),
      &r->spline, real, 0.0);
  EXPECT_LT(f.max_yaw_rate_rad_s, 60 * kDeg * 1.1);
  EXPECT_LT(max_rate(r->spline), 60 * kDeg * 1.05);
  EXPECT_NEAR(r->spline.position(T)[0], turn, 0.05);
}

TEST(YawOptimizer, FollowsWaypointsAndIsDeterministic) {
  const YawOptimizer opt =
      std::move(YawOptimizer::create(deterministic(), DynamicLimits{})).value();
  // Waypoint at -179 deg is unwrapped next to the start (+179 deg): +2 deg, i.e. 181 deg.
  const std::vector<YawWaypoint> wps = {{2.0, -179 * kDeg}, {9.0, 0.0} /* outside: ignored */};
  const auto a = opt.optimize(179 * kDeg, 0.0, -150 * kDeg, 4.0, wps);
  const auto b = opt.optimize(179 * kDeg, 0.0, -150 * kDeg, 4.0, wps);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_NEAR(a->spline.position(2.0)[0], 181 * kDeg, 0.05);
  EXPECT_NEAR(a->goal_yaw_unwrapped_rad, 210 * kDeg, 1e-12);
  ASSERT_EQ(a->spline.num_control_points(), b->spline.num_control_points());
  EXPECT_EQ(std::memcmp(a->spline.control_points().data(), b->spline.control_points().data(),
                        sizeof(double) * a->spline.control_points().size()),
            0);
}

TEST(YawOptimizer, RejectsBadInput) {
  const YawOptimizer opt =
      std::move(YawOptimizer::create(deterministic(), DynamicLimits{})).value();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(opt.optimize(nan, 0.0, 0.0, 1.0).ok());
  EXPECT_FALSE(opt.optimize(0.0, 0.0, nan, 1.0).ok());
  EXPECT_FALSE(opt.optimize(0.0, 0.0, 0.0, 0.0).ok());
  EXPECT_FALSE(opt.optimize(0.0, 0.0, 0.0, 1.0, {{0.5, nan}}).ok());
  YawOptimizerConfig c;
  c.num_intervals = 2;
  EXPECT_FALSE(YawOptimizer::create(c, DynamicLimits{}).ok());
}

}  // namespace
}  // namespace sage::trajectory
