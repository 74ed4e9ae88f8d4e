// Piecewise-polynomial trajectories in the VOXL `trajectory_t` shape, without any
// middleware type: per segment a duration and x / y / z / yaw polynomials with
// coefficients in increasing order (c0 + c1 t + c2 t^2 + ...), time restarting at 0 at
// the start of every segment. Units: m, rad, s; world ENU; yaw about +z from +x.
//
//   PolyTrajectory traj{.t0 = now, .id = 7, .segments = {{.duration_s = 2.0,
//                       .cx = {0.0, 1.0}, .cy = {0.0}, .cz = {1.2}, .cyaw = {0.0}}}};
//   if (Status s = traj.validate(); !s.ok()) ...;
//   Setpoint sp = traj.sample(now + Duration::from_seconds(0.5));
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "components/common/geometry.h"
#include "components/common/result.h"
#include "components/common/time.h"

namespace sage::trajectory {

// Limits of VOXL's trajectory_t / poly_segment_t (voxl-mpa-reference.md, "Commanding the
// vehicle"). The one place they live; the DDS / pipe adapters check against these too.
struct PolyTrajectoryLimits {
  static constexpr size_t kMaxCoefficients = 12;  // per axis and segment (poly_segment_t)
  static constexpr size_t kMaxSegments = 20;      // per trajectory (trajectory_t)
};

// A reference (or sampled) flat state at a time. Units m, m/s, m/s^2, rad, rad/s; ENU.
struct Setpoint {
  common::Time stamp;
  common::Vec3 position = common::Vec3::Zero();
  common::Vec3 velocity = common::Vec3::Zero();
  common::Vec3 acceleration = common::Vec3::Zero();
  double yaw_rad = 0.0;  // not wrapped: a polynomial's value as is
  double yaw_rate_rad_s = 0.0;
};

struct PolySegment {
  double duration_s = 0.0;  // > 0
  // Coefficients in increasing order, 1..kMaxCoefficients each; the axes may differ in
  // length (adapters pad with zeros).
  std::vector<double> cx, cy, cz, cyaw;

  // State at segment-local time t_s (not clamped: polynomials extrapolate). stamp unset.
  Setpoint sample(double t_s) const;
  // Highest polynomial degree over the four axes (0 for constants).
  size_t degree() const;
};

struct PolyTrajectory {
  common::Time t0;  // start of segment 0
  uint32_t id = 0;
  std::vector<PolySegment> segments;

  // Sum of the segment durations (s).
  double duration_s() const;
  common::Time end_time() const;
  // State at time `t`, which is clamped to [t0, end_time()] (derivatives are those of the
  // polynomial at the clamped time; the vehicle model decides what happens outside). A
  // time exactly on a boundary belongs to the later segment. Asserts !segments.empty().
  Setpoint sample(common::Time t) const;
  // The same at `t_s` seconds after t0 (clamped to [0, duration_s()]); stamp = t0 + t_s.
  Setpoint sample_at(double t_s) const;

  // 1..kMaxSegments segments; durations finite and > 0; each axis 1..kMaxCoefficients
  // finite coefficients. The error names the segment and axis.
  common::Status validate() const;
};

// Value and first two derivatives of sum c[i] t^i (Horner), for any length (0 -> zeros).
struct PolyValue {
  double value = 0.0, d1 = 0.0, d2 = 0.0;
};
PolyValue evaluate_polynomial(const std::vector<double>& c, double t);

}  // namespace sage::trajectory
