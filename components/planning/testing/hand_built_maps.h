// Test-only helpers for hand-built VoxelMaps (planning_search_test, planning_search_bench;
// not part of sage_planning_search): world boxes to voxel boxes, filling boxes with a state,
// and random analytic scenes scanned frame by frame (reference_voxel_map.h render_depth).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "components/common/frames.h"
#include "components/common/image.h"
#include "components/mapping/testing/reference_voxel_map.h"
#include "components/mapping/voxel_map.h"

namespace sage::planning::testing {

inline mapping::VoxelMap make_map(const Eigen::Vector3d& box_min, const Eigen::Vector3d& box_max,
                                  double res = 0.1) {
  mapping::VoxelMapConfig cfg;
  cfg.resolution_m = res;
  cfg.box_min_m = box_min;
  cfg.box_max_m = box_max;
  return std::move(mapping::VoxelMap::create(cfg)).value();
}

// Voxels whose centres lie in the world box [lo, hi] (half-open at hi, so adjacent boxes
// sharing a face do not overlap).
inline mapping::VoxelBox voxels_in(const mapping::VoxelMap& map, const Eigen::Vector3d& lo,
                                   const Eigen::Vector3d& hi) {
  mapping::VoxelBox b;
  const double r = map.resolution_m();
  for (int a = 0; a < 3; ++a) {
    b.min[a] = static_cast<int>(std::ceil((lo[a] - map.origin_m()[a]) / r - 0.5 - 1e-9));
    b.max[a] = static_cast<int>(std::ceil((hi[a] - map.origin_m()[a]) / r - 0.5 - 1e-9)) - 1;
  }
  return b;
}

inline void fill(mapping::VoxelMap& map, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                 mapping::VoxelState s) {
  map.set_state(voxels_in(map, lo, hi), s);
}

// Whole map FREE.
inline void fill_free(mapping::VoxelMap& map) {
  mapping::VoxelBox all;
  all.min = Eigen::Vector3i::Zero();
  all.max = map.dims() - Eigen::Vector3i::Ones();
  map.set_state(all, mapping::VoxelState::kFree);
}

// A random box room with solid boxes and a camera trajectory inside it.
struct ScanSequence {
  mapping::testing::Scene scene;
  mapping::VoxelMapConfig map_config;
  common::PinholeIntrinsics K;
  std::vector<Eigen::Isometry3d> poses;  // T_world_camera (optical frame)
  std::vector<common::Image> frames;     // 32FC1
};

// Room [0, sx] x [0, sy] x [0, 3] with `solids` random boxes; the task box is the room
// grown by 0.3 m; `n_frames` level views from a random walk at 1.2 m height.
inline ScanSequence make_scan_sequence(uint32_t seed, double sx, double sy, int solids,
                                       int n_frames, int width = 160, int height = 120) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  ScanSequence s;
  s.scene.room = mapping::testing::Box{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(sx, sy, 3.0)};
  for (int i = 0; i < solids; ++i) {
    const Eigen::Vector3d c(0.5 + u01(rng) * (sx - 1.0), 0.5 + u01(rng) * (sy - 1.0), 0.0);
    const Eigen::Vector3d h(0.2 + 0.6 * u01(rng), 0.2 + 0.6 * u01(rng), 0.5 + 2.5 * u01(rng));
    s.scene.solids.push_back(
        mapping::testing::Box{Eigen::Vector3d(c.x() - h.x(), c.y() - h.y(), 0.0),
                              Eigen::Vector3d(c.x() + h.x(), c.y() + h.y(), std::min(3.0, h.z()))});
  }
  s.map_config.box_min_m = Eigen::Vector3d(-0.3, -0.3, -0.3);
  s.map_config.box_max_m = Eigen::Vector3d(sx + 0.3, sy + 0.3, 3.3);
  s.K.width = width;
  s.K.height = height;
  s.K.fx = s.K.fy = width / 2.0;  // 90 deg horizontal FOV
  s.K.cx = (width - 1) / 2.0;
  s.K.cy = (height - 1) / 2.0;
  Eigen::Vector3d p(0.2 * sx + 0.6 * sx * u01(rng), 0.2 * sy + 0.6 * sy * u01(rng), 1.2);
  double yaw = u01(rng) * 6.28;
  for (int i = 0; i < n_frames; ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                 common::R_body_from_optical();
    T.translation() = p;
    s.poses.push_back(T);
    s.frames.push_back(mapping::testing::render_depth(s.scene, s.K, T));
    yaw += 0.6 + 0.6 * u01(rng);
    p.x() = std::clamp(p.x() + (u01(rng) - 0.5), 0.5, sx - 0.5);
    p.y() = std::clamp(p.y() + (u01(rng) - 0.5), 0.5, sy - 0.5);
  }
  return s;
}

// Like make_scan_sequence but the views survey the room: an n x n grid of positions at 1.2 m
// (moved off solids), `yaws` headings each.
inline ScanSequence make_survey_sequence(uint32_t seed, double sx, double sy, int solids, int n,
                                         int yaws, int width, int height) {
  ScanSequence s = make_scan_sequence(seed, sx, sy, solids, 0, width, height);
  const auto inside_solid = [&](const Eigen::Vector3d& p) {
    for (const mapping::testing::Box& b : s.scene.solids) {
      if ((p.array() > b.min.array() - 0.3).all() && (p.array() < b.max.array() + 0.3).all()) {
        return true;
      }
    }
    return false;
  };
  for (int gy = 0; gy < n; ++gy) {
    for (int gx = 0; gx < n; ++gx) {
      Eigen::Vector3d p((gx + 0.5) * sx / n, (gy + 0.5) * sy / n, 1.2);
      for (int k = 0; k < 8 && inside_solid(p); ++k) p.x() = std::min(sx - 0.3, p.x() + 0.5);
      for (int y = 0; y < yaws; ++y) {
        Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
        const double yaw = 6.283185307179586 * (y + 0.25 * (gx + gy)) / yaws;
        T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                     common::R_body_from_optical();
        T.translation() = p;
        s.poses.push_back(T);
        s.frames.push_back(mapping::testing::render_depth(s.scene, s.K, T));
      }
    }
  }
  return s;
}

}  // namespace sage::planning::testing
