// Test-only hand-built maps for the trajectory tests and trajectory_microbench (not part
// of any library): box maps whose listed solids are OCCUPIED and everything else FREE,
// with the ESDF up to date.
#pragma once

#include <cmath>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "components/mapping/voxel_map.h"

namespace sage::trajectory::testing {

struct SolidBox {
  Eigen::Vector3d min, max;
};

// Map over [box_min, box_max] at `resolution_m`: voxels whose centre lies inside a solid
// are OCCUPIED, all others FREE; ESDF updated.
inline mapping::VoxelMap make_box_map(const Eigen::Vector3d& box_min,
                                      const Eigen::Vector3d& box_max,
                                      const std::vector<SolidBox>& solids,
                                      double resolution_m = 0.1) {
  mapping::VoxelMapConfig cfg;
  cfg.resolution_m = resolution_m;
  cfg.box_min_m = box_min;
  cfg.box_max_m = box_max;
  mapping::VoxelMap map = std::move(mapping::VoxelMap::create(cfg)).value();
  mapping::VoxelBox all;
  all.min = Eigen::Vector3i::Zero();
  all.max = map.dims() - Eigen::Vector3i::Ones();
  map.set_state(all, mapping::VoxelState::kFree);
  for (const SolidBox& b : solids) {
    mapping::VoxelBox vb;
    for (int a = 0; a < 3; ++a) {
      vb.min[a] = static_cast<int>(std::ceil((b.min[a] - box_min[a]) / resolution_m - 0.5));
      vb.max[a] = static_cast<int>(std::floor((b.max[a] - box_min[a]) / resolution_m - 0.5));
    }
    map.set_state(vb, mapping::VoxelState::kOccupied);
  }
  map.update_esdf();
  return map;
}

// Corridor along +x: x in [0, 10], walls at |y| = 2 (solid beyond), floor z = 0 and
// ceiling z = 3 (solid slabs), and a full-height pillar x in [4.7, 5.3], y in [-0.3, 0.3].
// The gaps beside the pillar are 1.7 m wide (0.85 m clearance possible at the middle).
inline mapping::VoxelMap make_corridor_with_pillar() {
  const Eigen::Vector3d lo(-0.5, -2.5, -0.5), hi(10.5, 2.5, 3.5);
  return make_box_map(lo, hi,
                      {{{-0.5, -2.5, -0.5}, {10.5, -2.0, 3.5}},
                       {{-0.5, 2.0, -0.5}, {10.5, 2.5, 3.5}},
                       {{-0.5, -2.5, -0.5}, {10.5, 2.5, 0.0}},
                       {{-0.5, -2.5, 3.0}, {10.5, 2.5, 3.5}},
                       {{4.7, -0.3, -0.5}, {5.3, 0.3, 3.5}}});
}

}  // namespace sage::trajectory::testing
