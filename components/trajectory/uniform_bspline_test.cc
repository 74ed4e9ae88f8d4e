#include "components/trajectory/uniform_bspline.h"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "components/trajectory/testing/reference_trajectory.h"

namespace sage::trajectory {
namespace {

using Eigen::Vector3d;
using Vec1 = Eigen::Matrix<double, 1, 1>;

UniformBspline random_spline(std::mt19937& rng, int n_points, double dt) {
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::vector<Vector3d> pts;
  for (int i = 0; i < n_points; ++i) pts.emplace_back(u(rng), u(rng), u(rng));
  return std::move(UniformBspline::create(pts, dt)).value();
}

TEST(UniformBspline, KnownValuesOfASingleInterval) {
  // Control points 0, 1, 2, 3 on x: a uniform spline of a linear sequence is the line
  // x = 1 + t / dt (velocity 1 / dt, no acceleration).
  std::vector<Vector3d> pts;
  for (int i = 0; i < 4; ++i) pts.emplace_back(i, 0.0, 2.0);
  const UniformBspline s = std::move(UniformBspline::create(pts, 0.5)).value();
  EXPECT_EQ(s.num_intervals(), 1);
  EXPECT_DOUBLE_EQ(s.duration_s(), 0.5);
  EXPECT_NEAR(s.position(0.0).x(), 1.0, 1e-15);
  EXPECT_NEAR(s.position(0.25).x(), 1.5, 1e-15);
  EXPECT_NEAR(s.position(0.5).x(), 2.0, 1e-15);
  EXPECT_NEAR(s.velocity(0.3).x(), 2.0, 1e-14);
  EXPECT_NEAR(s.acceleration(0.3).x(), 0.0, 1e-13);
  EXPECT_NEAR(s.position(0.1).z(), 2.0, 1e-15);
  // Clamping outside [0, T].
  EXPECT_NEAR(s.position(-1.0).x(), 1.0, 1e-15);
  EXPECT_NEAR(s.position(9.0).x(), 2.0, 1e-15);
}

TEST(UniformBspline, MatchesDeBoorOnRandomSplines) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    const int N = 4 + trial;
    const double dt = 0.1 + 0.1 * trial;
    const UniformBspline s = random_spline(rng, N, dt);
    Eigen::MatrixXd P(3, N);
    for (int i = 0; i < N; ++i) P.col(i) = s.control_points()[static_cast<size_t>(i)];
    std::vector<double> knots;
    for (int j = 0; j < N + 4; ++j) knots.push_back((j - 3) * dt);
    std::uniform_real_distribution<double> ut(0.0, s.duration_s());
    for (int k = 0; k < 50; ++k) {
      const double t = k == 0 ? 0.0 : (k == 1 ? s.duration_s() * (1 - 1e-12) : ut(rng));
      for (int order = 0; order <= 3; ++order) {
        const Eigen::VectorXd ref = testing::de_boor(P, knots, 3, t, order);
        const Vector3d got = s.evaluate(t, order);
        const double tol = 1e-10 * std::pow(1.0 / dt, order) * 10.0;
        EXPECT_NEAR((got - ref).norm(), 0.0, tol) << "N " << N << " t " << t << " order " << order;
      }
    }
  }
}

TEST(UniformBspline, DerivativeControlPointsAndBoundaryState) {
  std::mt19937 rng(3);
  const UniformBspline s = random_spline(rng, 9, 0.4);
  const auto V = s.velocity_control_points();
  const auto A = s.acceleration_control_points();
  ASSERT_EQ(V.size(), 8u);
  ASSERT_EQ(A.size(), 7u);
  // Start / end state from the first / last three points.
  const auto& P = s.control_points();
  EXPECT_NEAR((s.position(0.0) - (P[0] + 4 * P[1] + P[2]) / 6.0).norm(), 0.0, 1e-14);
  EXPECT_NEAR((s.velocity(0.0) - (V[0] + V[1]) / 2.0).norm(), 0.0, 1e-13);
  EXPECT_NEAR((s.acceleration(0.0) - A[0]).norm(), 0.0, 1e-12);
  EXPECT_NEAR((s.acceleration(s.duration_s()) - A.back()).norm(), 0.0, 1e-12);
  // Acceleration is linear between its control points: at each knot it equals A_i.
  for (int i = 0; i < s.num_intervals(); ++i) {
    EXPECT_NEAR((s.acceleration(i * 0.4) - A[static_cast<size_t>(i)]).norm(), 0.0, 1e-11);
  }
  // boundary_control_points inverts the boundary formulas, at both ends.
  const Vector3d p(1, 2, 3), v(-0.5, 0.2, 0.1), a(0.3, -1.0, 2.0);
  const auto q = boundary_control_points(p, v, a, 0.4);
  std::vector<Vector3d> pts = {q[0], q[1], q[2], q[0], q[1], q[2]};
  const UniformBspline b = std::move(UniformBspline::create(pts, 0.4)).value();
  EXPECT_NEAR((b.position(0.0) - p).norm(), 0.0, 1e-14);
  EXPECT_NEAR((b.velocity(0.0) - v).norm(), 0.0, 1e-13);
  EXPECT_NEAR((b.acceleration(0.0) - a).norm(), 0.0, 1e-12);
  EXPECT_NEAR((b.position(b.duration_s()) - p).norm(), 0.0, 1e-14);
  EXPECT_NEAR((b.velocity(b.duration_s()) - v).norm(), 0.0, 1e-13);
  EXPECT_NEAR((b.acceleration(b.duration_s()) - a).norm(), 0.0, 1e-12);
}

TEST(UniformBspline, RejectsBadInput) {
  std::vector<Vector3d> three(3, Vector3d::Zero());
  EXPECT_FALSE(UniformBspline::create(three, 1.0).ok());
  std::vector<Vector3d> four(4, Vector3d::Zero());
  EXPECT_TRUE(UniformBspline::create(four, 1.0).ok());
  EXPECT_FALSE(UniformBspline::create(four, 0.0).ok());
  EXPECT_FALSE(UniformBspline::create(four, -1.0).ok());
  EXPECT_FALSE(UniformBspline::create(four, std::numeric_limits<double>::quiet_NaN()).ok());
  four[2].y() = std::numeric_limits<double>::infinity();
  const auto r = UniformBspline::create(four, 1.0);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("control point 2"), std::string::npos);
}

TEST(QuinticHermite, MeetsTheEndConditions) {
  const auto c = quintic_hermite(1.0, -2.0, 0.5, 3.0, 0.7, -1.5, 1.3);
  const std::vector<double> cv(c.begin(), c.end());
  const PolyValue a = evaluate_polynomial(cv, 0.0);
  const PolyValue b = evaluate_polynomial(cv, 1.3);
  EXPECT_NEAR(a.value, 1.0, 1e-13);
  EXPECT_NEAR(a.d1, -2.0, 1e-13);
  EXPECT_NEAR(a.d2, 0.5, 1e-13);
  EXPECT_NEAR(b.value, 3.0, 1e-12);
  EXPECT_NEAR(b.d1, 0.7, 1e-12);
  EXPECT_NEAR(b.d2, -1.5, 1e-11);
}

TEST(PolyConversion, EqualsTheSplineAtRandomTimes) {
  std::mt19937 rng(11);
  const UniformBspline s = random_spline(rng, 17, 0.37);  // 14 intervals
  std::vector<Vec1> ypts;
  std::uniform_real_distribution<double> uy(-1.0, 1.0);
  for (int i = 0; i < 17; ++i) ypts.emplace_back(uy(rng));
  const UniformBspline1d yaw = std::move(UniformBspline1d::create(ypts, 0.37)).value();
  const common::Time t0 = common::Time::from_seconds(50.0);
  const PolyTrajectory traj = to_poly_trajectory(s, yaw, t0, 4);
  ASSERT_TRUE(traj.validate().ok()) << traj.validate().error().message;
  EXPECT_EQ(traj.segments.size(), 14u);
  EXPECT_EQ(traj.id, 4u);
  EXPECT_NEAR(traj.duration_s(), s.duration_s(), 1e-12);
  std::uniform_real_distribution<double> ut(0.0, s.duration_s());
  for (int k = 0; k < 1000; ++k) {
    const double t = ut(rng);
    const Setpoint sp = traj.sample_at(t);
    EXPECT_NEAR((sp.position - s.position(t)).norm(), 0.0, 1e-9) << t;
    EXPECT_NEAR((sp.velocity - s.velocity(t)).norm(), 0.0, 1e-9) << t;
    EXPECT_NEAR((sp.acceleration - s.acceleration(t)).norm(), 0.0, 1e-9) << t;
    // Same knots: the quintic Hermite reproduces the cubic yaw exactly.
    EXPECT_NEAR(sp.yaw_rad, yaw.position(t)[0], 1e-9) << t;
    EXPECT_NEAR(sp.yaw_rate_rad_s, yaw.velocity(t)[0], 1e-9) << t;
  }
  for (const PolySegment& seg : traj.segments) {
    EXPECT_LE(seg.cx.size(), 6u);
    EXPECT_LE(seg.cyaw.size(), 6u);
  }
}

TEST(PolyConversion, YawOnDifferentKnotsIsC2AndClose) {
  std::mt19937 rng(5);
  const UniformBspline s = random_spline(rng, 17, 0.3);  // 14 intervals, T = 4.2 s
  // 12-interval yaw over the same duration: smooth turn with random control points.
  std::vector<Vec1> ypts;
  std::uniform_real_distribution<double> uy(-0.3, 0.3);
  for (int i = 0; i < 15; ++i) ypts.emplace_back(0.2 * i + uy(rng));
  const UniformBspline1d yaw = std::move(UniformBspline1d::create(ypts, 4.2 / 12)).value();
  const PolyTrajectory traj = to_poly_trajectory(s, yaw, common::Time{}, 0);
  ASSERT_TRUE(traj.validate().ok());
  double t = 0.0;
  double max_err = 0.0;
  for (size_t i = 0; i < traj.segments.size(); ++i) {
    const PolySegment& seg = traj.segments[i];
    // Exact at both ends of every segment (value, rate, acceleration).
    const std::vector<double>& c = seg.cyaw;
    for (double tau : {0.0, seg.duration_s}) {
      const PolyValue v = evaluate_polynomial(c, tau);
      const YawState ref = yaw_state(yaw, t + tau);
      EXPECT_NEAR(v.value, ref.yaw_rad, 1e-10);
      EXPECT_NEAR(v.d1, ref.rate_rad_s, 1e-9);
      EXPECT_NEAR(v.d2, ref.acc_rad_s2, 1e-7);
    }
    for (int k = 0; k <= 20; ++k) {
      const double tau = seg.duration_s * k / 20.0;
      max_err =
          std::max(max_err, std::abs(evaluate_polynomial(c, tau).value - yaw.position(t + tau)[0]));
    }
    t += seg.duration_s;
  }
  EXPECT_LT(max_err, 2e-3);  // resampling error over a whole interval with a yaw knot
}

TEST(PolyConversion, LongSplinesAreSplitIntoConsecutiveTrajectories) {
  std::mt19937 rng(2);
  const UniformBspline s = random_spline(rng, 48, 0.25);  // 45 intervals
  const common::Time t0 = common::Time::from_seconds(10.0);
  const std::vector<PolyTrajectory> parts = to_poly_trajectories(s, 0.7, t0, 9);
  ASSERT_EQ(parts.size(), 3u);
  EXPECT_EQ(parts[0].segments.size(), 20u);
  EXPECT_EQ(parts[1].segments.size(), 20u);
  EXPECT_EQ(parts[2].segments.size(), 5u);
  for (size_t k = 0; k < parts.size(); ++k) {
    ASSERT_TRUE(parts[k].validate().ok());
    EXPECT_EQ(parts[k].id, 9u + k);
    EXPECT_EQ(parts[k].t0,
              t0 + common::Duration::from_seconds(20.0 * 0.25 * static_cast<double>(k)));
  }
  std::uniform_real_distribution<double> ut(0.0, s.duration_s());
  for (int k = 0; k < 300; ++k) {
    const double t = ut(rng);
    const size_t part = std::min<size_t>(static_cast<size_t>(t / 5.0), 2);
    const Setpoint sp = parts[part].sample_at(t - 5.0 * static_cast<double>(part));
    EXPECT_NEAR((sp.position - s.position(t)).norm(), 0.0, 1e-9);
    EXPECT_EQ(sp.yaw_rad, 0.7);
  }
  // to_poly_trajectory keeps only the first kMaxSegments intervals.
  std::vector<Vec1> ypts(48, Vec1(0.0));
  const UniformBspline1d yaw = std::move(UniformBspline1d::create(ypts, 0.25)).value();
  EXPECT_EQ(to_poly_trajectory(s, yaw, t0, 0).segments.size(), PolyTrajectoryLimits::kMaxSegments);
}

}  // namespace
}  // namespace sage::trajectory
