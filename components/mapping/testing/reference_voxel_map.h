// Test-only oracles and fixtures for VoxelMap (used by the mapping tests, mapping_microbench
// and sage-bench-mapping; not part of sage_mapping):
//   - render_depth(): analytic depth images of a box room with solid boxes inside,
//   - ReferenceMap::integrate(): brute-force projective TSDF with VoxelMap's per-frame rule
//     that, per ray, tests every voxel of the ray's bounding box against the segment (no
//     traversal),
//   - brute_force_esdf(): O(voxels x occupied) distance to the nearest OCCUPIED centre.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "components/common/frames.h"
#include "components/common/image.h"
#include "components/mapping/voxel_map.h"

namespace sage::mapping::testing {

struct Box {
  Eigen::Vector3d min;
  Eigen::Vector3d max;
};

// Scene: the camera is inside `room` (walls, floor, ceiling) which contains solid boxes.
struct Scene {
  std::optional<Box> room;
  std::vector<Box> solids;
};

// Ray parameter of the first hit of o + t d (t > 0) with the scene; +inf if none.
inline double first_hit(const Scene& scene, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  double best = std::numeric_limits<double>::infinity();
  if (scene.room) {
    for (int a = 0; a < 3; ++a) {
      if (d[a] > 1e-12) best = std::min(best, (scene.room->max[a] - o[a]) / d[a]);
      if (d[a] < -1e-12) best = std::min(best, (scene.room->min[a] - o[a]) / d[a]);
    }
  }
  for (const Box& b : scene.solids) {
    double t0 = 0.0;
    double t1 = std::numeric_limits<double>::infinity();
    bool hit = true;
    for (int a = 0; a < 3 && hit; ++a) {
      if (std::abs(d[a]) < 1e-12) {
        hit = o[a] > b.min[a] && o[a] < b.max[a];
        continue;
      }
      double ta = (b.min[a] - o[a]) / d[a];
      double tb = (b.max[a] - o[a]) / d[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
      hit = t0 <= t1;
    }
    if (hit && t0 > 0.0) best = std::min(best, t0);
  }
  return best;
}

// 32FC1 depth (z along the optical axis) of the scene; NaN where nothing is hit.
inline common::Image render_depth(const Scene& scene, const common::PinholeIntrinsics& K,
                                  const Eigen::Isometry3d& T_world_camera) {
  common::Image img =
      common::Image::create(static_cast<uint32_t>(K.width), static_cast<uint32_t>(K.height),
                            common::Encoding::kDepth32FC1);
  const Eigen::Vector3d o = T_world_camera.translation();
  for (int v = 0; v < K.height; ++v) {
    for (int u = 0; u < K.width; ++u) {
      // Optical ray with z = 1, so the hit parameter is the depth.
      const Eigen::Vector3d r((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
      const double t = first_hit(scene, o, T_world_camera.linear() * r);
      img.set<float>(
          static_cast<uint32_t>(u), static_cast<uint32_t>(v),
          std::isfinite(t) ? static_cast<float>(t) : std::numeric_limits<float>::quiet_NaN());
    }
  }
  return img;
}

// 16UC1 (mm, rounded; 0 for no return or beyond 65.535 m) from a 32FC1 image.
inline common::Image to_16uc1(const common::Image& f32) {
  common::Image img = common::Image::create(f32.width, f32.height, common::Encoding::kDepth16UC1);
  for (uint32_t v = 0; v < f32.height; ++v) {
    for (uint32_t u = 0; u < f32.width; ++u) {
      const float m = f32.at<float>(u, v);
      uint16_t mm = 0;
      if (std::isfinite(m) && m > 0.0f && m < 65.5f) {
        mm = static_cast<uint16_t>(std::lround(static_cast<double>(m) * 1000.0));
      }
      img.set<uint16_t>(u, v, mm);
    }
  }
  return img;
}

// Brute-force TSDF with VoxelMap's per-frame rule (see voxel_map.h), in double precision
// and without traversal: per ray (same coarse-to-fine pixel order), every voxel of the ray's
// bounding box is slab-tested against the segment [camera, end]; the voxels crossed with positive
// length are sorted far-to-near by their entry parameter and then given the frame rule (band: first
// band observation wins and replaces a free one; free: only unobserved voxels, and with
// early_ray_termination the ray stops, inside its level's stop radius, at a voxel another ray's
// free part cleared). After the frame each observed voxel fuses its observation in float, like
// VoxelMap.
class ReferenceMap {
 public:
  explicit ReferenceMap(const VoxelMap& layout)
      : cfg_(layout.config()), dims_(layout.dims()), origin_(layout.origin_m()) {
    const size_t n = layout.voxel_count();
    tsdf.assign(n, static_cast<float>(layout.truncation_m()));
    weight.assign(n, 0.0f);
    kind_.assign(n, kNone);
    obs_sdf_.assign(n, 0.0);
    obs_w_.assign(n, 0.0f);
  }

  void integrate(const common::Image& depth32, const common::PinholeIntrinsics& K,
                 const Eigen::Isometry3d& T) {
    const double trunc = cfg_.truncation_voxels * cfg_.resolution_m;
    const Eigen::Vector3d o = T.translation();
    std::fill(kind_.begin(), kind_.end(), kNone);
    observed_.clear();
    for (const Pixel& p : ray_order(K)) {
      const float m = depth32.at<float>(static_cast<uint32_t>(p.u), static_cast<uint32_t>(p.v));
      if (!std::isfinite(m) || m <= 0.0f) continue;
      const double z = static_cast<double>(m);
      const Eigen::Vector3d r((p.u - K.cx) / K.fx, (p.v - K.cy) / K.fy, 1.0);
      const double range = z * r.norm();
      if (range < cfg_.min_ray_length_m) continue;
      const Eigen::Vector3d dir = T.linear() * r.normalized();
      if (range > cfg_.max_ray_length_m) {
        const double zc = cfg_.max_ray_length_m / r.norm();
        ray(o, dir, cfg_.max_ray_length_m, 0.0, false, static_cast<float>(1.0 / (zc * zc)), trunc,
            p.stop_radius_m);
      } else {
        ray(o, dir, range + trunc, range, true, static_cast<float>(1.0 / (z * z)), trunc,
            p.stop_radius_m);
      }
    }
    for (size_t idx : observed_) {
      const float W = weight[idx];
      const float w = obs_w_[idx];
      const float Wn = W + w;
      tsdf[idx] = (tsdf[idx] * W + static_cast<float>(obs_sdf_[idx]) * w) / Wn;
      weight[idx] = std::min(Wn, static_cast<float>(cfg_.max_weight));
    }
  }

  std::vector<float> tsdf;
  std::vector<float> weight;

 private:
  enum Kind : uint8_t { kNone = 0, kBand = 1, kFree = 2 };

  struct Pixel {
    int u, v;
    double stop_radius_m;
  };
  // Used pixels in VoxelMap's order, re-derived here: lattices of used-pixel indices
  // (i, j) = (u, v) / stride, squares L_k (i, j multiples of 2^k, k <= top, the first with
  // stride x 2^top >= 64 px) and checkerboards Q_k = L_k + (L_k + (2^(k-1), 2^(k-1))), in
  // the order L_top, Q_top \ L_top, L_top-1 \ Q_top, ..., L_0 \ Q_1, row-major inside each.
  // A pixel may stop inside 0.42 x res x min(fx, fy) / (covering radius of the union of
  // the lattices before it, px): 2^k / sqrt(2) x stride before Q_k \ L_k, 2^k x stride
  // before L_k \ Q_(k+1); L_top never stops.
  std::vector<Pixel> ray_order(const common::PinholeIntrinsics& K) const {
    const int s = cfg_.pixel_stride;
    int top = 0;
    while ((s << top) < 64) ++top;
    const int cols = (K.width + s - 1) / s;
    const int rows = (K.height + s - 1) / s;
    std::vector<bool> done(static_cast<size_t>(cols) * static_cast<size_t>(rows), false);
    std::vector<Pixel> out;
    auto take = [&](int i, int j, double cover_px) {
      const size_t idx =
          static_cast<size_t>(j) * static_cast<size_t>(cols) + static_cast<size_t>(i);
      if (done[idx]) return;
      done[idx] = true;
      const double radius = (cover_px == 0.0 || !cfg_.early_ray_termination)
                                ? 0.0
                                : 0.42 * cfg_.resolution_m * std::min(K.fx, K.fy) / (cover_px * s);
      out.push_back({i * s, j * s, radius});
    };
    const int ns = 1 << top;
    for (int j = 0; j < rows; j += ns) {
      for (int i = 0; i < cols; i += ns) take(i, j, 0.0);
    }
    for (int k = top; k >= 1; --k) {
      const int sp = 1 << k;
      const int h = sp / 2;
      // Q_k \ L_k: the centres of L_k's cells.
      for (int j = h; j < rows; j += sp) {
        for (int i = h; i < cols; i += sp) take(i, j, sp / std::sqrt(2.0));
      }
      // L_(k-1) \ Q_k: what is left of the half-spacing square lattice.
      for (int j = 0; j < rows; j += h) {
        for (int i = 0; i < cols; i += h) take(i, j, static_cast<double>(h));
      }
    }
    return out;
  }

  void ray(const Eigen::Vector3d& o, const Eigen::Vector3d& dir, double end_m, double range,
           bool surface, float base_w, double trunc, double stop_radius_m) {
    const double res = cfg_.resolution_m;
    const Eigen::Vector3d e = o + dir * end_m;
    Eigen::Vector3i lo, hi;
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max(0, static_cast<int>(std::floor((std::min(o[a], e[a]) - origin_[a]) / res)));
      hi[a] = std::min(dims_[a] - 1,
                       static_cast<int>(std::floor((std::max(o[a], e[a]) - origin_[a]) / res)));
    }
    struct Crossed {
      double t_enter;
      size_t idx;
      double sdf;
      double proj;  // projection of the centre onto the ray, m
    };
    std::vector<Crossed> crossed;
    for (int k = lo.z(); k <= hi.z(); ++k) {
      for (int j = lo.y(); j <= hi.y(); ++j) {
        for (int i = lo.x(); i <= hi.x(); ++i) {
          const Eigen::Vector3d bmin = origin_ + Eigen::Vector3d(i, j, k) * res;
          double t0 = 0.0;
          double t1 = end_m;
          for (int a = 0; a < 3; ++a) {
            if (std::abs(dir[a]) < 1e-15) {
              if (o[a] < bmin[a] || o[a] >= bmin[a] + res) t1 = -1.0;
              continue;
            }
            double ta = (bmin[a] - o[a]) / dir[a];
            double tb = (bmin[a] + res - o[a]) / dir[a];
            if (ta > tb) std::swap(ta, tb);
            t0 = std::max(t0, ta);
            t1 = std::min(t1, tb);
          }
          if (t1 - t0 <= 1e-9) continue;
          const Eigen::Vector3d c = bmin + Eigen::Vector3d::Constant(0.5 * res);
          const size_t idx = static_cast<size_t>(i) +
                             static_cast<size_t>(dims_.x()) *
                                 (static_cast<size_t>(j) +
                                  static_cast<size_t>(dims_.y()) * static_cast<size_t>(k));
          const double proj = (c - o).dot(dir);
          const double sdf = surface ? std::min(trunc, range - proj) : trunc;
          crossed.push_back({t0, idx, sdf, proj});
        }
      }
    }
    std::sort(crossed.begin(), crossed.end(),
              [](const Crossed& a, const Crossed& b) { return a.t_enter > b.t_enter; });
    for (const Crossed& c : crossed) {
      if (c.sdf < trunc) {  // band
        double f = 1.0;
        if (c.sdf < 0.0) f = 1.0 + c.sdf / trunc;
        const float w = static_cast<float>(static_cast<double>(base_w) * f);
        if (!(w > 0.0f) || kind_[c.idx] == kBand) continue;
        if (kind_[c.idx] == kNone) observed_.push_back(c.idx);
        kind_[c.idx] = kBand;
        obs_sdf_[c.idx] = c.sdf;
        obs_w_[c.idx] = w;
      } else {  // free
        if (kind_[c.idx] == kFree && c.proj < stop_radius_m) break;
        if (kind_[c.idx] != kNone) continue;
        observed_.push_back(c.idx);
        kind_[c.idx] = kFree;
        obs_sdf_[c.idx] = trunc;
        obs_w_[c.idx] = base_w;
      }
    }
  }

  VoxelMapConfig cfg_;
  Eigen::Vector3i dims_;
  Eigen::Vector3d origin_;
  std::vector<uint8_t> kind_;  // this frame's observation kind per voxel
  std::vector<double> obs_sdf_;
  std::vector<float> obs_w_;
  std::vector<size_t> observed_;  // first-observation order
};

// min(distance between centres to the nearest OCCUPIED voxel, esdf_max_distance_m), for
// every voxel, by exhaustive search.
inline std::vector<float> brute_force_esdf(const VoxelMap& map) {
  std::vector<Eigen::Vector3i> occ;
  for (size_t i = 0; i < map.voxel_count(); ++i) {
    if (map.state_data()[i] == static_cast<uint8_t>(VoxelState::kOccupied)) {
      occ.push_back(map.voxel_of_index(i));
    }
  }
  const double dmax = map.config().esdf_max_distance_m;
  std::vector<float> out(map.voxel_count());
  for (size_t i = 0; i < map.voxel_count(); ++i) {
    const Eigen::Vector3i v = map.voxel_of_index(i);
    int64_t best = std::numeric_limits<int64_t>::max();
    for (const Eigen::Vector3i& q : occ) {
      const Eigen::Matrix<int64_t, 3, 1> dd = (q - v).cast<int64_t>();
      best = std::min(best, dd.squaredNorm());
    }
    const double d =
        best == std::numeric_limits<int64_t>::max()
            ? dmax
            : std::min(dmax, std::sqrt(static_cast<double>(best)) * map.resolution_m());
    out[i] = static_cast<float>(d);
  }
  return out;
}

}  // namespace sage::mapping::testing
