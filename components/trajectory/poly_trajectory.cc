#include "components/trajectory/poly_trajectory.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <string>
#include <utility>

namespace sage::trajectory {

PolyValue evaluate_polynomial(const std::vector<double>& c, double t) {
  // Horner on p, p' and p'' together: each step multiplies by t and adds the next term.
  PolyValue v;
  for (size_t k = c.size(); k-- > 0;) {
    v.d2 = v.d2 * t + 2.0 * v.d1;
    v.d1 = v.d1 * t + v.value;
    v.value = v.value * t + c[k];
  }
  return v;
}

Setpoint PolySegment::sample(double t_s) const {
  const PolyValue x = evaluate_polynomial(cx, t_s);
  const PolyValue y = evaluate_polynomial(cy, t_s);
  const PolyValue z = evaluate_polynomial(cz, t_s);
  const PolyValue yaw = evaluate_polynomial(cyaw, t_s);
  Setpoint s;
  s.position = {x.value, y.value, z.value};
  s.velocity = {x.d1, y.d1, z.d1};
  s.acceleration = {x.d2, y.d2, z.d2};
  s.yaw_rad = yaw.value;
  s.yaw_rate_rad_s = yaw.d1;
  return s;
}

size_t PolySegment::degree() const {
  const size_t n = std::max({cx.size(), cy.size(), cz.size(), cyaw.size()});
  return n == 0 ? 0 : n - 1;
}

double PolyTrajectory::duration_s() const {
  double total = 0.0;
  for (const auto& s : segments) total += s.duration_s;
  return total;
}

common::Time PolyTrajectory::end_time() const {
  return t0 + common::Duration::from_seconds(duration_s());
}

Setpoint PolyTrajectory::sample(common::Time t) const {
  Setpoint s = sample_at((t - t0).seconds());
  s.stamp = std::clamp(t, t0, end_time());
  return s;
}

Setpoint PolyTrajectory::sample_at(double t_s) const {
  assert(!segments.empty() && "PolyTrajectory::sample on an empty trajectory");
  double local = std::max(t_s, 0.0);
  size_t i = 0;
  // Boundaries belong to the later segment; past the end, the end of the last segment.
  while (i + 1 < segments.size() && local >= segments[i].duration_s) {
    local -= segments[i].duration_s;
    ++i;
  }
  local = std::min(local, segments[i].duration_s);
  Setpoint s = segments[i].sample(local);
  s.stamp = t0 + common::Duration::from_seconds(std::clamp(t_s, 0.0, duration_s()));
  return s;
}

namespace {

common::Status check_axis(const std::vector<double>& c, size_t segment, const char* axis) {
  const std::string where =
      "trajectory segment " + std::to_string(segment) + " " + std::string(axis) + ": ";
  if (c.empty()) return common::Error{where + "no coefficients"};
  if (c.size() > PolyTrajectoryLimits::kMaxCoefficients) {
    return common::Error{where + std::to_string(c.size()) + " coefficients, at most " +
                         std::to_string(PolyTrajectoryLimits::kMaxCoefficients)};
  }
  for (size_t k = 0; k < c.size(); ++k) {
    if (!std::isfinite(c[k])) {
      return common::Error{where + "coefficient " + std::to_string(k) + " is not finite"};
    }
  }
  return common::ok_status();
}

}  // namespace

common::Status PolyTrajectory::validate() const {
  if (segments.empty()) return common::Error{"trajectory: no segments"};
  if (segments.size() > PolyTrajectoryLimits::kMaxSegments) {
    return common::Error{"trajectory: " + std::to_string(segments.size()) + " segments, at most " +
                         std::to_string(PolyTrajectoryLimits::kMaxSegments)};
  }
  for (size_t i = 0; i < segments.size(); ++i) {
    const PolySegment& s = segments[i];
    if (!std::isfinite(s.duration_s) || s.duration_s <= 0.0) {
      return common::Error{"trajectory segment " + std::to_string(i) +
                           ": duration_s must be finite and > 0, got " +
                           std::to_string(s.duration_s)};
    }
    for (const auto& [c, axis] : {std::pair{&s.cx, "cx"}, std::pair{&s.cy, "cy"},
                                  std::pair{&s.cz, "cz"}, std::pair{&s.cyaw, "cyaw"}}) {
      if (common::Status st = check_axis(*c, i, axis); !st.ok()) return st;
    }
  }
  return common::ok_status();
}

}  // namespace sage::trajectory
