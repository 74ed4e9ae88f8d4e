// Test-only brute-force oracles for frontiers.h (not part of sage_planning_frontiers):
//   - brute_force_frontier_flags(): the frontier-voxel rule evaluated on every voxel,
//   - brute_force_components(): 26-connected components of those voxels by union-find,
//   - segment_voxels(): voxels a segment crosses with positive length, found by slab tests
//     over the segment's bounding box (no traversal), ordered by entry parameter,
//   - brute_force_candidate_class / _visible_cells / _unknown_ray_score(): the viewpoint
//     rules on top of segment_voxels() and an exhaustive nearest-OCCUPIED search.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "components/mapping/voxel_map.h"
#include "components/planning/frontiers.h"

namespace sage::planning::testing {

using mapping::VoxelMap;
using mapping::VoxelState;

inline bool in_grid(const VoxelMap& map, const Eigen::Vector3i& v) {
  return (v.array() >= 0).all() && (v.array() < map.dims().array()).all();
}

// One byte per voxel (linear index): 1 = frontier voxel.
inline std::vector<uint8_t> brute_force_frontier_flags(const VoxelMap& map,
                                                       const FrontierConfig& cfg) {
  std::vector<uint8_t> out(map.voxel_count(), 0);
  const double ground = cfg.ground_height_m ? *cfg.ground_height_m : map.config().box_min_m.z();
  const double top = map.config().box_max_m.z();
  const Eigen::Vector3i nb[6] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                 {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
  for (size_t i = 0; i < map.voxel_count(); ++i) {
    const Eigen::Vector3i v = map.voxel_of_index(i);
    if (map.state(v) != VoxelState::kFree) continue;
    const double z = map.center_of(v).z();
    if (z < ground + cfg.ground_clearance_m) continue;
    if (z > top - cfg.top_margin_m) continue;
    bool near_boundary = false;
    for (double b : cfg.layer_boundaries_m) {
      near_boundary = near_boundary || std::abs(z - b) < cfg.layer_boundary_margin_m;
    }
    if (near_boundary) continue;
    for (const Eigen::Vector3i& d : nb) {
      const Eigen::Vector3i w = v + d;
      if (in_grid(map, w) && map.state(w) == VoxelState::kUnknown) {
        out[i] = 1;
        break;
      }
    }
  }
  return out;
}

// Components (each sorted by linear index; the list sorted by first voxel).
inline std::vector<std::vector<size_t>> brute_force_components(const VoxelMap& map,
                                                               const std::vector<uint8_t>& flags) {
  std::vector<size_t> parent(flags.size());
  std::iota(parent.begin(), parent.end(), size_t{0});
  auto find = [&](size_t x) {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];
      x = parent[x];
    }
    return x;
  };
  for (size_t i = 0; i < flags.size(); ++i) {
    if (!flags[i]) continue;
    const Eigen::Vector3i v = map.voxel_of_index(i);
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const Eigen::Vector3i w = v + Eigen::Vector3i(dx, dy, dz);
          if (!in_grid(map, w)) continue;
          const size_t j = map.linear_index(w);
          if (!flags[j]) continue;
          const size_t a = find(i);
          const size_t b = find(j);
          if (a != b) parent[std::max(a, b)] = std::min(a, b);
        }
      }
    }
  }
  std::vector<std::pair<size_t, size_t>> by_root;  // (root, voxel)
  for (size_t i = 0; i < flags.size(); ++i) {
    if (flags[i]) by_root.emplace_back(find(i), i);
  }
  std::sort(by_root.begin(), by_root.end());
  std::vector<std::vector<size_t>> out;
  for (size_t a = 0; a < by_root.size(); ++a) {
    if (a == 0 || by_root[a].first != by_root[a - 1].first) out.emplace_back();
    out.back().push_back(by_root[a].second);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Voxels (inside the grid) of the segment a -> b with their entry parameter in [0, 1], sorted
// by it: voxel_of(a), plus every voxel whose box the segment crosses over more than 1e-9 of its
// length. Exact slab test in voxel index space on every voxel of the segment's bounding box,
// pruned slab by slab (x, then y) to the voxels whose x / y range the segment can reach.
inline std::vector<std::pair<double, Eigen::Vector3i>> segment_voxels(const VoxelMap& map,
                                                                      const Eigen::Vector3d& a,
                                                                      const Eigen::Vector3d& b) {
  const double inv_res = 1.0 / map.resolution_m();
  const Eigen::Vector3d pa = (a - map.origin_m()) * inv_res;
  const Eigen::Vector3d pb = (b - map.origin_m()) * inv_res;
  const Eigen::Vector3d d = pb - pa;
  const Eigen::Vector3i start = map.voxel_of(a);
  // Parameter interval [t0, t1] of the segment inside slab [c, c + 1] of axis ax.
  auto slab = [&](int ax, int c, double& t0, double& t1) {
    if (d[ax] == 0.0) {
      if (std::floor(pa[ax]) != c) t1 = -1.0;
      return;
    }
    double ta = (c - pa[ax]) / d[ax];
    double tb = (c + 1.0 - pa[ax]) / d[ax];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  };
  auto range = [&](int ax, double t0, double t1, int& lo, int& hi) {
    const double u0 = pa[ax] + t0 * d[ax];
    const double u1 = pa[ax] + t1 * d[ax];
    lo = std::max(0, static_cast<int>(std::floor(std::min(u0, u1))) - 1);
    hi = std::min(map.dims()[ax] - 1, static_cast<int>(std::floor(std::max(u0, u1))) + 1);
  };
  std::vector<std::pair<double, Eigen::Vector3i>> out;
  if (in_grid(map, start)) out.emplace_back(0.0, start);
  int ilo = 0;
  int ihi = 0;
  range(0, 0.0, 1.0, ilo, ihi);
  for (int i = ilo; i <= ihi; ++i) {
    double tx0 = 0.0;
    double tx1 = 1.0;
    slab(0, i, tx0, tx1);
    if (tx1 < tx0) continue;
    int jlo = 0;
    int jhi = 0;
    range(1, tx0, tx1, jlo, jhi);
    for (int j = jlo; j <= jhi; ++j) {
      double ty0 = tx0;
      double ty1 = tx1;
      slab(1, j, ty0, ty1);
      if (ty1 < ty0) continue;
      int klo = 0;
      int khi = 0;
      range(2, ty0, ty1, klo, khi);
      for (int k = klo; k <= khi; ++k) {
        const Eigen::Vector3i v(i, j, k);
        if (v == start) continue;
        double t0 = ty0;
        double t1 = ty1;
        slab(2, k, t0, t1);
        if (t1 - t0 > 1e-9) out.emplace_back(t0, v);
      }
    }
  }
  std::stable_sort(out.begin() + (out.empty() ? 0 : 1), out.end(),
                   [](const auto& x, const auto& y) { return x.first < y.first; });
  return out;
}

inline CandidateClass brute_force_candidate_class(const VoxelMap& map, const FrontierConfig& cfg,
                                                  const Eigen::Vector3d& p) {
  const auto& mc = map.config();
  for (int ax = 0; ax < 3; ++ax) {
    if (!(p[ax] >= mc.box_min_m[ax] && p[ax] <= mc.box_max_m[ax])) return CandidateClass::kInvalid;
  }
  const Eigen::Vector3i v = map.voxel_of(p);
  if (!in_grid(map, v) || map.state(v) != VoxelState::kFree) return CandidateClass::kInvalid;
  const double res = map.resolution_m();
  // Every voxel of a generous cube around v, tested against the metric rule.
  const int reach = static_cast<int>(std::ceil(cfg.unknown_clearance_m / res)) + 1;
  const int reach_z = cfg.unknown_clearance_z_voxels + 1;
  for (int dz = -reach_z; dz <= reach_z; ++dz)
    for (int dy = -reach; dy <= reach; ++dy)
      for (int dx = -reach; dx <= reach; ++dx) {
        const Eigen::Vector3i w = v + Eigen::Vector3i(dx, dy, dz);
        if (!in_grid(map, w)) continue;
        const Eigen::Vector3i d = (w - v).cwiseAbs();
        // |dx|, |dy| * res <= clearance (with the same rounding guard), |dz| <= z voxels.
        if (d.x() * res <= cfg.unknown_clearance_m + 1e-9 * res &&
            d.y() * res <= cfg.unknown_clearance_m + 1e-9 * res &&
            d.z() <= cfg.unknown_clearance_z_voxels && map.state(w) == VoxelState::kUnknown) {
          return CandidateClass::kInvalid;
        }
      }
  // Nearest OCCUPIED centre by exhaustive search over the cube that holds every voxel closer
  // than obstacle_clearance_m (not the map's ESDF).
  const int r = static_cast<int>(std::ceil(cfg.obstacle_clearance_m / res)) + 1;
  double best = std::numeric_limits<double>::infinity();
  for (int dz = -r; dz <= r; ++dz) {
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        const Eigen::Vector3i w = v + Eigen::Vector3i(dx, dy, dz);
        if (!in_grid(map, w) || map.state(w) != VoxelState::kOccupied) continue;
        best = std::min(best, std::sqrt(static_cast<double>(dx * dx + dy * dy + dz * dz)) * res);
      }
    }
  }
  return best < cfg.obstacle_clearance_m ? CandidateClass::kFallback : CandidateClass::kRegular;
}

inline int brute_force_visible_cells(const VoxelMap& map, const FrontierConfig& cfg,
                                     const std::vector<Eigen::Vector3d>& targets,
                                     const Eigen::Vector3d& p, double yaw) {
  const double half_h = 0.5 * cfg.camera_hfov_deg * common::kPi / 180.0;
  const double half_v = 0.5 * cfg.camera_vfov_deg * common::kPi / 180.0;
  int count = 0;
  for (const Eigen::Vector3d& t : targets) {
    const Eigen::Vector3d d = t - p;
    if (d.norm() > cfg.camera_range_m) continue;
    // Angles in the camera frame (x forward, y left, z up).
    const double fwd = d.x() * std::cos(yaw) + d.y() * std::sin(yaw);
    const double left = -d.x() * std::sin(yaw) + d.y() * std::cos(yaw);
    if (!(fwd > 0.0)) continue;
    if (std::atan2(std::abs(left), fwd) > half_h || std::atan2(std::abs(d.z()), fwd) > half_v) {
      continue;
    }
    const Eigen::Vector3i target = map.voxel_of(t);
    bool blocked = false;
    for (const auto& [tt, v] : segment_voxels(map, p, t)) {
      (void)tt;
      if (v == target) continue;
      if (map.state(v) != VoxelState::kFree) blocked = true;
    }
    if (!blocked) ++count;
  }
  return count;
}

inline int brute_force_unknown_ray_score(const VoxelMap& map, const FrontierConfig& cfg,
                                         const Eigen::Vector3d& p, double yaw) {
  const int n = cfg.unknown_rays_per_side;
  const double R = cfg.camera_range_m;
  const double w = R * std::tan(0.5 * cfg.camera_hfov_deg * common::kPi / 180.0);
  const double h = R * std::tan(0.5 * cfg.camera_vfov_deg * common::kPi / 180.0);
  int score = 0;
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < n; ++b) {
      const double sa = n == 1 ? 0.0 : -1.0 + 2.0 * a / (n - 1);
      const double sb = n == 1 ? 0.0 : -1.0 + 2.0 * b / (n - 1);
      const Eigen::Vector3d far = p + R * Eigen::Vector3d(std::cos(yaw), std::sin(yaw), 0.0) +
                                  w * sa * Eigen::Vector3d(-std::sin(yaw), std::cos(yaw), 0.0) +
                                  h * sb * Eigen::Vector3d::UnitZ();
      for (const auto& [t, v] : segment_voxels(map, p, far)) {
        (void)t;
        const VoxelState s = map.state(v);
        if (s == VoxelState::kOccupied) break;
        if (s == VoxelState::kUnknown) ++score;
      }
    }
  }
  return score;
}

}  // namespace sage::planning::testing
