// The vehicle state as core libraries see it (no middleware types).
#pragma once

#include <string>

#include "components/common/geometry.h"
#include "components/common/time.h"

namespace sage::common {

struct Odometry {
  Time stamp;
  std::string frame_id = "world";             // parent frame: world ENU
  std::string child_frame_id = "body";        // child frame: body FLU
  Pose T_world_body;                          // m, unit quaternion
  Vec3 linear_velocity_body = Vec3::Zero();   // m/s, body FLU
  Vec3 angular_velocity_body = Vec3::Zero();  // rad/s, body FLU
};

}  // namespace sage::common
