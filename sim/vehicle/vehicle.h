// The simulator's vehicle model: a point-mass multirotor that tracks a commanded
// reference (polynomial trajectory, setpoint or hold) within velocity, acceleration and
// yaw-rate limits, with attitude from differential flatness, collision events against the
// scene, and path accounting for the evaluator. Core library: no middleware, no clocks
// (time advances only through step(dt)), deterministic (same inputs, bit-identical states).
//
//   VehicleModel vehicle(config, scene);
//   vehicle.reset(start_time, start.position, start.yaw);
//   if (Status s = vehicle.set_trajectory(traj); !s.ok()) ...;  // rejected, old command kept
//   vehicle.step(Duration::from_milliseconds(33));
//   Odometry odom = vehicle.odometry();
//
// Tracking (EPEE: odometry = commanded position when feasible). Each step is split into
// equal sub-steps of at most integration_step_s. Per sub-step t -> t + h, with the
// reference r sampled at t and t + h:
//  * If the state is on the reference (|p - r.p| <= 1e-6 m and |v - r.v| <= 1e-6 m/s)
//    and the reference is feasible over the sub-step (|v|, |dp/h| <= max_velocity, |a|,
//    |dv/h| <= max_acceleration), the state becomes the reference at t + h exactly.
//  * Otherwise a critically damped tracking law pulls the error e = p - r.p to zero:
//    velocity correction -sqrt_controller(e) (linear gain position_gain_1_s near the
//    reference, sqrt(2 a e) braking profile with a = max_acceleration / 2 far from it),
//    velocity loop velocity_gain_1_s with the reference's velocity increment as feed
//    forward. Its result is used as is when it respects the limits (then the error decays
//    linearly and exactly, independent of the reference); else the commanded acceleration
//    is clamped to max_acceleration, the velocity to max_velocity, and the position is
//    integrated with the trapezoid rule. Either way |v| <= max_velocity and
//    |(v' - v) / h| <= max_acceleration at every sub-step; the state never jumps.
//  * Yaw (a rate-limited integrator, no yaw-acceleration limit): time-optimal. If the
//    reference yaw at t + h is reachable within max_yaw_rate, the yaw becomes it exactly
//    (yaw rate = the reference's when on it, else the rate used); otherwise the vehicle
//    turns at max_yaw_rate the short way round (wrapped error; +170 -> -170 deg is +20).
//
// Commands (each replaces the previous one; the state is never reset by a command):
//  * set_trajectory: if t0 is in the future, the previous command keeps running until
//    t0 (a splice, as when FALCON replans from its state 0.05-0.2 s ahead); before t0
//    without a previous command, and after the end, the vehicle hovers at the
//    trajectory's start / end (position and yaw, zero velocity).
//  * set_setpoint: a one-segment trajectory from the setpoint (constant acceleration and
//    yaw rate) lasting setpoint_horizon_s, then hover at its end.
//  * hold: hover at the point where braking at max_acceleration from the current velocity
//    stops.
//
// Collisions: after every sub-step the sphere of collision_radius_m is swept along the
// sub-step's segment (SceneCollider::sweep: exact distances, no tunnelling through thin
// walls). Entering contact is an EVENT: recorded (collisions()), counted, logged as a
// warning and returned by step(). collision_response:
//  * "stop" (default): the vehicle is put at the last collision-free point of the segment
//    (within 1e-6 m of the contact), velocity, acceleration and yaw rate zeroed, the
//    command dropped; it hovers there until the next command.
//  * "continue": the event is recorded and the motion is unchanged (ghost mode); the next
//    event is counted only after the sphere has been free again.
// A vehicle reset into an obstacle records an event at the reset time; while it stays in
// contact it moves freely (no new event) until it is free.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "components/common/config_fwd.h"
#include "components/common/geometry.h"
#include "components/common/odometry.h"
#include "components/common/result.h"
#include "components/common/time.h"
#include "components/trajectory/poly_trajectory.h"
#include "sim/scene/scene.h"
#include "sim/vehicle/scene_collider.h"

namespace sage::sim {

// The trajectory types are the product's (components/trajectory); the simulator follows them.
using trajectory::evaluate_polynomial;
using trajectory::PolySegment;
using trajectory::PolyTrajectory;
using trajectory::PolyTrajectoryLimits;
using trajectory::PolyValue;
using trajectory::Setpoint;

struct VehicleConfig {
  double max_velocity_m_s = 2.0;  // EPEE simulator limits (falcon-reference.md 8)
  double max_acceleration_m_s2 = 3.0;
  double max_yaw_rate_deg_s = 90.0;
  double collision_radius_m = 0.15;         // a 0.3 m drone
  std::string collision_response = "stop";  // "stop" | "continue" (see vehicle.h)
  double integration_step_s = 0.005;        // upper bound of the internal sub-step
  double position_gain_1_s = 2.5;           // position error -> velocity correction
  double velocity_gain_1_s = 10.0;          // velocity error -> acceleration (>= 4x position)
  double setpoint_horizon_s = 0.5;          // how long a setpoint's velocity is extrapolated
  double collision_step_m = 0.01;           // minimum advance of the swept collision test
};
void declare_config(VehicleConfig& c, common::ConfigDeclarer& d);

// The vehicle's state. World ENU, body FLU.
struct VehicleState {
  common::Time stamp;
  common::Vec3 position = common::Vec3::Zero();      // m
  common::Vec3 velocity = common::Vec3::Zero();      // m/s
  common::Vec3 acceleration = common::Vec3::Zero();  // m/s^2, without gravity
  double yaw_rad = 0.0;                              // wrapped to (-pi, pi]
  double yaw_rate_rad_s = 0.0;
  common::Quat orientation = common::Quat::Identity();  // R_world_from_body, by flatness
  common::Vec3 angular_velocity_body_rad_s = common::Vec3::Zero();  // over the last step
};

struct CollisionEvent {
  common::Time stamp;                            // time of first contact
  common::Vec3 position = common::Vec3::Zero();  // m, vehicle centre at first contact
  common::Vec3 velocity = common::Vec3::Zero();  // m/s, just before the contact
  CollisionHit hit;                              // what was touched
};
// "collision at 2.850000000 s, [2.850, 0.000, 1.000], 1.00 m/s, wall (structure 0)".
std::string to_string(const CollisionEvent& event);

class VehicleModel {
 public:
  // Asserts validate(config).ok(); use create() for configs from outside.
  VehicleModel(const VehicleConfig& config, const Scene& scene);
  static common::Result<VehicleModel> create(const VehicleConfig& config, const Scene& scene);

  // Puts the vehicle at `state` (orientation recomputed from acceleration and yaw,
  // yaw wrapped), hovering there. Clears the command, collision events and accounting.
  void reset(const VehicleState& state);
  void reset(common::Time t, const common::Vec3& position_m, double yaw_rad);

  // Rejects invalid trajectories (PolyTrajectory::validate) and non-finite setpoints;
  // the current command stays then.
  common::Status set_trajectory(const PolyTrajectory& trajectory);
  common::Status set_setpoint(const Setpoint& setpoint);
  void hold();

  // Advances time by dt (> 0; asserted, dt <= 0 does nothing). Returns the number of
  // collision events of this step.
  size_t step(common::Duration dt);

  const VehicleState& state() const { return state_; }
  common::Time now() const { return state_.stamp; }
  common::Odometry odometry() const;
  // The reference the vehicle tracks at time t (hover points included).
  Setpoint reference_at(common::Time t) const;
  // Id of the trajectory command (also while it waits for t0 or hovers at its end);
  // nullopt after reset, hold, a setpoint or a collision stop.
  std::optional<uint32_t> trajectory_id() const;
  // True if the last sub-step put the position exactly on the reference.
  bool on_reference() const { return on_reference_; }

  const std::vector<CollisionEvent>& collisions() const { return collisions_; }
  size_t collision_count() const { return collisions_.size(); }
  bool in_collision() const { return in_collision_; }

  // Accounting since reset(): path length of the actual positions (sum over sub-steps),
  // simulated time, and time spent moving faster than 0.01 m/s.
  double path_length_m() const { return path_length_m_; }
  common::Duration elapsed() const { return elapsed_; }
  common::Duration moving_time() const { return moving_time_; }

  const VehicleConfig& config() const { return config_; }
  const SceneCollider& collider() const { return collider_; }

 private:
  struct Command {
    enum class Kind { kHover, kTrajectory };
    Kind kind = Kind::kHover;
    common::Vec3 hover_position = common::Vec3::Zero();
    double hover_yaw_rad = 0.0;
    PolyTrajectory trajectory;  // kTrajectory
    bool from_setpoint = false;
  };

  static Command hover_command(const common::Vec3& p, double yaw_rad);
  static Setpoint sample_command(const Command& c, common::Time t,
                                 const std::optional<Command>& before);
  void start_command(Command c);
  // One integration sub-step of h_ns nanoseconds; returns the number of new events.
  size_t sub_step(int64_t h_ns);
  void track_translation(const Setpoint& r0, const Setpoint& r1, double h);
  void track_yaw(const Setpoint& r0, const Setpoint& r1, double h);
  size_t check_collision(const VehicleState& before, double h);
  void record(const CollisionEvent& event);

  VehicleConfig config_;
  SceneCollider collider_;
  double max_yaw_rate_rad_s_ = 0.0;
  bool stop_on_collision_ = true;

  VehicleState state_;
  Command command_;
  std::optional<Command> previous_;  // runs until command_'s trajectory starts
  bool on_reference_ = false;
  bool in_collision_ = false;
  std::vector<CollisionEvent> collisions_;
  double path_length_m_ = 0.0;
  common::Duration elapsed_;
  common::Duration moving_time_;
};

}  // namespace sage::sim
