// Attitude of a multirotor from its flat outputs (differential flatness, Mellinger &
// Kumar 2011): the thrust axis is parallel to a + g e_z, the heading is the yaw.
//
// Frames: world ENU, body FLU (frames.h). The result is R_world_from_body: its columns
// are the body x (forward), y (left) and z (thrust) axes in the world. Accelerating toward
// +x tilts the thrust axis toward +x and the nose down, i.e. a positive pitch about body
// +y in FLU (ZYX Euler): pitch = atan2(a_x, g) for yaw 0.
#pragma once

#include "components/common/geometry.h"

namespace sage::sim {

inline constexpr double kGravity_m_s2 = 9.80665;

// Body orientation (FLU in ENU) for world acceleration `acceleration_m_s2` (without
// gravity) and yaw `yaw_rad`. Degenerate cases: free fall (|a + g e_z| ~ 0) keeps the
// thrust axis vertical; a thrust axis in the horizontal plane along the heading uses the
// heading's left axis instead. Always returns a unit quaternion.
common::Quat attitude_from_flat_outputs(const common::Vec3& acceleration_m_s2, double yaw_rad);

}  // namespace sage::sim
