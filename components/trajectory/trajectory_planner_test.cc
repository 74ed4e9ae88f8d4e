#include "components/trajectory/trajectory_planner.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "components/common/config.h"
#include "components/trajectory/testing/reference_maps.h"

namespace sage::trajectory {
namespace {

using Eigen::Vector3d;
constexpr double kDeg = common::kPi / 180.0;

TrajectoryPlannerConfig deterministic_config() {
  TrajectoryPlannerConfig c;
  c.optimizer.max_solve_time_s.reset();
  c.yaw.max_solve_time_s.reset();
  return c;
}

TrajectoryPlanner make_planner(const TrajectoryPlannerConfig& c) {
  auto p = TrajectoryPlanner::create(c);
  EXPECT_TRUE(p.ok()) << (p.ok() ? "" : p.error().message);
  return std::move(p).value();
}

PlanRequest corridor_request(std::vector<Vector3d> path) {
  PlanRequest r;
  r.t0 = common::Time::from_seconds(12.5);
  r.id = 3;
  r.start.position = path.front();
  r.start_yaw_rad = 0.0;
  r.goal_yaw_rad = 30 * kDeg;
  r.path = std::move(path);
  return r;
}

// Sampled maxima of the published trajectory.
struct Sampled {
  double max_v = 0.0, max_a = 0.0, max_yaw_rate = 0.0, min_esdf = 1e9;
};
Sampled sample(const PolyTrajectory& t, const mapping::VoxelMap& map) {
  Sampled s;
  for (double x = 0.0; x <= t.duration_s(); x += 0.005) {
    const Setpoint sp = t.sample_at(x);
    s.max_v = std::max(s.max_v, sp.velocity.norm());
    s.max_a = std::max(s.max_a, sp.acceleration.norm());
    s.max_yaw_rate = std::max(s.max_yaw_rate, std::abs(sp.yaw_rate_rad_s));
    s.min_esdf = std::min(s.min_esdf, map.distance(sp.position).value_or(-1.0));
  }
  return s;
}

const std::vector<Vector3d> kBrushingPath = {
    {1.5, 0.0, 1.5}, {4.5, -0.5, 1.5}, {5.5, -0.5, 1.5}, {8.5, 0.0, 1.5}};

TEST(TrajectoryPlanner, OptimisedTrajectoryOnTheCorridor) {
  const mapping::VoxelMap map = testing::make_corridor_with_pillar();
  const TrajectoryPlanner planner = make_planner(deterministic_config());
  PlanRequest req = corridor_request(kBrushingPath);
  req.start.velocity = Vector3d(0.5, 0.0, 0.0);
  req.start_yaw_rate_rad_s = 0.2;
  const auto r = planner.plan(req, map);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->status, PlanStatus::kOptimized) << r->reason;
  ASSERT_TRUE(r->trajectory.validate().ok());
  EXPECT_EQ(r->trajectory.t0, req.t0);
  EXPECT_EQ(r->trajectory.id, 3u);
  EXPECT_LE(r->trajectory.segments.size(), PolyTrajectoryLimits::kMaxSegments);
  ASSERT_TRUE(r->position.has_value() && r->yaw.has_value());
  EXPECT_GT(r->optimizer.iterations, 0);
  EXPECT_FALSE(r->optimized.collision.collides);
  // Starts at the start state (position, velocity, acceleration, yaw, yaw rate).
  const Setpoint s0 = r->trajectory.sample_at(0.0);
  EXPECT_NEAR((s0.position - req.start.position).norm(), 0.0, 1e-9);
  EXPECT_NEAR((s0.velocity - req.start.velocity).norm(), 0.0, 1e-9);
  EXPECT_NEAR(s0.acceleration.norm(), 0.0, 1e-8);
  EXPECT_NEAR(s0.yaw_rad, 0.0, 1e-9);
  EXPECT_NEAR(s0.yaw_rate_rad_s, 0.2, 1e-9);
  // Ends near the goal at rest, facing the goal yaw.
  const Setpoint s1 = r->trajectory.sample_at(r->trajectory.duration_s());
  EXPECT_LT((s1.position - kBrushingPath.back()).norm(), 0.15);
  EXPECT_NEAR(s1.velocity.norm(), 0.0, 1e-9);
  EXPECT_NEAR(s1.yaw_rad, 30 * kDeg, 2 * kDeg);
  // Limits (sampled on the published polynomials) and clearance.
  const Sampled s = sample(r->trajectory, map);
  EXPECT_LE(s.max_v, 2.0 * 1.05);
  EXPECT_LE(s.max_a, 3.0 * 1.05);
  EXPECT_LE(s.max_yaw_rate, 90 * kDeg * 1.05);
  EXPECT_GE(s.min_esdf, 0.5);
}

TEST(TrajectoryPlanner, DeterministicWithTheWallClockCapsDisabled) {
  const mapping::VoxelMap map = testing::make_corridor_with_pillar();
  const TrajectoryPlanner planner = make_planner(deterministic_config());
  const PlanRequest req = corridor_request(kBrushingPath);
  const auto a = planner.plan(req, map);
  const auto b = planner.plan(req, map);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->trajectory.segments.size(), b->trajectory.segments.size());
  for (size_t i = 0; i < a->trajectory.segments.size(); ++i) {
    const PolySegment& x = a->trajectory.segments[i];
    const PolySegment& y = b->trajectory.segments[i];
    EXPECT_EQ(std::memcmp(&x.duration_s, &y.duration_s, sizeof(double)), 0);
    for (const auto& [cx, cy] : {std::pair{&x.cx, &y.cx}, std::pair{&x.cy, &y.cy},
                                 std::pair{&x.cz, &y.cz}, std::pair{&x.cyaw, &y.cyaw}}) {
      ASSERT_EQ(cx->size(), cy->size());
      EXPECT_EQ(std::memcmp(cx->data(), cy->data(), sizeof(double) * cx->size()), 0) << i;
    }
  }
  EXPECT_EQ(a->optimizer.iterations, b->optimizer.iterations);
}

TEST(TrajectoryPlanner, FallsBackToTheInitialSplineWhenTheOptimisedOneCollides) {
  // Without the clearance term the optimiser straightens the detour through the pillar;
  // the initial spline (following the detour at y = -1) is clear.
  const mapping::VoxelMap map = testing::make_corridor_with_pillar();
  TrajectoryPlannerConfig c = deterministic_config();
  c.optimizer.clearance_weight = 0.0;
  const TrajectoryPlanner planner = make_planner(c);
  const auto r = planner.plan(
      corridor_request({{1.5, 0, 1.5}, {4.0, -1.1, 1.5}, {6.0, -1.1, 1.5}, {8.5, 0, 1.5}}), map);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->status, PlanStatus::kInitial) << r->reason;
  EXPECT_TRUE(r->optimized.attempted);
  EXPECT_FALSE(r->optimized.accepted);
  EXPECT_TRUE(r->optimized.collision.collides);
  EXPECT_TRUE(r->initial.accepted);
  EXPECT_NE(r->reason.find("optimised spline rejected: collision check"), std::string::npos)
      << r->reason;
  EXPECT_NE(r->reason.find("initial spline accepted"), std::string::npos);
  EXPECT_GE(sample(r->trajectory, map).min_esdf, 0.3);
}

TEST(TrajectoryPlanner, BrakesToAStopWhenNoSplinePasses) {
  // A path straight through the pillar, no clearance term: both candidates collide.
  const mapping::VoxelMap map = testing::make_corridor_with_pillar();
  TrajectoryPlannerConfig c = deterministic_config();
  c.optimizer.clearance_weight = 0.0;
  const TrajectoryPlanner planner = make_planner(c);
  PlanRequest req = corridor_request({{1.5, 0, 1.5}, {8.5, 0, 1.5}});
  req.start.velocity = Vector3d(1.2, 0.0, 0.0);
  req.start_yaw_rad = 0.4;
  const auto r = planner.plan(req, map);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->status, PlanStatus::kStop) << r->reason;
  EXPECT_TRUE(r->optimized.collision.collides);
  EXPECT_TRUE(r->initial.collision.collides);
  EXPECT_FALSE(r->position.has_value());
  EXPECT_NE(r->reason.find("braking to a stop"), std::string::npos);
  ASSERT_TRUE(r->trajectory.validate().ok());
  ASSERT_EQ(r->trajectory.segments.size(), 2u);
  // Brakes at 3 m/s^2 for 0.4 s, over 0.24 m, then holds.
  EXPECT_NEAR(r->trajectory.segments[0].duration_s, 0.4, 1e-12);
  EXPECT_NEAR(r->trajectory.sample_at(0.2).acceleration.x(), -3.0, 1e-12);
  const Setpoint end = r->trajectory.sample_at(r->trajectory.duration_s());
  EXPECT_NEAR(end.position.x(), 1.5 + 0.24, 1e-12);
  EXPECT_NEAR(end.velocity.norm(), 0.0, 1e-12);
  EXPECT_EQ(end.yaw_rad, 0.4);
  EXPECT_NEAR(r->trajectory.duration_s(), 0.4 + c.stop_hold_s, 1e-12);
  EXPECT_FALSE(r->stop_collision.collides);

  // Without the optimiser: straight to the initial spline, which collides -> stop.
  c.optimize = false;
  const auto r2 = make_planner(c).plan(req, map);
  ASSERT_TRUE(r2.ok());
  EXPECT_EQ(r2->status, PlanStatus::kStop);
  EXPECT_FALSE(r2->optimized.attempted);
}

TEST(TrajectoryPlanner, StopsWhenNoInitialSplineCanBeBuilt) {
  const mapping::VoxelMap map = testing::make_corridor_with_pillar();
  const TrajectoryPlanner planner = make_planner(deterministic_config());
  // Goal 1 cm away: below min_path_length_m. At rest: a single hold segment.
  const auto r = planner.plan(corridor_request({{1.5, 0, 1.5}, {1.51, 0, 1.5}}), map);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->status, PlanStatus::kStop);
  EXPECT_NE(r->reason.find("no initial spline"), std::string::npos) << r->reason;
  ASSERT_EQ(r->trajectory.segments.size(), 1u);
  EXPECT_EQ(r->trajectory.sample_at(1.0).position, Vector3d(1.5, 0, 1.5));
}

TEST(TrajectoryPlanner, RetimesInfeasibleResultsAndSaysSo) {
  const mapping::VoxelMap map = testing::make_corridor_with_pillar();
  // A heavy min-time term without feasibility costs drives the optimiser past the limits.
  TrajectoryPlannerConfig c = deterministic_config();
  c.optimizer.feasibility_weight = 0.0;
  c.optimizer.min_time_weight = 200.0;
  const auto r = make_planner(c).plan(corridor_request(kBrushingPath), map);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->status, PlanStatus::kOptimized) << r->reason;
  EXPECT_GT(r->optimized.time_scale, 1.05);
  EXPECT_NE(r->reason.find("re-timed"), std::string::npos) << r->reason;
  EXPECT_TRUE(r->optimized.feasibility.feasible);
  const Sampled s = sample(r->trajectory, map);
  EXPECT_LE(s.max_v, 2.0 * 1.05);
  EXPECT_LE(s.max_a, 3.0 * 1.05);

  // A 180 deg turn on a 1 m hop: the yaw needs more time than the flight.
  PlanRequest turn = corridor_request({{1.5, 0, 1.5}, {2.5, 0, 1.5}});
  turn.goal_yaw_rad = 179 * kDeg;
  const auto t = make_planner(deterministic_config()).plan(turn, map);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->status, PlanStatus::kOptimized) << t->reason;
  EXPECT_GT(t->optimized.time_scale, 1.0);
  EXPECT_GE(t->trajectory.duration_s(), 1.5 * 179.0 / 90.0 - 1e-9);
  EXPECT_LE(sample(t->trajectory, map).max_yaw_rate, 90 * kDeg * 1.05);
  EXPECT_NEAR(t->trajectory.sample_at(t->trajectory.duration_s()).yaw_rad, 179 * kDeg, 2 * kDeg);
}

TEST(TrajectoryPlanner, TruncatesLongPaths) {
  const mapping::VoxelMap map = testing::make_corridor_with_pillar();
  const auto r = make_planner(deterministic_config())
                     .plan(corridor_request({{0.5, 1.0, 1.5}, {9.5, 1.0, 1.5}}), map);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->status, PlanStatus::kOptimized) << r->reason;
  EXPECT_TRUE(r->truncated);
  EXPECT_DOUBLE_EQ(r->path_length_m, 7.0);
  EXPECT_LT((r->trajectory.sample_at(1e9).position - Vector3d(7.5, 1.0, 1.5)).norm(), 0.15);
}

TEST(TrajectoryPlanner, RandomSlalomsGiveSafeFeasibleTrajectories) {
  // Property test: two 0.5 m pillars at random places in the corridor, a detour path past
  // each (0.65 m from its face); whatever the planner returns must be valid, start at the
  // start, stay within the limits and clear of obstacles (sampled 4x finer than the check).
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> uy(-0.8, 0.8), ux(0.0, 1.0), ug(-1.0, 1.0);
  const TrajectoryPlanner planner = make_planner(deterministic_config());
  int optimised = 0;
  for (int trial = 0; trial < 8; ++trial) {
    const double x1 = 3.0 + ux(rng), x2 = 6.0 + ux(rng), y1 = uy(rng), y2 = uy(rng);
    const mapping::VoxelMap map =
        testing::make_box_map(Vector3d(-0.5, -2.5, -0.5), Vector3d(10.5, 2.5, 3.5),
                              {{{-0.5, -2.5, -0.5}, {10.5, -2.0, 3.5}},
                               {{-0.5, 2.0, -0.5}, {10.5, 2.5, 3.5}},
                               {{-0.5, -2.5, -0.5}, {10.5, 2.5, 0.0}},
                               {{-0.5, -2.5, 3.0}, {10.5, 2.5, 3.5}},
                               {{x1 - 0.25, y1 - 0.25, 0.0}, {x1 + 0.25, y1 + 0.25, 3.0}},
                               {{x2 - 0.25, y2 - 0.25, 0.0}, {x2 + 0.25, y2 + 0.25, 3.0}}});
    auto pass = [](double y) { return y + (y > 0.0 ? -0.9 : 0.9); };
    PlanRequest req = corridor_request(
        {{1.0, 0.0, 1.5}, {x1, pass(y1), 1.5}, {x2, pass(y2), 1.5}, {8.5, ug(rng), 1.5}});
    req.start.velocity = Vector3d(0.5 * ux(rng), 0.2 * ug(rng), 0.0);
    req.goal_yaw_rad = 3.0 * ug(rng);
    const auto r = planner.plan(req, map);
    ASSERT_TRUE(r.ok()) << r.error().message;
    ASSERT_TRUE(r->trajectory.validate().ok());
    EXPECT_NE(r->status, PlanStatus::kStop) << trial << ": " << r->reason;
    optimised += r->status == PlanStatus::kOptimized;
    EXPECT_NEAR((r->trajectory.sample_at(0.0).position - req.start.position).norm(), 0.0, 1e-9);
    EXPECT_NEAR((r->trajectory.sample_at(0.0).velocity - req.start.velocity).norm(), 0.0, 1e-9);
    const Sampled s = sample(r->trajectory, map);
    EXPECT_LE(s.max_v, 2.0 * 1.05) << trial;
    EXPECT_LE(s.max_a, 3.0 * 1.05) << trial;
    EXPECT_LE(s.max_yaw_rate, 90 * kDeg * 1.05) << trial;
    EXPECT_GE(s.min_esdf, 0.3 - 0.01) << trial;  // between two 0.02 s check samples
  }
  EXPECT_GE(optimised, 6);
}

TEST(TrajectoryPlanner, ATinyWallClockCapStillGivesAValidTrajectory) {
  const mapping::VoxelMap map = testing::make_corridor_with_pillar();
  TrajectoryPlannerConfig c;
  c.optimizer.max_solve_time_s = 1e-7;
  c.yaw.max_solve_time_s = 1e-7;
  PlanRequest req = corridor_request(kBrushingPath);
  req.start.velocity = Vector3d(0.6, 0.0, 0.0);
  const auto r = make_planner(c).plan(req, map);
  ASSERT_TRUE(r.ok());
  ASSERT_TRUE(r->trajectory.validate().ok());
  EXPECT_NEAR((r->trajectory.sample_at(0.0).position - req.start.position).norm(), 0.0, 1e-9);
  EXPECT_NEAR((r->trajectory.sample_at(0.0).velocity - req.start.velocity).norm(), 0.0, 1e-9);
}

TEST(TrajectoryPlanner, RejectsNonFiniteStartOrGoal) {
  const mapping::VoxelMap map = testing::make_corridor_with_pillar();
  const TrajectoryPlanner planner = make_planner(deterministic_config());
  const double nan = std::numeric_limits<double>::quiet_NaN();
  PlanRequest req = corridor_request(kBrushingPath);
  req.start.position.x() = nan;
  auto r = planner.plan(req, map);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "plan: start state is not finite");
  req = corridor_request(kBrushingPath);
  req.path.back().z() = nan;
  r = planner.plan(req, map);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "plan: goal is not finite");
  req = corridor_request(kBrushingPath);
  req.goal_yaw_rad = std::numeric_limits<double>::infinity();
  r = planner.plan(req, map);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "plan: goal yaw is not finite");
  req = corridor_request(kBrushingPath);
  req.path[1].y() = nan;
  r = planner.plan(req, map);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "plan: path waypoint 1 is not finite");
  req.path.clear();
  EXPECT_FALSE(planner.plan(req, map).ok());
}

TEST(TrajectoryPlannerConfig, RealVehicleConfigLoadsAndIsRespected) {
  const auto c = common::load_config_file<TrajectoryPlannerConfig>(
      std::string(SAGE_SOURCE_DIR) + "/components/trajectory/config/real_vehicle.yaml");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->limits.max_velocity_m_s, 1.0);
  EXPECT_EQ(c->limits.max_acceleration_m_s2, 1.0);
  EXPECT_EQ(c->limits.max_yaw_rate_deg_s, 60.0);
  EXPECT_EQ(c->optimizer.smoothness_weight, 20.0);  // the rest keeps the defaults
  TrajectoryPlannerConfig real = c.value();
  real.optimizer.max_solve_time_s.reset();
  real.yaw.max_solve_time_s.reset();
  const mapping::VoxelMap map = testing::make_corridor_with_pillar();
  PlanRequest req = corridor_request(kBrushingPath);
  req.goal_yaw_rad = 120 * kDeg;
  const auto r = make_planner(real).plan(req, map);
  ASSERT_TRUE(r.ok());
  EXPECT_NE(r->status, PlanStatus::kStop) << r->reason;
  const Sampled s = sample(r->trajectory, map);
  EXPECT_LE(s.max_v, 1.0 * 1.05);
  EXPECT_LE(s.max_a, 1.0 * 1.05);
  EXPECT_LE(s.max_yaw_rate, 60 * kDeg * 1.05);

  // Bad values are rejected by path.
  const auto bad = common::load_config_from_string<TrajectoryPlannerConfig>(
      "limits:\n  max_velocity_m_s: -1\noptimizer:\n  clearance_weigth: 3\n");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("limits.max_velocity_m_s"), std::string::npos);
  EXPECT_NE(bad.error().message.find("optimizer.clearance_weigth"), std::string::npos);
  EXPECT_FALSE(TrajectoryPlanner::create([] {
                 TrajectoryPlannerConfig x;
                 x.collision.step_s = 0.0;
                 return x;
               }())
                   .ok());
}

}  // namespace
}  // namespace sage::trajectory
