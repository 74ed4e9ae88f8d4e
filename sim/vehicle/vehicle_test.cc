#include "sim/vehicle/vehicle.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "components/common/config.h"

namespace sage::sim {
namespace {

using common::Duration;
using common::Time;
using common::Vec3;

constexpr double kDeg = common::kPi / 180.0;
const Duration kFrame = Duration::from_nanoseconds(33333333);  // 30 Hz pose

Scene wall_scene(double x = 3.0) {
  Scene s;
  s.structure.push_back(OrientedBox::FromMinMax({x, -5.0, 0.0}, {x + 0.1, 5.0, 3.0}));
  s.structure_kind.push_back(SurfaceKind::kWall);
  return s;
}

PolySegment segment(double duration_s, std::vector<double> cx, std::vector<double> cy = {0.0},
                    std::vector<double> cz = {1.0}, std::vector<double> cyaw = {0.0}) {
  PolySegment s;
  s.duration_s = duration_s;
  s.cx = std::move(cx);
  s.cy = std::move(cy);
  s.cz = std::move(cz);
  s.cyaw = std::move(cyaw);
  return s;
}

// Rest-to-rest minimum-jerk quintic x: 0 -> L in T: x = L (10 s^3 - 15 s^4 + 6 s^5), s = t/T.
std::vector<double> min_jerk(double x0, double length, double T) {
  return {x0,
          0.0,
          0.0,
          10.0 * length / std::pow(T, 3),
          -15.0 * length / std::pow(T, 4),
          6.0 * length / std::pow(T, 5)};
}

// Every step respects the limits, in the state and in finite differences.
struct LimitChecker {
  const VehicleConfig& c;
  double max_speed = 0.0, max_accel = 0.0;
  void check(const VehicleState& before, const VehicleState& after, Duration dt) {
    const double h = dt.seconds();
    const double slack = 1e-9;
    EXPECT_LE(after.velocity.norm(), c.max_velocity_m_s + slack);
    EXPECT_LE(after.acceleration.norm(), c.max_acceleration_m_s2 + slack);
    EXPECT_LE((after.position - before.position).norm() / h, c.max_velocity_m_s + slack);
    EXPECT_LE((after.velocity - before.velocity).norm() / h, c.max_acceleration_m_s2 + slack);
    EXPECT_LE(std::abs(after.yaw_rate_rad_s), c.max_yaw_rate_deg_s * kDeg + slack);
    EXPECT_LE(std::abs(common::wrap_angle(after.yaw_rad - before.yaw_rad)) / h,
              c.max_yaw_rate_deg_s * kDeg + slack);
    max_speed = std::max(max_speed, after.velocity.norm());
    max_accel = std::max(max_accel, after.acceleration.norm());
  }
};

TEST(VehicleConfig, DefaultsValidateAndLoad) {
  const VehicleConfig c;
  EXPECT_TRUE(common::validate(c).ok());
  EXPECT_EQ(c.max_velocity_m_s, 2.0);
  EXPECT_EQ(c.max_acceleration_m_s2, 3.0);
  EXPECT_EQ(c.max_yaw_rate_deg_s, 90.0);
  EXPECT_EQ(c.collision_radius_m, 0.15);
  EXPECT_NE(common::describe_config(c).find("max_velocity_m_s"), std::string::npos);

  auto loaded = common::load_config_from_string<VehicleConfig>(
      "vehicle: {max_velocity_m_s: 1.0, collision_response: continue}", "vehicle");
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  EXPECT_EQ(loaded->max_velocity_m_s, 1.0);
  EXPECT_EQ(loaded->collision_response, "continue");

  EXPECT_FALSE(common::load_config_from_string<VehicleConfig>("max_velocity: 1.0").ok());
  EXPECT_FALSE(common::load_config_from_string<VehicleConfig>("collision_response: bounce").ok());
  EXPECT_FALSE(common::load_config_from_string<VehicleConfig>("max_velocity_m_s: -1").ok());
  VehicleConfig unstable;
  unstable.integration_step_s = 0.2;  // kv * h = 2
  EXPECT_FALSE(common::validate(unstable).ok());
  const auto bad = VehicleModel::create(unstable, Scene{});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("integration_step_s"), std::string::npos);
  EXPECT_TRUE(VehicleModel::create(VehicleConfig{}, Scene{}).ok());
}

TEST(VehicleModel, FollowsFeasibleStraightLineExactly) {
  const VehicleConfig config;
  VehicleModel v(config, Scene{});
  const Time t0 = Time::from_seconds(10.0);
  v.reset(t0, Vec3(0, 0, 1), 0.0);
  // 5 m in 5 s: peak 1.875 m/s, peak 1.155 m/s^2.
  PolyTrajectory traj;
  traj.t0 = t0;
  traj.id = 42;
  traj.segments = {segment(5.0, min_jerk(0.0, 5.0, 5.0), {0.0}, {1.0})};
  ASSERT_TRUE(v.set_trajectory(traj).ok());
  EXPECT_EQ(v.trajectory_id(), 42u);
  LimitChecker limits{config};
  bool pitched_forward = false;
  while (v.now() < t0 + Duration::from_seconds(6.0)) {
    const VehicleState before = v.state();
    v.step(kFrame);
    limits.check(before, v.state(), kFrame);
    const Setpoint ref = traj.sample(v.now());
    EXPECT_NEAR((v.state().position - ref.position).norm(), 0.0, 1e-6);
    ASSERT_TRUE(v.on_reference());
    if (v.now() < traj.end_time()) {
      EXPECT_NEAR((v.state().velocity - ref.velocity).norm(), 0.0, 1e-6);
      // Accelerating toward +x pitches the nose down (body x below the horizon).
      if (ref.acceleration.x() > 0.5) {
        pitched_forward = true;
        EXPECT_LT((v.state().orientation * Vec3::UnitX()).z(), 0.0);
      }
    }
  }
  EXPECT_TRUE(pitched_forward);
  EXPECT_NEAR(limits.max_speed, 1.875, 1e-3);
  // Hovering at the end, level.
  EXPECT_NEAR((v.state().position - Vec3(5, 0, 1)).norm(), 0.0, 1e-9);
  EXPECT_TRUE(v.state().orientation.toRotationMatrix().isIdentity(1e-9));
  EXPECT_NEAR(v.path_length_m(), 5.0, 1e-9);
  EXPECT_EQ(v.collision_count(), 0u);
  EXPECT_GT(v.moving_time().seconds(), 4.5);
  EXPECT_LE(v.moving_time().seconds(), 5.05);
  EXPECT_NEAR(v.elapsed().seconds(), 6.0, 0.04);
  // Odometry: body-frame velocity of a level vehicle at yaw 0 equals the world one.
  const common::Odometry odom = v.odometry();
  EXPECT_EQ(odom.stamp, v.now());
  EXPECT_EQ(odom.T_world_body.position, v.state().position);
}

TEST(VehicleModel, InfeasibleJumpIsApproachedWithinLimits) {
  const VehicleConfig config;
  VehicleModel v(config, Scene{});
  v.reset(Time(), Vec3(0, 0, 1), 0.0);
  Setpoint target;
  target.stamp = v.now();
  target.position = Vec3(10, 0, 1);
  ASSERT_TRUE(v.set_setpoint(target).ok());
  LimitChecker limits{config};
  double max_x = 0.0;
  for (int i = 0; i < 30 * 15; ++i) {
    const VehicleState before = v.state();
    v.step(kFrame);
    limits.check(before, v.state(), kFrame);
    max_x = std::max(max_x, v.state().position.x());
  }
  EXPECT_NEAR(limits.max_speed, 2.0, 1e-9);  // cruises at the limit
  EXPECT_NEAR(limits.max_accel, 3.0, 1e-9);  // accelerates at the limit
  EXPECT_LT(max_x, 10.01);                   // no significant overshoot
  EXPECT_NEAR((v.state().position - target.position).norm(), 0.0, 1e-6);
  EXPECT_TRUE(v.on_reference());
  // Time-optimal would be 10/2 + 2/3 = 5.67 s; the path is straight.
  EXPECT_NEAR(v.path_length_m(), 10.0, 0.02);
}

TEST(VehicleModel, DiagonalJumpRespectsVectorLimits) {
  const VehicleConfig config;
  VehicleModel v(config, Scene{});
  v.reset(Time(), Vec3(0, 0, 1), 0.0);
  Setpoint target;
  target.position = Vec3(4, -3, 2);
  target.yaw_rad = 2.0;
  ASSERT_TRUE(v.set_setpoint(target).ok());
  LimitChecker limits{config};
  for (int i = 0; i < 30 * 10; ++i) {
    const VehicleState before = v.state();
    v.step(kFrame);
    limits.check(before, v.state(), kFrame);
  }
  EXPECT_NEAR((v.state().position - target.position).norm(), 0.0, 1e-6);
  EXPECT_NEAR(v.state().yaw_rad, 2.0, 1e-6);
}

TEST(VehicleModel, YawTurnsTheShortWayWithinRateLimit) {
  const VehicleConfig config;
  VehicleModel v(config, Scene{});
  v.reset(Time(), Vec3(0, 0, 1), 170.0 * kDeg);
  Setpoint sp;
  sp.stamp = v.now();
  sp.position = Vec3(0, 0, 1);
  sp.yaw_rad = -170.0 * kDeg;
  ASSERT_TRUE(v.set_setpoint(sp).ok());
  LimitChecker limits{config};
  double turned = 0.0;
  for (int i = 0; i < 60; ++i) {
    const VehicleState before = v.state();
    v.step(kFrame);
    limits.check(before, v.state(), kFrame);
    const double d = common::wrap_angle(v.state().yaw_rad - before.yaw_rad);
    EXPECT_GE(d, -1e-12);  // counter-clockwise through 180 deg
    turned += d;
  }
  EXPECT_NEAR(turned, 20.0 * kDeg, 1e-6);
  EXPECT_NEAR(v.state().yaw_rad, -170.0 * kDeg, 1e-6);
  EXPECT_GT(v.state().yaw_rad, -common::kPi);
  EXPECT_LE(v.state().yaw_rad, common::kPi);
  // Time-optimal: the first 0.2 s are at the rate limit, 90 deg/s * 6 frames = 18 deg.
  VehicleModel w(config, Scene{});
  w.reset(Time(), Vec3(0, 0, 1), 170.0 * kDeg);
  ASSERT_TRUE(w.set_setpoint(sp).ok());
  for (int i = 0; i < 6; ++i) w.step(kFrame);
  EXPECT_NEAR(common::wrap_angle(w.state().yaw_rad - 170.0 * kDeg),
              90.0 * kDeg * (kFrame * 6).seconds(), 1e-9);
}

TEST(VehicleModel, FastYawTrajectoryIsRateLimited) {
  const VehicleConfig config;
  VehicleModel v(config, Scene{});
  v.reset(Time(), Vec3(0, 0, 1), 0.0);
  PolyTrajectory spin;
  spin.segments = {segment(2.0, {0.0}, {0.0}, {1.0}, {0.0, common::kPi})};  // 180 deg/s
  ASSERT_TRUE(v.set_trajectory(spin).ok());
  LimitChecker limits{config};
  for (int i = 0; i < 30; ++i) {
    const VehicleState before = v.state();
    v.step(kFrame);
    limits.check(before, v.state(), kFrame);
  }
  EXPECT_NEAR(std::abs(v.state().yaw_rate_rad_s), 90.0 * kDeg, 1e-9);
}

TEST(VehicleModel, CollidesWithWallAtTheExpectedTimeAndStops) {
  const VehicleConfig config;  // stop on collision
  VehicleModel v(config, wall_scene(3.0));
  VehicleState start;
  start.position = Vec3(0, 0, 1);
  start.velocity = Vec3(1, 0, 0);
  v.reset(start);
  PolyTrajectory traj;
  traj.id = 5;
  traj.segments = {segment(10.0, {0.0, 1.0})};  // x = t, 1 m/s
  ASSERT_TRUE(v.set_trajectory(traj).ok());
  size_t events = 0;
  while (events == 0 && v.now() < Time::from_seconds(5.0)) events += v.step(kFrame);
  ASSERT_EQ(events, 1u);
  ASSERT_EQ(v.collision_count(), 1u);
  const CollisionEvent& e = v.collisions()[0];
  // Contact when the sphere (r = 0.15) reaches the face at x = 3: centre x = 2.85.
  EXPECT_NEAR(e.stamp.seconds(), 2.85, 1e-5);
  EXPECT_NEAR(e.position.x(), 2.85, 1e-5);
  EXPECT_NEAR(e.velocity.x(), 1.0, 1e-9);
  EXPECT_EQ(e.hit.kind, SurfaceKind::kWall);
  EXPECT_EQ(e.hit.structure_index, 0);
  EXPECT_EQ(e.hit.instance_id, 0);
  EXPECT_NE(to_string(e).find("wall"), std::string::npos);
  // Stopped at the last free position, command dropped.
  const Vec3 stop = v.state().position;
  EXPECT_LE(stop.x(), 2.85);
  EXPECT_GT(stop.x(), 2.85 - 2e-6);
  EXPECT_EQ(v.state().velocity, Vec3::Zero());
  EXPECT_FALSE(v.trajectory_id());
  EXPECT_FALSE(v.in_collision());
  for (int i = 0; i < 30; ++i) EXPECT_EQ(v.step(kFrame), 0u);
  EXPECT_EQ(v.state().position, stop);
  EXPECT_EQ(v.collision_count(), 1u);
  EXPECT_NEAR(v.path_length_m(), 2.85, 1e-5);
}

TEST(VehicleModel, SweptTestCatchesTunnellingStep) {
  // One 0.5 s sub-step of 1 m whose endpoints are both free of the 0.1 m wall.
  VehicleConfig config;
  config.integration_step_s = 0.5;
  config.position_gain_1_s = 0.25;
  config.velocity_gain_1_s = 1.0;
  ASSERT_TRUE(common::validate(config).ok());
  VehicleModel v(config, wall_scene(3.0));
  VehicleState start;
  start.position = Vec3(2.5, 0, 1);
  start.velocity = Vec3(2, 0, 0);
  v.reset(start);
  PolyTrajectory traj;
  traj.segments = {segment(10.0, {2.5, 2.0})};
  ASSERT_TRUE(v.set_trajectory(traj).ok());
  ASSERT_FALSE(v.collider().check_sphere(Vec3(3.5, 0, 1), 0.15));
  EXPECT_EQ(v.step(Duration::from_milliseconds(500)), 1u);
  ASSERT_EQ(v.collision_count(), 1u);
  EXPECT_NEAR(v.collisions()[0].stamp.seconds(), 0.175, 1e-5);
  EXPECT_NEAR(v.state().position.x(), 2.85, 2e-6);
}

TEST(VehicleModel, ContinueModeCountsEveryEntry) {
  VehicleConfig config;
  config.collision_response = "continue";
  Scene scene = wall_scene(3.0);
  scene.structure.push_back(OrientedBox::FromMinMax({5.0, -5.0, 0.0}, {5.1, 5.0, 3.0}));
  scene.structure_kind.push_back(SurfaceKind::kWindow);
  VehicleModel v(config, scene);
  VehicleState start;
  start.position = Vec3(0, 0, 1);
  start.velocity = Vec3(1, 0, 0);
  v.reset(start);
  PolyTrajectory traj;
  traj.segments = {segment(7.0, {0.0, 1.0})};
  ASSERT_TRUE(v.set_trajectory(traj).ok());
  while (v.now() < Time::from_seconds(3.2)) v.step(kFrame);
  EXPECT_TRUE(v.in_collision());
  while (v.now() < Time::from_seconds(6.5)) v.step(kFrame);
  ASSERT_EQ(v.collision_count(), 2u);
  EXPECT_FALSE(v.in_collision());
  EXPECT_NEAR(v.collisions()[0].stamp.seconds(), 2.85, 1e-5);
  EXPECT_NEAR(v.collisions()[1].stamp.seconds(), 4.85, 1e-5);
  EXPECT_EQ(v.collisions()[1].hit.kind, SurfaceKind::kWindow);
  EXPECT_EQ(v.collisions()[1].hit.structure_index, 1);
  // The motion is unchanged: on the trajectory.
  EXPECT_NEAR(v.state().position.x(), v.now().seconds(), 1e-6);
}

TEST(VehicleModel, ObjectHitReportsInstanceAndResetInsideIsAnEvent) {
  Scene scene;
  SceneObject chair;
  chair.instance_id = 12;
  chair.category = "Chair";
  chair.parts.push_back(OrientedBox::FromMinMax({1.0, -0.3, 0.0}, {1.6, 0.3, 1.0}));
  chair.bounds = chair.parts[0];
  scene.objects.push_back(chair);
  VehicleModel v(VehicleConfig{}, scene);
  v.reset(Time(), Vec3(0, 0, 0.8), 0.0);
  Setpoint sp;
  sp.position = Vec3(3, 0, 0.8);
  ASSERT_TRUE(v.set_setpoint(sp).ok());
  for (int i = 0; i < 60; ++i) v.step(kFrame);
  ASSERT_EQ(v.collision_count(), 1u);
  EXPECT_EQ(v.collisions()[0].hit.kind, SurfaceKind::kObject);
  EXPECT_EQ(v.collisions()[0].hit.instance_id, 12);
  EXPECT_NEAR(v.state().position.x(), 0.85, 2e-6);

  v.reset(Time(), Vec3(1.2, 0, 0.5), 0.0);  // inside the chair
  EXPECT_EQ(v.collision_count(), 1u);
  EXPECT_TRUE(v.in_collision());
  EXPECT_EQ(v.collisions()[0].stamp, Time());
  // Leaving the obstacle is allowed and is not a new event.
  sp.position = Vec3(1.2, 0, 1.5);
  ASSERT_TRUE(v.set_setpoint(sp).ok());
  for (int i = 0; i < 90; ++i) v.step(kFrame);
  EXPECT_FALSE(v.in_collision());
  EXPECT_EQ(v.collision_count(), 1u);
}

TEST(VehicleModel, ReplacingTrajectoryMidFlightDoesNotJump) {
  const VehicleConfig config;
  VehicleModel v(config, Scene{});
  v.reset(Time(), Vec3(0, 0, 1), 0.0);
  PolyTrajectory a;
  a.id = 1;
  a.segments = {segment(6.0, min_jerk(0.0, 6.0, 6.0))};
  ASSERT_TRUE(v.set_trajectory(a).ok());
  LimitChecker limits{config};
  while (v.now() < Time::from_seconds(2.0)) v.step(kFrame);
  // B starts 1 m to the side of where the vehicle is: the vehicle converges, no jump.
  PolyTrajectory b;
  b.id = 2;
  b.t0 = v.now();
  const Vec3 p = v.state().position;
  b.segments = {segment(10.0, {p.x(), 0.5}, {1.0}, {1.0})};
  ASSERT_TRUE(v.set_trajectory(b).ok());
  EXPECT_EQ(v.trajectory_id(), 2u);
  for (int i = 0; i < 30 * 5; ++i) {
    const VehicleState before = v.state();
    v.step(kFrame);
    limits.check(before, v.state(), kFrame);
    if (i == 0) {
      EXPECT_FALSE(v.on_reference());
    }
  }
  EXPECT_NEAR((v.state().position - b.sample(v.now()).position).norm(), 0.0, 1e-6);
}

TEST(VehicleModel, FutureTrajectoryIsSplicedAtItsStart) {
  // FALCON replans from the state 0.1 s ahead; the old trajectory runs until then.
  VehicleModel v(VehicleConfig{}, Scene{});
  v.reset(Time(), Vec3(0, 0, 1), 0.0);
  PolyTrajectory a;
  a.segments = {segment(6.0, min_jerk(0.0, 6.0, 6.0))};
  ASSERT_TRUE(v.set_trajectory(a).ok());
  while (v.now() < Time::from_seconds(2.0)) v.step(kFrame);
  // B continues A's motion from t_s = now + 0.1 s with A's position and velocity there
  // (constant velocity in x), climbing slowly in z.
  const Time ts = v.now() + Duration::from_milliseconds(100);
  const Setpoint s = a.sample(ts);
  PolyTrajectory b;
  b.id = 9;
  b.t0 = ts;
  b.segments = {segment(3.0, {s.position.x(), s.velocity.x()}, {0.0}, {1.0, 0.0, 0.05})};
  ASSERT_TRUE(v.set_trajectory(b).ok());
  for (int i = 0; i < 60; ++i) {
    v.step(kFrame);
    ASSERT_TRUE(v.on_reference()) << "step " << i;
    const PolyTrajectory& active = v.now() < ts ? a : b;
    EXPECT_NEAR((v.state().position - active.sample(v.now()).position).norm(), 0.0, 1e-9);
  }
  EXPECT_GT(v.state().position.z(), 1.0);
}

TEST(VehicleModel, TrajectoryEndingInMotionBrakesAndHoversAtEnd) {
  const VehicleConfig config;
  VehicleModel v(config, Scene{});
  VehicleState start;
  start.position = Vec3(0, 0, 1);
  start.velocity = Vec3(1, 0, 0);
  v.reset(start);
  PolyTrajectory traj;
  traj.segments = {segment(1.0, {0.0, 1.0})};
  ASSERT_TRUE(v.set_trajectory(traj).ok());
  LimitChecker limits{config};
  double max_x = 0.0;
  for (int i = 0; i < 30 * 8; ++i) {
    const VehicleState before = v.state();
    v.step(kFrame);
    limits.check(before, v.state(), kFrame);
    max_x = std::max(max_x, v.state().position.x());
  }
  EXPECT_GT(max_x, 1.0);  // it cannot stop instantly
  EXPECT_LT(max_x, 1.4);  // v^2 / (2 a_max / 2) = 0.33 m at most, plus lag
  EXPECT_NEAR((v.state().position - Vec3(1, 0, 1)).norm(), 0.0, 1e-6);
}

TEST(VehicleModel, HoldBrakesToTheStoppingPoint) {
  const VehicleConfig config;
  VehicleModel v(config, Scene{});
  VehicleState start;
  start.position = Vec3(0, 0, 1);
  start.velocity = Vec3(2, 0, 0);
  v.reset(start);
  PolyTrajectory traj;
  traj.segments = {segment(10.0, {0.0, 2.0})};
  ASSERT_TRUE(v.set_trajectory(traj).ok());
  v.step(kFrame);
  const Vec3 p = v.state().position;
  v.hold();
  EXPECT_FALSE(v.trajectory_id());
  const Vec3 expected = p + Vec3(4.0 / 6.0, 0, 0);  // v^2 / (2 a_max)
  EXPECT_NEAR((v.reference_at(v.now()).position - expected).norm(), 0.0, 1e-12);
  LimitChecker limits{config};
  double max_x = 0.0;
  for (int i = 0; i < 30 * 6; ++i) {
    const VehicleState before = v.state();
    v.step(kFrame);
    limits.check(before, v.state(), kFrame);
    max_x = std::max(max_x, v.state().position.x());
  }
  EXPECT_LT(max_x, expected.x() + 0.02);
  EXPECT_NEAR((v.state().position - expected).norm(), 0.0, 1e-6);
}

TEST(VehicleModel, SetpointExtrapolatesThenHovers) {
  VehicleModel v(VehicleConfig{}, Scene{});
  v.reset(Time(), Vec3(0, 0, 1), 0.0);
  Setpoint sp;
  sp.stamp = Time::from_seconds(0.0);
  sp.position = Vec3(0, 0, 1);
  sp.velocity = Vec3(1, 0, 0);
  sp.yaw_rate_rad_s = 0.2;
  ASSERT_TRUE(v.set_setpoint(sp).ok());
  EXPECT_FALSE(v.trajectory_id());
  const Setpoint mid = v.reference_at(Time::from_seconds(0.25));
  EXPECT_NEAR(mid.position.x(), 0.25, 1e-12);
  EXPECT_NEAR(mid.velocity.x(), 1.0, 1e-12);
  EXPECT_NEAR(mid.yaw_rad, 0.05, 1e-12);
  const Setpoint after = v.reference_at(Time::from_seconds(2.0));
  EXPECT_NEAR(after.position.x(), 0.5, 1e-12);  // setpoint_horizon_s = 0.5
  EXPECT_EQ(after.velocity, Vec3::Zero());
  sp.position.x() = std::nan("");
  EXPECT_FALSE(v.set_setpoint(sp).ok());
}

TEST(VehicleModel, InvalidTrajectoryIsRejectedAndTheCommandKept) {
  VehicleModel v(VehicleConfig{}, Scene{});
  v.reset(Time(), Vec3(0, 0, 1), 0.0);
  PolyTrajectory good;
  good.id = 1;
  good.segments = {segment(2.0, {0.0})};
  ASSERT_TRUE(v.set_trajectory(good).ok());
  PolyTrajectory bad = good;
  bad.id = 2;
  bad.segments[0].duration_s = -1.0;
  const common::Status s = v.set_trajectory(bad);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("trajectory 2"), std::string::npos);
  EXPECT_EQ(v.trajectory_id(), 1u);
}

// A scripted flight with every kind of command and collisions.
std::vector<VehicleState> scripted_flight() {
  VehicleModel v(VehicleConfig{}, wall_scene(3.0));
  v.reset(Time::from_seconds(1.0), Vec3(0, 0.5, 1), 0.3);
  PolyTrajectory traj;
  traj.t0 = Time::from_seconds(1.0);
  traj.segments = {segment(2.0, min_jerk(0.0, 2.0, 2.0), {0.5, 0.1}, {1.0}, {0.3, 0.4}),
                   segment(3.0, {2.0, 0.5}, {0.7}, {1.0, 0.0, -0.02})};
  std::vector<VehicleState> states;
  EXPECT_TRUE(v.set_trajectory(traj).ok());
  for (int i = 0; i < 200; ++i) {
    if (i == 50) v.hold();
    if (i == 80) {
      Setpoint sp;
      sp.stamp = v.now();
      sp.position = Vec3(5, -1, 1.5);
      sp.yaw_rad = -3.0;
      EXPECT_TRUE(v.set_setpoint(sp).ok());
    }
    v.step(Duration::from_nanoseconds(33333333 + (i % 3)));
    states.push_back(v.state());
  }
  EXPECT_GE(v.collision_count(), 1u);
  return states;
}

TEST(VehicleModel, DeterministicBitIdenticalStates) {
  const std::vector<VehicleState> a = scripted_flight();
  const std::vector<VehicleState> b = scripted_flight();
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].stamp, b[i].stamp);
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(a[i].position[k], b[i].position[k]) << i;
      ASSERT_EQ(a[i].velocity[k], b[i].velocity[k]) << i;
      ASSERT_EQ(a[i].acceleration[k], b[i].acceleration[k]) << i;
    }
    ASSERT_EQ(a[i].yaw_rad, b[i].yaw_rad);
    ASSERT_EQ(a[i].yaw_rate_rad_s, b[i].yaw_rate_rad_s);
    ASSERT_EQ(a[i].orientation.coeffs(), b[i].orientation.coeffs());
  }
}

TEST(VehicleModel, StepSplitsIntoExactSubSteps) {
  VehicleModel v(VehicleConfig{}, Scene{});
  v.reset(Time::from_nanoseconds(7), Vec3(0, 0, 1), 0.0);
  v.step(Duration::from_nanoseconds(33333333));
  EXPECT_EQ(v.now(), Time::from_nanoseconds(33333340));
  EXPECT_EQ(v.elapsed(), Duration::from_nanoseconds(33333333));
  EXPECT_EQ(v.step(Duration::from_seconds(1.0)), 0u);
  EXPECT_EQ(v.now(), Time::from_nanoseconds(1033333340));
}

}  // namespace
}  // namespace sage::sim
