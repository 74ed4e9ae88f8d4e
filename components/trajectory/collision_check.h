// Collision check of a published trajectory against the voxel map (FALCON §8: 6 s ahead at
// 0.02 s steps, before publishing and while executing).
//
// Samples t = from_s, from_s + step_s, ... up to min(from_s + horizon_s, duration), the
// last sample exactly at the end of that window. The first sample that is
//   kNonFinite   a non-finite position,
//   kOutsideMap  outside the map's grid (UNKNOWN because it is outside the task box),
//   kOccupied    in an OCCUPIED voxel,
//   kUnknown     in an UNKNOWN voxel inside the box (only with unknown_is_collision;
//                off by default: exploration trajectories graze unobserved space, and the
//                optimiser already penalises it),
//   kTooClose    at ESDF distance (trilinear) < safety_radius_m,
// is reported (checked in this order). Its time is the sample time (seconds after the
// trajectory's t0), so the true first contact lies within one step before it.
#pragma once

#include <limits>
#include <string>
#include <string_view>

#include "components/common/config_fwd.h"
#include "components/common/geometry.h"
#include "components/mapping/voxel_map.h"
#include "components/trajectory/poly_trajectory.h"

namespace sage::trajectory {

struct CollisionCheckConfig {
  double horizon_s = 6.0;
  double step_s = 0.02;
  double safety_radius_m = 0.3;  // vehicle radius + margin; ESDF below this collides
  bool unknown_is_collision = false;
};

void declare_config(CollisionCheckConfig& c, common::ConfigDeclarer& d);

enum class CollisionKind { kNone, kNonFinite, kOutsideMap, kOccupied, kUnknown, kTooClose };
std::string_view to_string(CollisionKind k);

struct CollisionReport {
  bool collides = false;
  CollisionKind kind = CollisionKind::kNone;
  double time_s = 0.0;  // first colliding sample (when collides)
  common::Vec3 position = common::Vec3::Zero();
  double distance_m = 0.0;  // ESDF there (0 when not in the box)
  // Smallest ESDF over the samples checked (up to the collision, inclusive).
  double min_distance_m = std::numeric_limits<double>::infinity();
  double checked_until_s = 0.0;
  int samples = 0;

  std::string describe() const;  // one line for logs / plan reasons
};

// Asserts a valid config (horizon >= 0, step > 0) and a non-empty trajectory.
CollisionReport check_collision(const PolyTrajectory& trajectory, const mapping::VoxelMap& map,
                                const CollisionCheckConfig& config = {}, double from_s = 0.0);

}  // namespace sage::trajectory
