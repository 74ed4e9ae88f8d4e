#include "components/trajectory/initial_spline.h"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "components/trajectory/feasibility.h"
#include "components/trajectory/testing/reference_trajectory.h"

namespace sage::trajectory {
namespace {

using Eigen::Vector3d;

TEST(TruncatePath, CutsAtTheMaximumLengthAndMergesDuplicates) {
  const std::vector<Vector3d> path = {{0, 0, 1}, {3, 0, 1}, {3, 0, 1}, {3, 4, 1}, {10, 4, 1}};
  const TruncatedPath t = truncate_path(path, 7.0);
  ASSERT_EQ(t.points.size(), 3u);  // duplicate merged, cut exactly at (3, 4)
  EXPECT_TRUE(t.truncated);
  EXPECT_DOUBLE_EQ(t.length_m, 7.0);
  EXPECT_NEAR((t.points.back() - Vector3d(3, 4, 1)).norm(), 0.0, 1e-12);

  const TruncatedPath t2 = truncate_path(path, 5.0);
  ASSERT_EQ(t2.points.size(), 3u);
  EXPECT_NEAR((t2.points.back() - Vector3d(3, 2, 1)).norm(), 0.0, 1e-12);

  const TruncatedPath full = truncate_path(path, 100.0);
  EXPECT_FALSE(full.truncated);
  EXPECT_DOUBLE_EQ(full.length_m, 14.0);
  EXPECT_EQ(full.points.size(), 4u);
}

TEST(MinJerk, SingleRestToRestSegmentIsTheClosedForm) {
  // x(t) = 2 (10 s^3 - 15 s^4 + 6 s^5), s = t / T: the classic minimum-jerk profile.
  const double T = 2.0;
  const auto r = solve_min_jerk({{0, 0, 0}, {2, 0, 0}}, {T}, Vector3d::Zero(), Vector3d::Zero(),
                                Vector3d::Zero(), Vector3d::Zero());
  ASSERT_TRUE(r.ok()) << r.error().message;
  for (double t : {0.0, 0.3, 1.0, 1.7, 2.0}) {
    const double s = t / T;
    const double x = 2.0 * (10 * std::pow(s, 3) - 15 * std::pow(s, 4) + 6 * std::pow(s, 5));
    EXPECT_NEAR(r->sample_at(t).position.x(), x, 1e-12);
    EXPECT_NEAR(r->sample_at(t).position.y(), 0.0, 1e-12);
  }
}

TEST(MinJerk, PassesThroughWaypointsWithC4ContinuityAndIsOptimal) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::vector<Vector3d> w = {{0, 0, 1}};
  for (int i = 0; i < 5; ++i) w.push_back(w.back() + Vector3d(1.5, u(rng), 0.3 * u(rng)));
  const std::vector<double> T = {1.1, 0.8, 1.4, 0.9, 1.2};
  const Vector3d v0(0.5, -0.2, 0.1), a0(0.3, 0.0, -0.2), v1(0.1, 0.2, 0.0), a1(0, 0, 0);
  const auto r = solve_min_jerk(w, T, v0, a0, v1, a1);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->segments.size(), 5u);
  EXPECT_NEAR((r->sample_at(0.0).velocity - v0).norm(), 0.0, 1e-10);
  EXPECT_NEAR((r->sample_at(0.0).acceleration - a0).norm(), 0.0, 1e-10);
  const PolySegment& last = r->segments.back();
  EXPECT_NEAR((last.sample(last.duration_s).position - w.back()).norm(), 0.0, 1e-10);
  EXPECT_NEAR((last.sample(last.duration_s).velocity - v1).norm(), 0.0, 1e-10);
  double t = 0.0;
  for (size_t i = 0; i + 1 < r->segments.size(); ++i) {
    const PolySegment& a = r->segments[i];
    const PolySegment& b = r->segments[i + 1];
    t += a.duration_s;
    EXPECT_NEAR((a.sample(a.duration_s).position - w[i + 1]).norm(), 0.0, 1e-10);
    EXPECT_NEAR((b.sample(0.0).position - w[i + 1]).norm(), 0.0, 1e-10);
    // Derivatives 1..4 continuous (the optimality conditions of minimum jerk).
    for (const auto& [ca, cb] : {std::pair{&a.cx, &b.cx}, std::pair{&a.cy, &b.cy}}) {
      for (int k = 1; k <= 4; ++k) {
        double da = 0.0;
        for (size_t j = static_cast<size_t>(k); j < ca->size(); ++j) {
          double f = 1.0;
          for (int m = 0; m < k; ++m) f *= static_cast<double>(j) - m;
          da += f * (*ca)[j] * std::pow(a.duration_s, static_cast<double>(j) - k);
        }
        double fk = 1.0;
        for (int m = 1; m <= k; ++m) fk *= m;
        EXPECT_NEAR(da, fk * (*cb)[static_cast<size_t>(k)], 1e-8) << "junction " << i << " d" << k;
      }
    }
  }
  // Optimality against the oracle: random admissible perturbations (zero value, first and
  // second derivative at every waypoint, so the constraints still hold) never lower the
  // integral of |jerk|^2.
  const double best = testing::integrate_jerk_squared(*r);
  for (int trial = 0; trial < 20; ++trial) {
    PolyTrajectory p = *r;
    for (PolySegment& s : p.segments) {
      // q(t) = e t^3 (t - T)^3 has q, q', q'' zero at 0 and T.
      const double e = 0.05 * u(rng);
      const double Ts = s.duration_s;
      const std::vector<double> q = {0, 0, 0, -e * Ts * Ts * Ts, 3 * e * Ts * Ts, -3 * e * Ts, e};
      s.cx.resize(7, 0.0);
      for (size_t j = 0; j < 7; ++j) s.cx[j] += q[j];
    }
    EXPECT_GE(testing::integrate_jerk_squared(p), best - 1e-9);
  }
}

TEST(InitialSpline, FollowsTheWaypointsAndMeetsTheBoundaryStates) {
  const InitialSplineBuilder b =
      std::move(InitialSplineBuilder::create(InitialSplineConfig{}, DynamicLimits{})).value();
  BoundaryState start;
  start.position = Vector3d(0.05, -0.02, 1.0);  // A* starts at the cell centre (0, 0, 1)
  start.velocity = Vector3d(0.8, 0.3, 0.0);
  start.acceleration = Vector3d(0.2, -0.1, 0.0);
  const std::vector<Vector3d> path = {{0, 0, 1}, {2, 1, 1}, {3, 3, 1.5}, {5, 3, 1.5}};
  const auto r = b.build(start, path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FALSE(r->truncated);
  ASSERT_EQ(r->waypoints.size(), 4u);
  EXPECT_EQ(r->waypoints.front(), start.position);  // snapped
  const UniformBspline& s = r->spline;
  EXPECT_GE(s.num_intervals(), 8);
  EXPECT_LE(s.num_intervals(), 20);
  EXPECT_NEAR(s.num_intervals(), std::ceil(r->path_length_m / 0.5), 0.0);
  // Exact boundary states.
  EXPECT_NEAR((s.position(0.0) - start.position).norm(), 0.0, 1e-12);
  EXPECT_NEAR((s.velocity(0.0) - start.velocity).norm(), 0.0, 1e-11);
  EXPECT_NEAR((s.acceleration(0.0) - start.acceleration).norm(), 0.0, 1e-10);
  EXPECT_NEAR((s.position(s.duration_s()) - path.back()).norm(), 0.0, 1e-12);
  EXPECT_NEAR(s.velocity(s.duration_s()).norm(), 0.0, 1e-11);
  // The min-jerk passes through the waypoints exactly; the fitted spline closely.
  double t = 0.0;
  for (size_t i = 0; i < r->min_jerk.segments.size(); ++i) {
    t += r->min_jerk.segments[i].duration_s;
    const PolySegment& seg = r->min_jerk.segments[i];
    EXPECT_NEAR((seg.sample(seg.duration_s).position - r->waypoints[i + 1]).norm(), 0.0, 1e-9);
    EXPECT_LT((s.position(t) - r->waypoints[i + 1]).norm(), 0.05) << "waypoint " << i + 1;
  }
  EXPECT_NEAR(s.duration_s(), r->min_jerk.duration_s(), 1e-9);
  // Roughly within the limits (the allocation targets them; the planner retimes the rest).
  const FeasibilityReport f = check_feasibility(s, nullptr, DynamicLimits{}, 0.0);
  EXPECT_LT(f.max_velocity_m_s, 2.0 * 1.15);
  EXPECT_LT(f.max_acceleration_m_s2, 3.0 * 1.3);
  EXPECT_GT(f.max_velocity_m_s, 1.0);  // and not needlessly slow
}

TEST(InitialSpline, TruncatesTo7mAndEndsAtRest) {
  const InitialSplineBuilder b =
      std::move(InitialSplineBuilder::create(InitialSplineConfig{}, DynamicLimits{})).value();
  BoundaryState start;
  start.position = Vector3d(0, 0, 1);
  const auto r = b.build(start, {{0, 0, 1}, {4, 0, 1}, {4, 6, 1}}, Vector3d(1.0, 0, 0));
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->truncated);
  EXPECT_DOUBLE_EQ(r->path_length_m, 7.0);
  EXPECT_NEAR((r->end.position - Vector3d(4, 3, 1)).norm(), 0.0, 1e-12);
  EXPECT_EQ(r->end.velocity, Vector3d::Zero());  // requested end velocity dropped: truncated
  EXPECT_NEAR((r->spline.position(r->spline.duration_s()) - Vector3d(4, 3, 1)).norm(), 0.0, 1e-12);
  EXPECT_EQ(r->spline.num_intervals(), 14);

  // Not truncated: the requested end velocity is met.
  const auto r2 = b.build(start, {{0, 0, 1}, {3, 0, 1}}, Vector3d(1.0, 0, 0));
  ASSERT_TRUE(r2.ok());
  EXPECT_NEAR((r2->spline.velocity(r2->spline.duration_s()) - Vector3d(1, 0, 0)).norm(), 0.0,
              1e-10);
  EXPECT_EQ(r2->spline.num_intervals(), 8);  // 3 m / 0.5 m = 6 -> at least 8
}

TEST(InitialSpline, RejectsBadInputClearly) {
  const InitialSplineBuilder b =
      std::move(InitialSplineBuilder::create(InitialSplineConfig{}, DynamicLimits{})).value();
  BoundaryState start;
  start.position = Vector3d(0, 0, 1);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto r = b.build(start, {{0, 0, 1}, {nan, 0, 1}});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("(the goal) is not finite"), std::string::npos);
  BoundaryState bad = start;
  bad.velocity.y() = nan;
  r = b.build(bad, {{0, 0, 1}, {2, 0, 1}});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("start state is not finite"), std::string::npos);
  EXPECT_FALSE(b.build(start, {}).ok());
  r = b.build(start, {{0, 0, 1}, {0.01, 0, 1}});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("below"), std::string::npos);

  InitialSplineConfig c;
  c.max_intervals = 21;  // more than one trajectory_t
  EXPECT_FALSE(InitialSplineBuilder::create(c, DynamicLimits{}).ok());
  c = InitialSplineConfig{};
  c.min_intervals = 12;
  c.max_intervals = 10;
  EXPECT_FALSE(InitialSplineBuilder::create(c, DynamicLimits{}).ok());
}

}  // namespace
}  // namespace sage::trajectory
