// Test-only brute-force oracles for semantic_memory.h / object_frontiers.h (not part of
// sage_semantics_memory):
//   - union_find_components(): 26-connected components by pairwise Chebyshev adjacency and
//     union-find (O(n^2), no neighbour enumeration),
//   - brute_force_project(): the pixel -> patch -> OCCUPIED voxel rule with 4x4 homogeneous
//     matrices and a patch search by rectangle containment,
//   - reference_region_embedding(): paper eq. 2 written out in long double,
//   - brute_force_ray_end(): the object-frontier ray from slab tests of every voxel of the
//     segment's bounding box (no traversal), ordered by entry parameter,
//   - test fixtures: unit vectors, patch grids.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numeric>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "components/clip/encoder.h"
#include "components/mapping/voxel_map.h"
#include "components/planning/space_decomposition.h"
#include "components/semantics/semantic_memory.h"

namespace sage::semantics::testing {

inline std::vector<std::vector<uint32_t>> union_find_components(const std::vector<uint32_t>& voxels,
                                                                const Eigen::Vector3i& dims) {
  const size_t n = voxels.size();
  std::vector<size_t> parent(n);
  std::iota(parent.begin(), parent.end(), size_t{0});
  auto find = [&](size_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  auto coords = [&](uint32_t i) {
    return Eigen::Vector3i(
        static_cast<int>(i % static_cast<uint32_t>(dims.x())),
        static_cast<int>((i / static_cast<uint32_t>(dims.x())) % static_cast<uint32_t>(dims.y())),
        static_cast<int>(i / static_cast<uint32_t>(dims.x() * dims.y())));
  };
  for (size_t a = 0; a < n; ++a) {
    for (size_t b = a + 1; b < n; ++b) {
      const Eigen::Vector3i d = coords(voxels[a]) - coords(voxels[b]);
      if (d.cwiseAbs().maxCoeff() <= 1) parent[find(a)] = find(b);
    }
  }
  std::vector<std::vector<uint32_t>> out;
  std::vector<long> slot(n, -1);
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return voxels[a] < voxels[b]; });
  for (size_t k : order) {
    const size_t r = find(k);
    if (slot[r] < 0) {
      slot[r] = static_cast<long>(out.size());
      out.emplace_back();
    }
    out[static_cast<size_t>(slot[r])].push_back(voxels[k]);
  }
  for (auto& c : out) std::sort(c.begin(), c.end());
  return out;
}

inline std::vector<PatchVoxel> brute_force_project(const clip::PatchEmbeddings& patches,
                                                   const DepthFrame& frame,
                                                   const mapping::VoxelMap& map, int stride,
                                                   double min_depth, double max_depth) {
  const common::Image& depth = frame.depth;
  const common::PinholeIntrinsics& Kd = frame.depth_K;
  const common::PinholeIntrinsics& Kc = frame.color_K;
  const Eigen::Matrix3d Kd_inv = Kd.K().inverse();
  const Eigen::Matrix4d M_c = frame.T_color_depth.matrix();
  const Eigen::Matrix4d M_w = frame.T_world_depth.matrix();
  std::set<PatchVoxel> out;
  for (uint32_t v = 0; v < depth.height; v += static_cast<uint32_t>(stride)) {
    for (uint32_t u = 0; u < depth.width; u += static_cast<uint32_t>(stride)) {
      double z = 0.0;
      if (depth.encoding == common::Encoding::kDepth16UC1) {
        const uint16_t mm = depth.at<uint16_t>(u, v);
        if (mm == 0) continue;
        z = mm / 1000.0;
      } else {
        const float f = depth.at<float>(u, v);
        if (!std::isfinite(f) || f <= 0.0f) continue;
        z = static_cast<double>(f);
      }
      if (z < min_depth || z > max_depth) continue;
      const Eigen::Vector3d ray = Kd_inv * Eigen::Vector3d(u, v, 1.0);
      const Eigen::Vector4d p_d(ray.x() * z, ray.y() * z, z, 1.0);
      const Eigen::Vector4d p_c = M_c * p_d;
      if (!(p_c.z() > 0.0)) continue;
      const Eigen::Vector3d h = Kc.K() * p_c.head<3>();
      const double x = h.x() / h.z() + 0.5;  // continuous image coordinates
      const double y = h.y() / h.z() + 0.5;
      std::optional<uint32_t> patch;
      const double cw = static_cast<double>(patches.crop.width) / patches.cols;
      const double ch = static_cast<double>(patches.crop.height) / patches.rows;
      for (uint32_t r = 0; r < patches.rows && !patch; ++r) {
        for (uint32_t c = 0; c < patches.cols && !patch; ++c) {
          const double x0 = static_cast<double>(patches.crop.x) + c * cw;
          const double y0 = static_cast<double>(patches.crop.y) + r * ch;
          if (x >= x0 && x < x0 + cw && y >= y0 && y < y0 + ch) patch = r * patches.cols + c;
        }
      }
      if (!patch) continue;
      const Eigen::Vector4d p_w = M_w * p_d;
      const Eigen::Vector3i vox = map.voxel_of(p_w.head<3>());
      if (!map.is_in_box(vox) || map.state(vox) != mapping::VoxelState::kOccupied) continue;
      out.insert({*patch, static_cast<uint32_t>(map.linear_index(vox))});
    }
  }
  return {out.begin(), out.end()};
}

inline std::vector<double> reference_region_embedding(const std::vector<ObjectInstance>& inst,
                                                      const Eigen::Vector3d& c, double r,
                                                      double eps, size_t dim) {
  std::vector<long double> num(dim, 0.0L);
  long double den = 0.0L;
  for (const ObjectInstance& i : inst) {
    const long double d = std::sqrt(static_cast<long double>((i.centroid_m - c).squaredNorm()));
    if (d > r) continue;
    const long double w = 1.0L / (d + eps);
    den += w;
    for (size_t k = 0; k < dim; ++k) num[k] += w * i.embedding[k];
  }
  std::vector<double> out(dim, 0.0);
  if (den == 0.0L) return out;
  long double n2 = 0.0L;
  for (size_t k = 0; k < dim; ++k) {
    num[k] /= den;
    n2 += num[k] * num[k];
  }
  for (size_t k = 0; k < dim; ++k) out[k] = static_cast<double>(num[k] / std::sqrt(n2));
  return out;
}

// The object-frontier ray without a traversal: every voxel of the segment's xy bounding box
// (in the start layer) is slab-tested against the segment [S, S + len u] (S = centre of the
// start voxel, len = |target - S|_xy - stop_short_m); the voxels crossed with positive length
// are ordered by entry parameter and walked until one fails `passable`; the endpoint is the
// last passable voxel whose centre projects within len (the start if none).
template <typename Passable>
std::optional<Eigen::Vector3i> brute_force_ray_end(const mapping::VoxelMap& map,
                                                   const Eigen::Vector3d& start_m, double z,
                                                   const Eigen::Vector3d& target,
                                                   double stop_short_m, Passable passable) {
  const Eigen::Vector3i v0 = map.voxel_of(Eigen::Vector3d(start_m.x(), start_m.y(), z));
  if (!passable(v0)) return std::nullopt;
  const double res = map.resolution_m();
  const Eigen::Vector3d s = map.center_of(v0);
  const Eigen::Vector2d d(target.x() - s.x(), target.y() - s.y());
  const double len = d.norm() - stop_short_m;
  if (!(d.norm() > 0.0) || len <= 0.0) return v0;
  const Eigen::Vector2d u = d / d.norm();
  const Eigen::Vector2d a((s.x() - map.origin_m().x()) / res, (s.y() - map.origin_m().y()) / res);
  const Eigen::Vector2d b = a + u * (len / res);
  struct Crossed {
    double t;
    Eigen::Vector3i v;
  };
  std::vector<Crossed> crossed;
  const int x0 = static_cast<int>(std::floor(std::min(a.x(), b.x()))) - 1;
  const int x1 = static_cast<int>(std::floor(std::max(a.x(), b.x()))) + 1;
  const int y0 = static_cast<int>(std::floor(std::min(a.y(), b.y()))) - 1;
  const int y1 = static_cast<int>(std::floor(std::max(a.y(), b.y()))) + 1;
  const double t_len = len / res;
  for (int i = x0; i <= x1; ++i) {
    for (int j = y0; j <= y1; ++j) {
      double lo = 0.0, hi = t_len;
      const double o[2] = {a.x(), a.y()};
      const double dir[2] = {u.x(), u.y()};
      const double mn[2] = {static_cast<double>(i), static_cast<double>(j)};
      bool ok = true;
      for (int k = 0; k < 2 && ok; ++k) {
        if (std::abs(dir[k]) < 1e-15) {
          ok = o[k] > mn[k] && o[k] < mn[k] + 1.0;
          continue;
        }
        double ta = (mn[k] - o[k]) / dir[k];
        double tb = (mn[k] + 1.0 - o[k]) / dir[k];
        if (ta > tb) std::swap(ta, tb);
        lo = std::max(lo, ta);
        hi = std::min(hi, tb);
        ok = hi - lo > 1e-9;
      }
      if (ok) crossed.push_back({lo, Eigen::Vector3i(i, j, v0.z())});
    }
  }
  std::sort(crossed.begin(), crossed.end(),
            [](const Crossed& p, const Crossed& q) { return p.t < q.t; });
  Eigen::Vector3i last = v0;
  for (const Crossed& c : crossed) {
    if (c.v == v0) continue;
    if (!passable(c.v)) break;
    const Eigen::Vector3d cc = map.center_of(c.v);
    if ((cc.x() - s.x()) * u.x() + (cc.y() - s.y()) * u.y() <= len) last = c.v;
  }
  return last;
}

// ---- fixtures

inline std::vector<float> unit(size_t dim, size_t k) {
  std::vector<float> v(dim, 0.0f);
  if (k < v.size()) v[k] = 1.0f;
  return v;
}
// cos(theta) e_a + sin(theta) e_b.
inline std::vector<float> mix(size_t dim, size_t a, size_t b, double theta) {
  std::vector<float> v(dim, 0.0f);
  if (a < v.size() && b < v.size()) {
    v[a] = static_cast<float>(std::cos(theta));
    v[b] = static_cast<float>(std::sin(theta));
  }
  return v;
}

inline clip::PatchEmbeddings make_patches(uint32_t rows, uint32_t cols, uint32_t dim,
                                          uint32_t width, uint32_t height,
                                          const std::vector<std::vector<float>>& per_patch,
                                          const std::string& model = "test-model") {
  clip::PatchEmbeddings p;
  p.model_id = model;
  p.feature_type = "test";
  p.rows = rows;
  p.cols = cols;
  p.dim = dim;
  p.image_width = width;
  p.image_height = height;
  p.crop = clip::CropRect{0.0f, 0.0f, static_cast<float>(width), static_cast<float>(height)};
  p.global = unit(dim, 0);
  for (uint32_t i = 0; i < rows * cols; ++i) {
    const std::vector<float>& e = per_patch[per_patch.size() == 1 ? 0 : i];
    p.patches.insert(p.patches.end(), e.begin(), e.end());
  }
  return p;
}

}  // namespace sage::semantics::testing
