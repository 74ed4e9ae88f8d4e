// Keep-out zones on trajectories, core, no DDS, no map: the exact-geometry check that both
// the explorer (before publishing) and the VOXL bridge's geofence (before flying) run.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "components/trajectory/poly_trajectory.h"

namespace sage::trajectory {

// Keep-out zones (a mission's boxes, world ENU): the first sample of the whole trajectory,
// every step_s from 0 and exactly at its end, inside one of `zones` (closed boxes), or a
// non-finite sample. Exact geometry, independent of any map: the explorer refuses such a
// trajectory before publishing it, the VOXL bridge's geofence before flying it.
struct KeepOutEntry {
  size_t zone = 0;  // index into the zones
  double t_s = 0.0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  std::string describe() const;  // "crosses keep-out box 2 at t = 1.24 s, (3.10, 2.00, 1.20)"
};
std::optional<KeepOutEntry> first_keep_out_entry(const PolyTrajectory& trajectory,
                                                 const std::vector<Eigen::AlignedBox3d>& zones,
                                                 double step_s = 0.02);

}  // namespace sage::trajectory
