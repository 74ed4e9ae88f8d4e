// Dynamic limits of the vehicle, shared by the trajectory initialiser, optimiser,
// feasibility check and stop trajectory. Defaults are the simulator's (FALCON / EPEE:
// 2.0 m/s, 3.0 m/s^2, 90 deg/s); the real vehicle uses 1.0 m/s, 1.0 m/s^2, 60 deg/s
// (components/trajectory/config/real_vehicle.yaml).
#pragma once

#include "components/common/config_fwd.h"

namespace sage::trajectory {

struct DynamicLimits {
  double max_velocity_m_s = 2.0;       // speed |v|
  double max_acceleration_m_s2 = 3.0;  // |a|
  double max_yaw_rate_deg_s = 90.0;    // |yaw rate|

  double max_yaw_rate_rad_s() const;
};

void declare_config(DynamicLimits& c, common::ConfigDeclarer& d);

}  // namespace sage::trajectory
