#include "sim/vehicle/vehicle.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

#include <spdlog/fmt/fmt.h>

#include "components/common/config.h"
#include "components/common/log.h"
#include "sim/vehicle/flatness.h"

namespace sage::sim {

using common::Duration;
using common::Time;
using common::Vec3;

namespace {

// On-reference ("locked") tolerances: within them the state snaps onto the reference.
constexpr double kLockPosition_m = 1e-6;
constexpr double kLockVelocity_m_s = 1e-6;
constexpr double kLockYaw_rad = 1e-6;
// Slack on the limits for floating-point rounding.
constexpr double kLimitRelTol = 1e-9;
constexpr double kLimitAbsTol = 1e-12;
// Faster than this counts as moving (moving_time()).
constexpr double kMovingSpeed_m_s = 0.01;
constexpr double kDegToRad = common::kPi / 180.0;

double with_slack(double limit) { return limit * (1.0 + kLimitRelTol) + kLimitAbsTol; }

Vec3 clamp_norm(const Vec3& v, double max_norm) {
  const double n = v.norm();
  return n > max_norm ? Vec3(v * (max_norm / n)) : v;
}

}  // namespace

void declare_config(VehicleConfig& c, common::ConfigDeclarer& d) {
  d.name("VehicleConfig");
  d.field("max_velocity_m_s", c.max_velocity_m_s, "m/s").in_range(0.1, 20.0);
  d.field("max_acceleration_m_s2", c.max_acceleration_m_s2, "m/s^2").in_range(0.1, 20.0);
  d.field("max_yaw_rate_deg_s", c.max_yaw_rate_deg_s, "deg/s").in_range(1.0, 720.0);
  d.field("collision_radius_m", c.collision_radius_m, "m").in_range(0.01, 1.0);
  d.field("collision_response", c.collision_response).one_of({"stop", "continue"});
  d.field("integration_step_s", c.integration_step_s, "s").in_range(1e-4, 0.5);
  d.field("position_gain_1_s", c.position_gain_1_s, "1/s").in_range(0.1, 50.0);
  d.field("velocity_gain_1_s", c.velocity_gain_1_s, "1/s").in_range(0.4, 200.0);
  d.field("setpoint_horizon_s", c.setpoint_horizon_s, "s").in_range(0.01, 10.0);
  d.field("collision_step_m", c.collision_step_m, "m").in_range(1e-4, 0.1);
  d.check(c.velocity_gain_1_s >= 4.0 * c.position_gain_1_s,
          "velocity_gain_1_s must be >= 4 * position_gain_1_s (no overshoot)");
  d.check(c.velocity_gain_1_s * c.integration_step_s <= 0.5,
          "velocity_gain_1_s * integration_step_s must be <= 0.5 (stable integration)");
}

std::string to_string(const CollisionEvent& e) {
  std::string what = sim::to_string(e.hit.kind);
  if (e.hit.mesh_index >= 0) {
    what += fmt::format(" (instance {}, mesh {}, triangle {})", e.hit.instance_id, e.hit.mesh_index,
                        e.hit.triangle_index);
  } else if (e.hit.instance_id != 0) {
    what += fmt::format(" (instance {}, part {})", e.hit.instance_id, e.hit.part_index);
  } else {
    what += fmt::format(" (structure {})", e.hit.structure_index);
  }
  return fmt::format("collision at {} s, [{:.3f}, {:.3f}, {:.3f}], {:.2f} m/s, {}",
                     common::to_string(e.stamp), e.position.x(), e.position.y(), e.position.z(),
                     e.velocity.norm(), what);
}

// ---------------------------------------------------------------- construction, commands

VehicleModel::VehicleModel(const VehicleConfig& config, const Scene& scene)
    : config_(config),
      collider_(scene),
      max_yaw_rate_rad_s_(config.max_yaw_rate_deg_s * kDegToRad),
      stop_on_collision_(config.collision_response == "stop") {
  assert(common::validate(config).ok() && "VehicleModel: invalid VehicleConfig");
  // At rest at the origin, not checked for collision: reset() places the vehicle.
  command_ = hover_command(state_.position, state_.yaw_rad);
}

common::Result<VehicleModel> VehicleModel::create(const VehicleConfig& config, const Scene& scene) {
  if (common::Status s = common::validate(config); !s.ok()) {
    return common::Error{"vehicle: " + s.error().message};
  }
  return VehicleModel(config, scene);
}

void VehicleModel::reset(const VehicleState& state) {
  state_ = state;
  state_.yaw_rad = common::wrap_angle(state.yaw_rad);
  state_.orientation = attitude_from_flat_outputs(state_.acceleration, state_.yaw_rad);
  state_.angular_velocity_body_rad_s = Vec3::Zero();
  command_ = hover_command(state_.position, state_.yaw_rad);
  previous_.reset();
  on_reference_ = state_.velocity.isZero(0.0);
  in_collision_ = false;
  collisions_.clear();
  path_length_m_ = 0.0;
  elapsed_ = Duration::zero();
  moving_time_ = Duration::zero();
  if (auto hit = collider_.check_sphere(state_.position, config_.collision_radius_m)) {
    CollisionEvent e;
    e.stamp = state_.stamp;
    e.position = state_.position;
    e.velocity = state_.velocity;
    e.hit = *hit;
    record(e);
    in_collision_ = true;
  }
}

void VehicleModel::reset(Time t, const Vec3& position_m, double yaw_rad) {
  VehicleState s;
  s.stamp = t;
  s.position = position_m;
  s.yaw_rad = yaw_rad;
  reset(s);
}

VehicleModel::Command VehicleModel::hover_command(const Vec3& p, double yaw_rad) {
  Command c;
  c.kind = Command::Kind::kHover;
  c.hover_position = p;
  c.hover_yaw_rad = yaw_rad;
  return c;
}

void VehicleModel::start_command(Command c) {
  const bool current_waiting =
      command_.kind == Command::Kind::kTrajectory && now() < command_.trajectory.t0;
  // A command that has not started yet never ran; the one before it keeps running.
  if (!current_waiting) previous_ = std::move(command_);
  command_ = std::move(c);
  if (command_.kind == Command::Kind::kHover || command_.trajectory.t0 <= now()) {
    previous_.reset();
  }
}

common::Status VehicleModel::set_trajectory(const PolyTrajectory& trajectory) {
  if (common::Status s = trajectory.validate(); !s.ok()) {
    return common::Error{"trajectory " + std::to_string(trajectory.id) + ": " + s.error().message};
  }
  Command c;
  c.kind = Command::Kind::kTrajectory;
  c.trajectory = trajectory;
  start_command(std::move(c));
  return common::ok_status();
}

common::Status VehicleModel::set_setpoint(const Setpoint& sp) {
  if (!common::is_finite(sp.position) || !common::is_finite(sp.velocity) ||
      !common::is_finite(sp.acceleration) || !std::isfinite(sp.yaw_rad) ||
      !std::isfinite(sp.yaw_rate_rad_s)) {
    return common::Error{"setpoint: non-finite value"};
  }
  Command c;
  c.kind = Command::Kind::kTrajectory;
  c.from_setpoint = true;
  c.trajectory.t0 = sp.stamp;
  PolySegment seg;
  seg.duration_s = config_.setpoint_horizon_s;
  seg.cx = {sp.position.x(), sp.velocity.x(), 0.5 * sp.acceleration.x()};
  seg.cy = {sp.position.y(), sp.velocity.y(), 0.5 * sp.acceleration.y()};
  seg.cz = {sp.position.z(), sp.velocity.z(), 0.5 * sp.acceleration.z()};
  seg.cyaw = {sp.yaw_rad, sp.yaw_rate_rad_s};
  c.trajectory.segments.push_back(std::move(seg));
  start_command(std::move(c));
  return common::ok_status();
}

void VehicleModel::hold() {
  const double speed = state_.velocity.norm();
  const Vec3 stop =
      state_.position + state_.velocity * (speed / (2.0 * config_.max_acceleration_m_s2));
  start_command(hover_command(stop, state_.yaw_rad));
}

std::optional<uint32_t> VehicleModel::trajectory_id() const {
  if (command_.kind != Command::Kind::kTrajectory || command_.from_setpoint) return std::nullopt;
  return command_.trajectory.id;
}

// ---------------------------------------------------------------- reference

Setpoint VehicleModel::sample_command(const Command& c, Time t,
                                      const std::optional<Command>& before) {
  auto hover = [t](const Vec3& p, double yaw) {
    Setpoint s;
    s.stamp = t;
    s.position = p;
    s.yaw_rad = yaw;
    return s;
  };
  if (c.kind == Command::Kind::kHover) return hover(c.hover_position, c.hover_yaw_rad);
  const PolyTrajectory& traj = c.trajectory;
  if (t < traj.t0) {
    if (before) return sample_command(*before, t, std::nullopt);
    const Setpoint start = traj.sample_at(0.0);
    return hover(start.position, start.yaw_rad);
  }
  if (t > traj.end_time()) {
    const Setpoint end = traj.sample_at(traj.duration_s());
    return hover(end.position, end.yaw_rad);
  }
  Setpoint s = traj.sample(t);
  s.stamp = t;
  return s;
}

Setpoint VehicleModel::reference_at(Time t) const { return sample_command(command_, t, previous_); }

// ---------------------------------------------------------------- stepping

size_t VehicleModel::step(Duration dt) {
  assert(dt > Duration::zero() && "VehicleModel::step: dt must be > 0");
  if (dt <= Duration::zero()) return 0;
  const common::Quat q_before = state_.orientation;
  const int64_t total_ns = dt.nanoseconds();
  const int64_t h_max_ns = std::max<int64_t>(1, std::llround(config_.integration_step_s * 1e9));
  const int64_t n = (total_ns + h_max_ns - 1) / h_max_ns;
  const int64_t base_ns = total_ns / n, extra = total_ns % n;
  size_t events = 0;
  for (int64_t k = 0; k < n; ++k) events += sub_step(base_ns + (k < extra ? 1 : 0));
  elapsed_ += dt;

  common::Quat dq = q_before.conjugate() * state_.orientation;
  if (dq.w() < 0.0) dq.coeffs() = -dq.coeffs();
  const Eigen::AngleAxisd aa(dq);
  state_.angular_velocity_body_rad_s = aa.axis() * (aa.angle() / dt.seconds());
  return events;
}

size_t VehicleModel::sub_step(int64_t h_ns) {
  const double h = static_cast<double>(h_ns) * 1e-9;
  const Time t1 = state_.stamp + Duration::from_nanoseconds(h_ns);
  const Setpoint r0 = reference_at(state_.stamp);
  const Setpoint r1 = reference_at(t1);
  const VehicleState before = state_;
  track_translation(r0, r1, h);
  track_yaw(r0, r1, h);
  state_.stamp = t1;
  const size_t events = check_collision(before, h);
  state_.orientation = attitude_from_flat_outputs(state_.acceleration, state_.yaw_rad);

  const double moved = (state_.position - before.position).norm();
  path_length_m_ += moved;
  if (moved > kMovingSpeed_m_s * h) moving_time_ += Duration::from_nanoseconds(h_ns);
  return events;
}

void VehicleModel::track_translation(const Setpoint& r0, const Setpoint& r1, double h) {
  const double v_max = config_.max_velocity_m_s;
  const double a_max = config_.max_acceleration_m_s2;
  const Vec3 p = state_.position, v = state_.velocity;
  auto feasible = [&](const Vec3& p_new, const Vec3& v_new, const Vec3& a_new) {
    return v_new.norm() <= with_slack(v_max) && a_new.norm() <= with_slack(a_max) &&
           (p_new - p).norm() <= with_slack(v_max * h) &&
           (v_new - v).norm() <= with_slack(a_max * h);
  };

  const Vec3 e = p - r0.position;
  const Vec3 e_v = v - r0.velocity;
  if (e.norm() <= kLockPosition_m && e_v.norm() <= kLockVelocity_m_s &&
      feasible(r1.position, r1.velocity, r1.acceleration)) {
    state_.position = r1.position;
    state_.velocity = r1.velocity;
    state_.acceleration = r1.acceleration;
    on_reference_ = true;
    return;
  }
  on_reference_ = false;

  // Velocity correction from the position error: linear near the reference, a braking
  // profile sqrt(2 a d) at a = a_max / 2 far from it (continuous at d = a / k^2).
  Vec3 v_corr = Vec3::Zero();
  if (const double d = e.norm(); d > 0.0) {
    const double k = config_.position_gain_1_s;
    const double a = 0.5 * a_max;
    const double linear = a / (k * k);
    const double mag = d <= linear ? k * d : std::sqrt(2.0 * a * (d - 0.5 * linear));
    v_corr = -e * (mag / d);
  }
  const double kv = config_.velocity_gain_1_s;
  const Vec3 dv_ref = r1.velocity - r0.velocity;

  // Unconstrained: the error (e, e_v) evolves linearly, independent of the reference.
  {
    const Vec3 v_new = v + dv_ref + kv * h * (r0.velocity + v_corr - v);
    const Vec3 e_v_new = v_new - r1.velocity;
    const Vec3 p_new = r1.position + e + 0.5 * h * (e_v + e_v_new);
    const Vec3 a_new = r1.acceleration + (e_v_new - e_v) / h;
    if (feasible(p_new, v_new, a_new)) {
      state_.position = p_new;
      state_.velocity = v_new;
      state_.acceleration = a_new;
      return;
    }
  }
  // Saturated: clamp the acceleration and the velocity, integrate physically.
  const Vec3 v_des = clamp_norm(r0.velocity + v_corr, v_max);
  const Vec3 a_cmd = clamp_norm(dv_ref / h + kv * (v_des - v), a_max);
  const Vec3 v_new = clamp_norm(v + a_cmd * h, v_max);
  state_.position = p + 0.5 * h * (v + v_new);
  state_.acceleration = (v_new - v) / h;
  state_.velocity = v_new;
}

void VehicleModel::track_yaw(const Setpoint& r0, const Setpoint& r1, double h) {
  // Yaw is a rate-limited integrator: the time-optimal law closes the whole error in one
  // sub-step when the rate limit allows, else turns at the limit the short way round.
  const double w_max = max_yaw_rate_rad_s_;
  const double yaw = state_.yaw_rad;
  const double needed = common::wrap_angle(r1.yaw_rad - yaw) / h;
  if (std::abs(needed) <= with_slack(w_max)) {
    const bool locked = std::abs(common::wrap_angle(yaw - r0.yaw_rad)) <= kLockYaw_rad &&
                        std::abs(r1.yaw_rate_rad_s) <= with_slack(w_max);
    state_.yaw_rad = common::wrap_angle(r1.yaw_rad);
    state_.yaw_rate_rad_s = locked ? r1.yaw_rate_rad_s : std::clamp(needed, -w_max, w_max);
    return;
  }
  const double rate = std::clamp(needed, -w_max, w_max);
  state_.yaw_rad = common::wrap_angle(yaw + rate * h);
  state_.yaw_rate_rad_s = rate;
}

// ---------------------------------------------------------------- collisions

size_t VehicleModel::check_collision(const VehicleState& before, double h) {
  const double r = config_.collision_radius_m;
  const Vec3 a = before.position, b = state_.position;
  if (in_collision_) {
    // Started in contact (reset into an obstacle, or "continue"): a new event only after
    // the sphere has been free.
    if (!collider_.check_sphere(b, r)) in_collision_ = false;
    return 0;
  }
  const auto contact = collider_.sweep(a, b, r, config_.collision_step_m);
  if (!contact) return 0;
  const double f = contact->contact_fraction;
  CollisionEvent e;
  e.stamp = before.stamp + Duration::from_seconds(f * h);
  e.position = a + f * (b - a);
  e.velocity = before.velocity + f * (state_.velocity - before.velocity);
  e.hit = contact->hit;
  record(e);
  if (stop_on_collision_) {
    state_.position = a + contact->free_fraction * (b - a);
    state_.velocity = Vec3::Zero();
    state_.acceleration = Vec3::Zero();
    state_.yaw_rate_rad_s = 0.0;
    start_command(hover_command(state_.position, state_.yaw_rad));
    on_reference_ = true;
  } else {
    in_collision_ = true;
  }
  return 1;
}

void VehicleModel::record(const CollisionEvent& event) {
  collisions_.push_back(event);
  common::logger("sim.vehicle")->warn("{} (#{})", to_string(event), collisions_.size());
}

common::Odometry VehicleModel::odometry() const {
  common::Odometry o;
  o.stamp = state_.stamp;
  o.T_world_body.position = state_.position;
  o.T_world_body.orientation = state_.orientation;
  o.linear_velocity_body = state_.orientation.conjugate() * state_.velocity;
  o.angular_velocity_body = state_.angular_velocity_body_rad_s;
  return o;
}

}  // namespace sage::sim
