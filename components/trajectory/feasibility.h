// Dynamic feasibility of a position + yaw spline pair and re-timing.
//
// Maxima are taken over the control polygons of the derivative splines (convex-hull
// bound): max |V_i|, max |A_i| (exact for acceleration, an upper bound >= the true maximum
// for velocity) and max |R_i| of the yaw rate. The points fixed by the start state alone
// (V_0, V_1, A_0, R_0, R_1) are excluded: no re-timing can change what the vehicle is doing
// now. Re-timing by a factor s multiplies dt by s, which divides velocities by s and
// accelerations by s^2; the boundary control points are then recomputed from the start /
// end states for the new dt (project_boundaries), so the caller iterates.
#pragma once

#include "components/trajectory/dynamic_limits.h"
#include "components/trajectory/uniform_bspline.h"

namespace sage::trajectory {

struct FeasibilityReport {
  double max_velocity_m_s = 0.0;
  double max_acceleration_m_s2 = 0.0;
  double max_yaw_rate_rad_s = 0.0;
  // Factor >= 1 on dt that brings every maximum to its limit (1 when within the limits).
  double time_scale = 1.0;
  // Every maximum <= limit * (1 + tolerance).
  bool feasible = true;
};

// `yaw` may be null (no yaw check).
FeasibilityReport check_feasibility(const UniformBspline& position, const UniformBspline1d* yaw,
                                    const DynamicLimits& limits, double tolerance);

}  // namespace sage::trajectory
