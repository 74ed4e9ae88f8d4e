// The scripted planner's tour (no DDS): visits every room of a scene in a seeded
// order along collision-free A* paths at flight height, flown as rest-to-rest
// quintic segments that respect the vehicle limits by construction. It knows the
// scene (it is the evaluator's test driver, not an explorer).
#pragma once

#include <cstdint>
#include <vector>

#include "components/common/config_fwd.h"
#include "components/common/geometry.h"
#include "components/common/result.h"
#include "sim/scene/scene.h"
#include "sim/vehicle/vehicle.h"  // PolyTrajectory (components/trajectory) in sage::sim

namespace sage::sim {

struct TourConfig {
  double speed_m_s = 1.0;          // peak speed of a segment
  double acceleration_m_s2 = 1.5;  // peak acceleration of a segment
  double yaw_rate_deg_s = 60.0;    // peak yaw rate of a turn
  double clearance_m = 0.3;        // distance of the path from any surface (radius 0.15 + 0.15)
  double grid_m = 0.1;             // A* grid cell
  double flight_height_m = 1.2;    // m above the floor
};
void declare_config(TourConfig& c, common::ConfigDeclarer& d);

// Waypoints from `start` through a free point of every reachable room (seeded order).
common::Result<std::vector<common::Vec3>> plan_tour(const Scene& scene, const common::Vec3& start,
                                                    uint64_t seed, const TourConfig& config);

// Rest-to-rest segments (a turn in place to face the next leg, then the leg), split
// into consecutive trajectories of at most PolyTrajectoryLimits::kMaxSegments; ids
// first_id, first_id + 1, ...; trajectory k starts when k - 1 ends.
std::vector<PolyTrajectory> tour_trajectories(const std::vector<common::Vec3>& waypoints,
                                              double start_yaw_rad, common::Time t0,
                                              uint32_t first_id, const TourConfig& config);

}  // namespace sage::sim
