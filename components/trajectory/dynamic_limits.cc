#include "components/trajectory/dynamic_limits.h"

#include "components/common/config.h"
#include "components/common/geometry.h"

namespace sage::trajectory {

double DynamicLimits::max_yaw_rate_rad_s() const {
  return max_yaw_rate_deg_s * common::kPi / 180.0;
}

void declare_config(DynamicLimits& c, common::ConfigDeclarer& d) {
  d.name("DynamicLimits");
  d.field("max_velocity_m_s", c.max_velocity_m_s, "m/s").in_range(0.05, 20.0);
  d.field("max_acceleration_m_s2", c.max_acceleration_m_s2, "m/s^2").in_range(0.05, 30.0);
  d.field("max_yaw_rate_deg_s", c.max_yaw_rate_deg_s, "deg/s").in_range(1.0, 720.0);
}

}  // namespace sage::trajectory
