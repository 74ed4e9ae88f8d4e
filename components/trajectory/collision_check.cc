#include "components/trajectory/collision_check.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>

#include "components/common/config.h"

namespace sage::trajectory {

void declare_config(CollisionCheckConfig& c, common::ConfigDeclarer& d) {
  d.name("CollisionCheckConfig");
  d.field("horizon_s", c.horizon_s, "s").at_least(0.0);
  d.field("step_s", c.step_s, "s").in_range(1e-4, 1.0);
  d.field("safety_radius_m", c.safety_radius_m, "m").at_least(0.0);
  d.field("unknown_is_collision", c.unknown_is_collision);
}

std::string_view to_string(CollisionKind k) {
  switch (k) {
    case CollisionKind::kNone:
      return "none";
    case CollisionKind::kNonFinite:
      return "non-finite position";
    case CollisionKind::kOutsideMap:
      return "outside the map";
    case CollisionKind::kOccupied:
      return "occupied voxel";
    case CollisionKind::kUnknown:
      return "unknown voxel";
    case CollisionKind::kTooClose:
      return "too close to an obstacle";
  }
  return "?";
}

std::string CollisionReport::describe() const {
  char buf[256];
  if (!collides) {
    std::snprintf(buf, sizeof(buf), "no collision up to t = %.2f s (min ESDF %.2f m)",
                  checked_until_s, min_distance_m);
  } else {
    std::snprintf(buf, sizeof(buf), "%s at t = %.2f s, [%.2f, %.2f, %.2f] (ESDF %.2f m)",
                  std::string(to_string(kind)).c_str(), time_s, position.x(), position.y(),
                  position.z(), distance_m);
  }
  return buf;
}

CollisionReport check_collision(const PolyTrajectory& trajectory, const mapping::VoxelMap& map,
                                const CollisionCheckConfig& config, double from_s) {
  assert(config.step_s > 0.0 && config.horizon_s >= 0.0);
  CollisionReport r;
  const double t_begin = std::clamp(from_s, 0.0, trajectory.duration_s());
  const double t_end = std::min(t_begin + config.horizon_s, trajectory.duration_s());
  const int steps = static_cast<int>(std::ceil((t_end - t_begin) / config.step_s - 1e-9));
  for (int k = 0; k <= steps; ++k) {
    const double t = std::min(t_begin + k * config.step_s, t_end);
    const common::Vec3 p = trajectory.sample_at(t).position;
    ++r.samples;
    r.checked_until_s = t;
    CollisionKind kind = CollisionKind::kNone;
    double d = 0.0;
    if (!common::is_finite(p)) {
      kind = CollisionKind::kNonFinite;
    } else if (!map.is_in_box(p)) {
      kind = CollisionKind::kOutsideMap;
    } else {
      const mapping::VoxelState s = map.state_at(p);
      d = *map.distance(p);
      r.min_distance_m = std::min(r.min_distance_m, d);
      if (s == mapping::VoxelState::kOccupied) {
        kind = CollisionKind::kOccupied;
      } else if (s == mapping::VoxelState::kUnknown && config.unknown_is_collision) {
        kind = CollisionKind::kUnknown;
      } else if (d < config.safety_radius_m) {
        kind = CollisionKind::kTooClose;
      }
    }
    if (kind != CollisionKind::kNone) {
      r.collides = true;
      r.kind = kind;
      r.time_s = t;
      r.position = p;
      r.distance_m = d;
      return r;
    }
  }
  return r;
}

}  // namespace sage::trajectory
