#include "components/trajectory/bspline_optimizer.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <random>

#include <gtest/gtest.h>

#include "components/trajectory/bspline_cost_terms.h"
#include "components/trajectory/feasibility.h"
#include "components/trajectory/testing/reference_maps.h"

namespace sage::trajectory {
namespace {

using Eigen::Vector3d;

// Central-difference Jacobian of `f` vs its analytic one, at `params`.
void expect_jacobians_match(const ceres::CostFunction& f, std::vector<std::vector<double>> params,
                            double tol, const char* what) {
  const int nr = f.num_residuals();
  const std::vector<int32_t>& sizes = f.parameter_block_sizes();
  std::vector<const double*> ptrs;
  for (auto& p : params) ptrs.push_back(p.data());
  std::vector<std::vector<double>> J(sizes.size());
  std::vector<double*> jptrs;
  for (size_t b = 0; b < sizes.size(); ++b) {
    J[b].assign(static_cast<size_t>(nr * sizes[b]), 0.0);
    jptrs.push_back(J[b].data());
  }
  std::vector<double> r(static_cast<size_t>(nr));
  ASSERT_TRUE(f.Evaluate(ptrs.data(), r.data(), jptrs.data()));
  const double h = 1e-6;
  for (size_t b = 0; b < sizes.size(); ++b) {
    for (int k = 0; k < sizes[b]; ++k) {
      std::vector<double> rp(static_cast<size_t>(nr)), rm(static_cast<size_t>(nr));
      const double x = params[b][static_cast<size_t>(k)];
      params[b][static_cast<size_t>(k)] = x + h;
      ASSERT_TRUE(f.Evaluate(ptrs.data(), rp.data(), nullptr));
      params[b][static_cast<size_t>(k)] = x - h;
      ASSERT_TRUE(f.Evaluate(ptrs.data(), rm.data(), nullptr));
      params[b][static_cast<size_t>(k)] = x;
      for (int i = 0; i < nr; ++i) {
        const double num = (rp[static_cast<size_t>(i)] - rm[static_cast<size_t>(i)]) / (2 * h);
        const double ana = J[b][static_cast<size_t>(i * sizes[b] + k)];
        EXPECT_NEAR(ana, num, tol * (1.0 + std::abs(num)))
            << what << ": block " << b << " param " << k << " residual " << i;
      }
    }
  }
}

TEST(CostTerms, AnalyticJacobiansMatchNumericDifferences) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto v3 = [&] { return std::vector<double>{u(rng), u(rng), u(rng)}; };
  for (int trial = 0; trial < 10; ++trial) {
    const std::vector<double> dt = {0.3 + 0.05 * trial};
    expect_jacobians_match(internal::SmoothnessCost<3>(20.0), {v3(), v3(), v3(), v3()}, 1e-6,
                           "smoothness");
    // Velocity / acceleration limits low enough to be active.
    expect_jacobians_match(internal::VelocityLimitCost<3>(0.5, 1.0), {v3(), v3(), dt}, 1e-5,
                           "velocity");
    expect_jacobians_match(internal::AccelerationLimitCost<3>(1.0, 1.0), {v3(), v3(), v3(), dt},
                           1e-5, "acceleration");
    expect_jacobians_match(internal::VelocityLimitCost<1>(0.5, 1.0), {{u(rng)}, {u(rng)}, dt}, 1e-5,
                           "yaw rate");
    const Vector3d p(u(rng), u(rng), u(rng)), v(u(rng), u(rng), u(rng)), a(u(rng), u(rng), u(rng));
    expect_jacobians_match(internal::PointTargetCost<3>(p, 50.0), {v3()}, 1e-6, "target");
    // Boundary elimination: 8 points, head 0..2, free 3..4, tail 5..7 (E + offsets).
    internal::BoundaryModel<3> model;
    model.start_p = p;
    model.start_v = v;
    model.start_a = a;
    model.end_v = Vector3d(u(rng), u(rng), u(rng));
    model.end_a = Vector3d(u(rng), u(rng), u(rng));
    model.num_points = 8;
    std::vector<double> storage(24, 0.0);
    double E[3] = {0, 0, 0}, dts = 0.3;
    const internal::MappedCost<3> head(new internal::SmoothnessCost<3>(20.0), {0, 1, 2, 3}, false,
                                       &model, storage.data(), E, &dts);
    ASSERT_EQ(head.parameter_blocks().size(), 2u);  // P_3, dt
    expect_jacobians_match(head, {v3(), dt}, 1e-6, "mapped head");
    const internal::MappedCost<3> tail(new internal::SmoothnessCost<3>(20.0), {4, 5, 6, 7}, false,
                                       &model, storage.data(), E, &dts);
    ASSERT_EQ(tail.parameter_blocks().size(), 3u);  // P_4, E, dt
    expect_jacobians_match(tail, {v3(), v3(), dt}, 1e-6, "mapped tail");
    const internal::MappedCost<3> acc(new internal::AccelerationLimitCost<3>(0.5, 1.0), {1, 2, 3},
                                      true, &model, storage.data(), E, &dts);
    expect_jacobians_match(acc, {v3(), dt}, 1e-5, "mapped acceleration");
    const internal::MappedCost<3> vel(new internal::VelocityLimitCost<3>(0.3, 1.0), {4, 5}, true,
                                      &model, storage.data(), E, &dts);
    expect_jacobians_match(vel, {v3(), v3(), dt}, 1e-5, "mapped velocity");
    // The mapped boundary points reproduce the boundary state.
    const std::array<Vector3d, 3> q = boundary_control_points(p, v, a, 0.3);
    std::vector<Vector3d> pts = {q[0], q[1], q[2], q[0], q[1], q[2]};
    const UniformBspline b = std::move(UniformBspline::create(pts, 0.3)).value();
    EXPECT_NEAR((b.velocity(0.0) - v).norm(), 0.0, 1e-12);
    expect_jacobians_match(internal::TimeCost(14, 3.0), {dt}, 1e-6, "time");
    const double s = 0.5 + 0.4 * u(rng);
    expect_jacobians_match(internal::SplinePointCost(internal::cubic_bspline_basis(s), 0.3, 10.0),
                           {{u(rng)}, {u(rng)}, {u(rng)}, {u(rng)}}, 1e-6, "spline point");
  }
  // Inactive limits: zero residual and Jacobian.
  const internal::VelocityLimitCost<3> slow(100.0, 1.0);
  const double p0[3] = {0, 0, 0}, p1[3] = {0.1, 0, 0}, dtv[1] = {0.5};
  const double* ps[3] = {p0, p1, dtv};
  double r = 1.0, j0[3], j1[3], j2[1];
  double* js[3] = {j0, j1, j2};
  ASSERT_TRUE(slow.Evaluate(ps, &r, js));
  EXPECT_EQ(r, 0.0);
  EXPECT_EQ(j0[0], 0.0);
  EXPECT_EQ(j2[0], 0.0);
}

TEST(CostTerms, ClearanceFollowsTheEsdfAndTreatsOutsideAndUnknownAsObstacles) {
  // Wall x in [2, 2.5] (full box), box [0, 4] x [0, 2] x [0, 2].
  mapping::VoxelMap map =
      testing::make_box_map(Vector3d(0, 0, 0), Vector3d(4, 2, 2), {{{2.0, -1, -1}, {2.5, 3, 3}}});
  const internal::ClearanceField field(map, true);
  const internal::ClearanceCost cost(&field, 0.7, 50.0);
  // Near the wall (hinge active, off voxel centres): analytic vs numeric.
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> ux(1.45, 1.9), uyz(0.6, 1.4);
  for (int k = 0; k < 20; ++k) {
    expect_jacobians_match(cost, {{ux(rng) + 0.013, uyz(rng) + 0.007, uyz(rng) + 0.003}}, 1e-4,
                           "clearance");
  }
  // The ESDF is the distance between voxel centres: at x = 1.55 (centre of voxel 15) the
  // wall's first voxel centre is 2.05, so d = 0.5 and the residual sqrt(50) * 0.2.
  const double at[3] = {1.55, 1.05, 1.05};
  const double* ps[1] = {at};
  double r = 0.0, j[3];
  double* js[1] = {j};
  ASSERT_TRUE(cost.Evaluate(ps, &r, js));
  EXPECT_NEAR(r, std::sqrt(50.0) * 0.2, 1e-9);
  EXPECT_GT(j[0], 0.0);  // moving towards +x (the wall) raises the residual
  // Far away: inactive.
  const double far[3] = {0.5, 1.05, 1.05};
  ps[0] = far;
  ASSERT_TRUE(cost.Evaluate(ps, &r, js));
  EXPECT_EQ(r, 0.0);
  // Outside the box: negative distance growing with the distance, gradient back inside.
  const auto out = field.query(Vector3d(-1.0, 1.0, 1.0));
  EXPECT_NEAR(out.distance_m, -1.0, 1e-12);
  EXPECT_NEAR((out.gradient - Vector3d(1, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_LT(field.query(Vector3d(-2.0, 1.0, 1.0)).distance_m, out.distance_m);
  // Unknown voxel: distance 0, no gradient; with unknown_is_obstacle = false: the ESDF.
  map.set_state(map.voxel_of(Vector3d(0.5, 1.0, 1.0)), mapping::VoxelState::kUnknown);
  map.update_esdf();
  EXPECT_EQ(field.query(Vector3d(0.52, 1.01, 1.01)).distance_m, 0.0);
  const internal::ClearanceField lenient(map, false);
  EXPECT_GT(lenient.query(Vector3d(0.52, 1.01, 1.01)).distance_m, 1.0);
  // Non-finite.
  EXPECT_EQ(field.query(Vector3d(std::numeric_limits<double>::quiet_NaN(), 1, 1)).distance_m, 0.0);
}

struct CorridorCase {
  mapping::VoxelMap map = testing::make_corridor_with_pillar();
  BoundaryState start;
  std::vector<Vector3d> path;
  CorridorCase() {
    start.position = Vector3d(1.5, 0.0, 1.5);
    // A poor initial path that brushes the pillar (0.2 m from its face at y = -0.3).
    path = {{1.5, 0.0, 1.5}, {4.5, -0.5, 1.5}, {5.5, -0.5, 1.5}, {8.5, 0.0, 1.5}};
  }
};

BsplineOptimizerConfig deterministic_config() {
  BsplineOptimizerConfig c;
  c.max_solve_time_s.reset();
  return c;
}

TEST(BsplineOptimizer, CorridorWithPillarKeepsClearanceLimitsAndEnds) {
  CorridorCase cc;
  const DynamicLimits limits;
  const InitialSplineBuilder builder =
      std::move(InitialSplineBuilder::create(InitialSplineConfig{}, limits)).value();
  const InitialSpline init = std::move(builder.build(cc.start, cc.path)).value();
  const BsplineOptimizer opt =
      std::move(BsplineOptimizer::create(deterministic_config(), limits)).value();
  const auto r = opt.optimize(init.spline, cc.start, init.end, cc.map);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const UniformBspline& s = r->spline;
  EXPECT_GT(r->stats.iterations, 0);
  EXPECT_LT(r->stats.final_cost, r->stats.initial_cost);

  auto min_clearance = [&](const UniformBspline& sp) {
    double m = std::numeric_limits<double>::infinity();
    for (double t = 0.0; t <= sp.duration_s(); t += 0.01) {
      m = std::min(m, *cc.map.distance(sp.position(t)));
    }
    return m;
  };
  const double before = min_clearance(init.spline);
  const double after = min_clearance(s);
  EXPECT_LT(before, 0.4);  // the test is meaningful: the initial spline is too close
  EXPECT_GE(after, 0.5) << "before " << before;
  // Starts at the start state (exactly, after the boundary projection), ends near the goal
  // at rest.
  EXPECT_NEAR((s.position(0.0) - cc.start.position).norm(), 0.0, 1e-9);
  EXPECT_NEAR(s.velocity(0.0).norm(), 0.0, 1e-9);
  EXPECT_NEAR(s.acceleration(0.0).norm(), 0.0, 1e-8);
  // Soft end (weight 50 against smoothness 20 and min-time 3): ~0.11 m short here.
  EXPECT_LT((s.position(s.duration_s()) - cc.path.back()).norm(), 0.15);
  EXPECT_NEAR(s.velocity(s.duration_s()).norm(), 0.0, 1e-9);
  // Limits within 10 % (the planner's feasibility step re-times the remainder).
  const FeasibilityReport f = check_feasibility(s, nullptr, limits, 0.0);
  EXPECT_LT(f.max_velocity_m_s, 2.0 * 1.1);
  EXPECT_LT(f.max_acceleration_m_s2, 3.0 * 1.1);
  // Min-time pulled the duration below the initial allocation's.
  EXPECT_LT(s.duration_s(), init.spline.duration_s() * 1.05);
}

TEST(BsplineOptimizer, DeterministicWithoutTheWallClockCap) {
  CorridorCase cc;
  const InitialSplineBuilder builder =
      std::move(InitialSplineBuilder::create(InitialSplineConfig{}, DynamicLimits{})).value();
  const InitialSpline init = std::move(builder.build(cc.start, cc.path)).value();
  const BsplineOptimizer opt =
      std::move(BsplineOptimizer::create(deterministic_config(), DynamicLimits{})).value();
  const auto a = opt.optimize(init.spline, cc.start, init.end, cc.map);
  const auto b = opt.optimize(init.spline, cc.start, init.end, cc.map);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->stats.iterations, b->stats.iterations);
  ASSERT_EQ(a->spline.num_control_points(), b->spline.num_control_points());
  EXPECT_EQ(std::memcmp(&a->spline.control_points()[0], &b->spline.control_points()[0],
                        sizeof(Vector3d) * a->spline.control_points().size()),
            0);
  const double dta = a->spline.knot_span_s(), dtb = b->spline.knot_span_s();
  EXPECT_EQ(std::memcmp(&dta, &dtb, sizeof(double)), 0);
}

TEST(BsplineOptimizer, IterationCapIsHonoured) {
  CorridorCase cc;
  const InitialSplineBuilder builder =
      std::move(InitialSplineBuilder::create(InitialSplineConfig{}, DynamicLimits{})).value();
  const InitialSpline init = std::move(builder.build(cc.start, cc.path)).value();
  BsplineOptimizerConfig c = deterministic_config();
  c.max_num_iterations = 2;
  const BsplineOptimizer opt = std::move(BsplineOptimizer::create(c, DynamicLimits{})).value();
  const auto r = opt.optimize(init.spline, cc.start, init.end, cc.map);
  ASSERT_TRUE(r.ok());
  EXPECT_LE(r->stats.iterations, 2);
}

TEST(BsplineOptimizer, RejectsBadConfigAndInput) {
  BsplineOptimizerConfig c;
  c.min_knot_span_s = 0.0;
  EXPECT_FALSE(BsplineOptimizer::create(c, DynamicLimits{}).ok());
  c = BsplineOptimizerConfig{};
  c.max_solve_time_s = -1.0;
  EXPECT_FALSE(BsplineOptimizer::create(c, DynamicLimits{}).ok());
  DynamicLimits l;
  l.max_velocity_m_s = 0.0;
  EXPECT_FALSE(BsplineOptimizer::create(BsplineOptimizerConfig{}, l).ok());

  CorridorCase cc;
  const InitialSplineBuilder builder =
      std::move(InitialSplineBuilder::create(InitialSplineConfig{}, DynamicLimits{})).value();
  const InitialSpline init = std::move(builder.build(cc.start, cc.path)).value();
  const BsplineOptimizer opt =
      std::move(BsplineOptimizer::create(BsplineOptimizerConfig{}, DynamicLimits{})).value();
  BoundaryState bad = init.end;
  bad.position.x() = std::numeric_limits<double>::quiet_NaN();
  const auto r = opt.optimize(init.spline, cc.start, bad, cc.map);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("not finite"), std::string::npos);
}

}  // namespace
}  // namespace sage::trajectory
