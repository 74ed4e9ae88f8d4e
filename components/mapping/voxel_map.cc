#include "components/mapping/voxel_map.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include "components/common/config.h"

namespace sage::mapping {

using common::Error;
using common::Result;
using common::Status;
using Eigen::Vector3d;
using Eigen::Vector3i;

void declare_config(VoxelMapConfig& c, common::ConfigDeclarer& d) {
  d.name("VoxelMapConfig");
  d.field("resolution_m", c.resolution_m, "m").in_range(0.01, 2.0);
  d.field("box_min_m", c.box_min_m, "m");
  d.field("box_max_m", c.box_max_m, "m");
  d.field("truncation_voxels", c.truncation_voxels, "voxels").in_range(0.5, 20.0);
  d.field("max_ray_length_m", c.max_ray_length_m, "m").greater_than(0.0);
  d.field("min_ray_length_m", c.min_ray_length_m, "m").at_least(0.0);
  d.field("pixel_stride", c.pixel_stride, "px").in_range(1, 64);
  d.field("max_weight", c.max_weight, "1/m^2").greater_than(0.0);
  d.field("min_known_weight", c.min_known_weight, "1/m^2").greater_than(0.0);
  d.field("occupied_sdf_voxels", c.occupied_sdf_voxels, "voxels").in_range(-20.0, 20.0);
  d.field("esdf_max_distance_m", c.esdf_max_distance_m, "m").greater_than(0.0);
  d.field("early_ray_termination", c.early_ray_termination);
  d.field("esdf_box_faces_are_obstacles", c.esdf_box_faces_are_obstacles);
  d.check((c.box_min_m.array() < c.box_max_m.array()).all(), "box_min_m must be < box_max_m");
  d.check(c.min_ray_length_m < c.max_ray_length_m, "min_ray_length_m must be < max_ray_length_m");
  d.check(c.min_known_weight < c.max_weight, "min_known_weight must be < max_weight");
}

std::string_view to_string(VoxelState s) {
  switch (s) {
    case VoxelState::kUnknown:
      return "UNKNOWN";
    case VoxelState::kFree:
      return "FREE";
    case VoxelState::kOccupied:
      return "OCCUPIED";
  }
  return "?";
}

int64_t VoxelBox::voxel_count() const {
  if (empty()) return 0;
  const Eigen::Matrix<int64_t, 3, 1> s = (max - min).cast<int64_t>().array() + 1;
  return s.x() * s.y() * s.z();
}

Result<VoxelMap> VoxelMap::create(const VoxelMapConfig& config) {
  if (common::Status s = common::validate(config); !s.ok()) {
    return Error{"VoxelMapConfig: " + s.error().message};
  }
  const Vector3d extent = (config.box_max_m - config.box_min_m) / config.resolution_m;
  const Vector3d n = (extent.array() - 1e-9).ceil().max(1.0);
  if (n.prod() >= 2147483648.0) {
    return Error{"VoxelMapConfig: task box " + common::to_string(config.box_min_m) + " - " +
                 common::to_string(config.box_max_m) + " at " +
                 std::to_string(config.resolution_m) + " m needs too many voxels"};
  }
  return VoxelMap(config);
}

VoxelMap::VoxelMap(const VoxelMapConfig& config) : config_(config) {
  const double res = config_.resolution_m;
  const Vector3d extent = (config_.box_max_m - config_.box_min_m) / res;
  dims_ = (extent.array() - 1e-9).ceil().max(1.0).cast<int>();
  origin_ = config_.box_min_m;
  inv_res_ = 1.0 / res;
  truncation_m_ = config_.truncation_voxels * res;
  voxel_volume_m3_ = res * res * res;
  occupied_sdf_m_ = static_cast<float>(config_.occupied_sdf_voxels * res);
  min_known_weight_ = static_cast<float>(config_.min_known_weight);
  const size_t n = static_cast<size_t>(dims_.x()) * static_cast<size_t>(dims_.y()) *
                   static_cast<size_t>(dims_.z());
  tsdf_.assign(n, static_cast<float>(truncation_m_));
  weight_.assign(n, 0.0f);
  state_.assign(n, static_cast<uint8_t>(VoxelState::kUnknown));
  esdf_.assign(n, static_cast<float>(config_.esdf_max_distance_m));
  if (config_.esdf_box_faces_are_obstacles) {
    for (int k = 0; k < dims_.z(); ++k) {
      for (int j = 0; j < dims_.y(); ++j) {
        for (int i = 0; i < dims_.x(); ++i) {
          const Vector3i v(i, j, k);
          esdf_[linear_index(v)] = std::min(esdf_[linear_index(v)], face_distance(v));
        }
      }
    }
  }
}

float VoxelMap::face_distance(const Vector3i& v) const {
  const Vector3d c = center_of(v);
  const Vector3d lo = c - config_.box_min_m;
  const Vector3d hi = config_.box_max_m - c;
  return static_cast<float>(std::max(0.0, std::min(lo.minCoeff(), hi.minCoeff())));
}

bool VoxelMap::is_in_box(const Vector3d& p_world) const {
  if (!common::is_finite(p_world)) return false;
  return is_in_box(voxel_of(p_world));
}

Vector3i VoxelMap::voxel_of(const Vector3d& p_world) const {
  const Vector3d g = ((p_world - origin_) * inv_res_).array().floor();
  const Vector3d lim = Vector3d::Constant(1e9);
  return g.cwiseMax(-lim).cwiseMin(lim).cast<int>();
}

Vector3d VoxelMap::center_of(const Vector3i& voxel) const {
  return origin_ + (voxel.cast<double>().array() + 0.5).matrix() * config_.resolution_m;
}

Vector3i VoxelMap::voxel_of_index(size_t index) const {
  const size_t nx = static_cast<size_t>(dims_.x());
  const size_t ny = static_cast<size_t>(dims_.y());
  return Vector3i(static_cast<int>(index % nx), static_cast<int>((index / nx) % ny),
                  static_cast<int>(index / (nx * ny)));
}

VoxelState VoxelMap::state(const Vector3i& voxel) const {
  if (!is_in_box(voxel)) return VoxelState::kUnknown;
  return static_cast<VoxelState>(state_[linear_index(voxel)]);
}

VoxelState VoxelMap::classify(float tsdf_m, float weight) const {
  if (weight < min_known_weight_) return VoxelState::kUnknown;
  return tsdf_m < occupied_sdf_m_ ? VoxelState::kOccupied : VoxelState::kFree;
}

namespace {

// Ray order (see prepare_rays): the coarsest square lattice of used pixels has a spacing of
// at least this (px); its rays never stop early.
constexpr int kCoarsestRaySpacingPx = 64;
// Rays cross every voxel whose inscribed sphere (radius 0.5 voxel) they pass; a lattice of
// rays whose covering radius is below 0.5 voxel at distance r therefore crosses every voxel
// there. With margin, rays may stop where the lattice before them has a covering radius
// below this (voxels):
constexpr double kRayCoverRadiusVoxels = 0.42;

// Largest k <= top with 2^k dividing both i and j.
int lattice_level(int i, int j, int top) {
  int k = 0;
  while (k < top && ((i | j) & (1 << k)) == 0) ++k;
  return k;
}

Status check_pose(const Eigen::Isometry3d& T) {
  if (!T.matrix().allFinite()) return Error{"T_world_camera is not finite"};
  const Eigen::Matrix3d R = T.linear();
  const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (ortho > 1e-6 || R.determinant() < 0.0) {
    return Error{"T_world_camera rotation is not a proper rotation (|R^T R - I| = " +
                 std::to_string(ortho) + ")"};
  }
  return common::ok_status();
}

}  // namespace

Result<VoxelBox> VoxelMap::integrate_depth(const common::Image& depth,
                                           const common::PinholeIntrinsics& K,
                                           const Eigen::Isometry3d& T_world_camera) {
  // ---- validate everything before writing anything
  const bool is16 = depth.encoding == common::Encoding::kDepth16UC1;
  const bool is32 = depth.encoding == common::Encoding::kDepth32FC1;
  if (!is16 && !is32) {
    return Error{"integrate_depth: unsupported encoding '" +
                 std::string(common::to_string(depth.encoding)) + "' (need 16UC1 or 32FC1)"};
  }
  if (Status s = depth.validate(); !s.ok()) {
    return Error{"integrate_depth: invalid image: " + s.error().message};
  }
  if (Status s = K.validate(); !s.ok()) {
    return Error{"integrate_depth: invalid intrinsics: " + s.error().message};
  }
  if (depth.width != static_cast<uint32_t>(K.width) ||
      depth.height != static_cast<uint32_t>(K.height)) {
    return Error{"integrate_depth: image " + std::to_string(depth.width) + "x" +
                 std::to_string(depth.height) + " does not match intrinsics " +
                 std::to_string(K.width) + "x" + std::to_string(K.height)};
  }
  if (Status s = check_pose(T_world_camera); !s.ok()) {
    return Error{"integrate_depth: " + s.error().message};
  }

  // ---- integrate
  prepare_rays(K, config_.pixel_stride);
  begin_frame();
  const Eigen::Matrix3f R = T_world_camera.linear().cast<float>();
  const Vector3d go_d = (T_world_camera.translation() - origin_) * inv_res_;
  const float go[3] = {static_cast<float>(go_d.x()), static_cast<float>(go_d.y()),
                       static_cast<float>(go_d.z())};
  const float inv_res = static_cast<float>(inv_res_);
  const float max_len = static_cast<float>(config_.max_ray_length_m);
  const float min_len = static_cast<float>(config_.min_ray_length_m);
  const float trunc_vox = static_cast<float>(config_.truncation_voxels);
  const uint8_t* pixels = depth.data.data();
  const size_t step = depth.step;
  VoxelBox box;
  for (const CachedRay& r : ray_cache_.rays) {
    const uint8_t* px = pixels + static_cast<size_t>(r.v) * step;
    float z = 0.0f;
    if (is16) {
      uint16_t mm = 0;
      std::memcpy(&mm, px + static_cast<size_t>(r.u) * 2, 2);
      if (mm == 0) continue;
      z = static_cast<float>(mm) / 1000.0f;  // correctly rounded, as 32FC1 would hold it
    } else {
      std::memcpy(&z, px + static_cast<size_t>(r.u) * 4, 4);
      if (!std::isfinite(z) || z <= 0.0f) continue;
    }
    const float range = z * r.norm;
    if (range < min_len) continue;
    const float dir[3] = {R(0, 0) * r.x + R(0, 1) * r.y + R(0, 2) * r.z,
                          R(1, 0) * r.x + R(1, 1) * r.y + R(1, 2) * r.z,
                          R(2, 0) * r.x + R(2, 1) * r.y + R(2, 2) * r.z};
    if (range > max_len) {
      const float z_clip = max_len / r.norm;
      integrate_ray(go, dir, max_len * inv_res, max_len * inv_res, false, 1.0f / (z_clip * z_clip),
                    r.stop_radius_vox, box);
    } else {
      const float range_vox = range * inv_res;
      integrate_ray(go, dir, range_vox + trunc_vox, range_vox, true, 1.0f / (z * z),
                    r.stop_radius_vox, box);
    }
  }
  fuse_frame();
  accumulated_.expand(box);
  esdf_pending_.expand(box);
  return box;
}

void VoxelMap::prepare_rays(const common::PinholeIntrinsics& K, int stride) {
  RayCache& c = ray_cache_;
  if (c.width == K.width && c.height == K.height && c.stride == stride && c.fx == K.fx &&
      c.fy == K.fy && c.cx == K.cx && c.cy == K.cy) {
    return;
  }
  c.width = K.width;
  c.height = K.height;
  c.stride = stride;
  c.fx = K.fx;
  c.fy = K.fy;
  c.cx = K.cx;
  c.cy = K.cy;
  c.rays.clear();
  // Lattices of used pixels (i, j) = (u, v) / stride: squares L_k = {i, j multiples of 2^k}
  // and checkerboards Q_k = L_k + (L_k + (2^(k-1), 2^(k-1))). Rays go coarse to fine,
  // L_top, Q_top, L_top-1, ..., Q_1, L_0, each pixel once, row-major inside a rank:
  //   rank 2 top         L_top              never stops early;
  //   rank 2k + 1        Q_(k+1) \ L_(k+1)  L_(k+1) before it, covering radius 2^(k+1)/sqrt 2;
  //   rank 2k            L_k \ Q_(k+1)      Q_(k+1) before it, covering radius 2^k.
  // (covering radii in used pixels). A ray may stop where the lattice before it is dense:
  // distance (voxels) below kRayCoverRadiusVoxels x f / (covering radius x stride).
  int top = 0;
  while ((stride << top) < kCoarsestRaySpacingPx) ++top;
  const int cols = (K.width + stride - 1) / stride;
  const int rows = (K.height + stride - 1) / stride;
  const double f_min = std::min(K.fx, K.fy);
  std::vector<std::vector<CachedRay>> by_rank(static_cast<size_t>(2 * top + 1));
  for (int j = 0; j < rows; ++j) {
    for (int i = 0; i < cols; ++i) {
      const int k = lattice_level(i, j, top);
      int rank = 2 * top;
      double cover_px = 0.0;  // covering radius of the lattice before this ray
      if (k < top) {
        const bool odd_odd = ((i >> k) & 1) && ((j >> k) & 1);
        rank = odd_odd ? 2 * k + 1 : 2 * k;
        cover_px = odd_odd ? std::ldexp(1.0, k + 1) / std::sqrt(2.0) : std::ldexp(1.0, k);
      }
      const double radius = (cover_px == 0.0 || !config_.early_ray_termination)
                                ? 0.0
                                : kRayCoverRadiusVoxels * f_min / (cover_px * stride);
      const int u = i * stride;
      const int v = j * stride;
      const Vector3d r((static_cast<double>(u) - K.cx) / K.fx,
                       (static_cast<double>(v) - K.cy) / K.fy, 1.0);
      const double n = r.norm();
      by_rank[static_cast<size_t>(rank)].push_back(CachedRay{
          static_cast<uint32_t>(u), static_cast<uint32_t>(v), static_cast<float>(r.x() / n),
          static_cast<float>(r.y() / n), static_cast<float>(r.z() / n), static_cast<float>(n),
          static_cast<float>(radius)});
    }
  }
  for (auto it = by_rank.rbegin(); it != by_rank.rend(); ++it) {
    c.rays.insert(c.rays.end(), it->begin(), it->end());
  }
}

void VoxelMap::begin_frame() {
  if (frame_tag_.empty()) {
    frame_tag_.assign(tsdf_.size(), 0);
    frame_obs_.resize(tsdf_.size());
  }
  if (band_tag_ >= 254) {  // 2 .. 255 used: start over
    std::fill(frame_tag_.begin(), frame_tag_.end(), uint8_t{0});
    band_tag_ = 0;
  }
  band_tag_ = static_cast<uint8_t>(band_tag_ + 2);  // tags 0 and 1 never belong to a frame
  touched_count_ = 0;
}

void VoxelMap::integrate_ray(const float go[3], const float dir[3], float end_vox, float range_vox,
                             bool surface, float base_weight, float stop_radius_vox,
                             VoxelBox& box) {
  // Traversal p(s) = ge + d s, s in [0, end_vox] voxels, from the far end (ge) back to the
  // camera (d = -dir), clipped to the grid [0, n).
  float ge[3];
  float d[3];
  float inv_d[3];
  float s0 = 0.0f;
  float s1 = end_vox;
  for (int a = 0; a < 3; ++a) {
    ge[a] = go[a] + dir[a] * end_vox;
    d[a] = -dir[a];
    const float n = static_cast<float>(dims_[a]);
    if (std::abs(d[a]) < 1e-7f) {
      if (!(ge[a] >= 0.0f && ge[a] < n)) return;
      d[a] = 0.0f;
      inv_d[a] = 0.0f;
      continue;
    }
    inv_d[a] = 1.0f / d[a];
    float sa = -ge[a] * inv_d[a];
    float sb = (n - ge[a]) * inv_d[a];
    if (sa > sb) std::swap(sa, sb);
    s0 = std::max(s0, sa);
    s1 = std::min(s1, sb);
  }
  if (!(s0 < s1)) return;

  // Room for every voxel this ray can add (at most one per voxel crossed).
  const size_t max_new = static_cast<size_t>(3.0f * (s1 - s0)) + 4;
  if (touched_count_ + max_new > touched_.size()) {
    touched_.resize(std::max(touched_.size() * 2, touched_count_ + max_new));
  }

  int ix[3];
  int step[3];
  float t_max[3];
  float t_delta[3];
  const int64_t strides[3] = {1, dims_.x(), static_cast<int64_t>(dims_.x()) * dims_.y()};
  int64_t lin = 0;
  float proj = 0.0f;  // projection of the current voxel centre onto the ray, voxels
  for (int a = 0; a < 3; ++a) {
    const float p = ge[a] + d[a] * s0;  // >= 0 up to rounding: truncation is floor
    ix[a] = std::clamp(static_cast<int>(p), 0, dims_[a] - 1);
    if (d[a] > 0.0f) {
      step[a] = 1;
      t_max[a] = (static_cast<float>(ix[a] + 1) - ge[a]) * inv_d[a];
      t_delta[a] = inv_d[a];
    } else if (d[a] < 0.0f) {
      step[a] = -1;
      t_max[a] = (static_cast<float>(ix[a]) - ge[a]) * inv_d[a];
      t_delta[a] = -inv_d[a];
    } else {
      step[a] = 0;
      t_max[a] = std::numeric_limits<float>::infinity();
      t_delta[a] = 0.0f;
    }
    lin += ix[a] * strides[a];
    proj += (static_cast<float>(ix[a]) + 0.5f - go[a]) * dir[a];
  }

  // Locals only inside the loops, one scalar per axis so the state stays in registers.
  const float res = static_cast<float>(config_.resolution_m);
  const float trunc = static_cast<float>(config_.truncation_voxels);
  const float trunc_m = static_cast<float>(truncation_m_);
  const float inv_trunc = 1.0f / trunc;
  const uint8_t band_tag = band_tag_;
  const uint8_t free_tag = static_cast<uint8_t>(band_tag_ + 1);
  const unsigned nx = static_cast<unsigned>(dims_.x());
  const unsigned ny = static_cast<unsigned>(dims_.y());
  const unsigned nz = static_cast<unsigned>(dims_.z());
  int x = ix[0], y = ix[1], z = ix[2];
  const int sx = step[0], sy = step[1], sz = step[2];
  float tmx = t_max[0], tmy = t_max[1], tmz = t_max[2];
  const float tdx = t_delta[0], tdy = t_delta[1], tdz = t_delta[2];
  const int64_t lsx = step[0] * strides[0], lsy = step[1] * strides[1], lsz = step[2] * strides[2];
  // Each step toward the camera lowers the projection by |dir_a|.
  const float psx = std::abs(dir[0]), psy = std::abs(dir[1]), psz = std::abs(dir[2]);
  uint8_t* tags = frame_tag_.data();
  FrameObservation* obs = frame_obs_.data();
  uint32_t* touched = touched_.data();
  size_t count = touched_count_;
  bool any = false;
  int fx = 0, fy = 0, fz = 0, lx = 0, ly = 0, lz = 0;  // first and last voxel written

// Moves to the next voxel toward the camera (Amanatides-Woo, branch-free axis choice);
// leaves the enclosing loop at the end of the segment or of the grid.
#define SAGE_MAPPING_ADVANCE()                                                \
  {                                                                           \
    const bool bx = tmx < tmy && tmx < tmz;                                   \
    const bool by = !bx && tmy < tmz;                                         \
    const bool bz = !bx && !by;                                               \
    const float tmin = bx ? tmx : (by ? tmy : tmz);                           \
    if (tmin > s1) break;                                                     \
    x += bx ? sx : 0;                                                         \
    y += by ? sy : 0;                                                         \
    z += bz ? sz : 0;                                                         \
    if ((static_cast<unsigned>(x) >= nx) | (static_cast<unsigned>(y) >= ny) | \
        (static_cast<unsigned>(z) >= nz)) {                                   \
      break;                                                                  \
    }                                                                         \
    tmx = bx ? tmx + tdx : tmx;                                               \
    tmy = by ? tmy + tdy : tmy;                                               \
    tmz = bz ? tmz + tdz : tmz;                                               \
    lin += bx ? lsx : (by ? lsy : lsz);                                       \
    proj -= bx ? psx : (by ? psy : psz);                                      \
  }
#define SAGE_MAPPING_WRITTEN() \
  {                            \
    if (!any) {                \
      any = true;              \
      fx = x;                  \
      fy = y;                  \
      fz = z;                  \
    }                          \
    lx = x;                    \
    ly = y;                    \
    lz = z;                    \
  }

  bool reached_free = true;
  if (surface) {
    // Band: sdf < truncation. The first band observation of the frame wins; it replaces a
    // free one.
    while (true) {
      const float sdf = range_vox - proj;
      if (sdf >= trunc) break;
      const uint8_t tag = tags[lin];
      if (tag != band_tag) {
        // Linear drop-off behind the surface, zero at -truncation.
        const float w = base_weight * std::min(1.0f, 1.0f + sdf * inv_trunc);
        if (w > 0.0f) {
          if (tag != free_tag) touched[count++] = static_cast<uint32_t>(lin);
          tags[lin] = band_tag;
          obs[lin] = FrameObservation{sdf * res, w};
          SAGE_MAPPING_WRITTEN();
        }
      }
      reached_free = false;  // stays false if the segment or the grid ends in the band
      SAGE_MAPPING_ADVANCE();
      reached_free = true;
    }
  }
  if (reached_free) {
    // Free part: sdf = truncation, only voxels without an observation this frame. Inside
    // the stop radius a voxel another ray cleared ends the ray.
    while (true) {
      const uint8_t tag = tags[lin];
      if (tag == free_tag) {
        if (proj < stop_radius_vox) break;
      } else if (tag != band_tag) {
        touched[count++] = static_cast<uint32_t>(lin);
        tags[lin] = free_tag;
        obs[lin] = FrameObservation{trunc_m, base_weight};
        SAGE_MAPPING_WRITTEN();
      }
      SAGE_MAPPING_ADVANCE();
    }
  }
#undef SAGE_MAPPING_ADVANCE
#undef SAGE_MAPPING_WRITTEN
  touched_count_ = count;
  if (any) {
    // Written voxels lie on a straight segment: its end voxels bound them.
    box.expand(Vector3i(fx, fy, fz));
    box.expand(Vector3i(lx, ly, lz));
  }
}

void VoxelMap::fuse_frame() {
  const float max_w = static_cast<float>(config_.max_weight);
  const float min_known = min_known_weight_;
  const float occ_sdf = occupied_sdf_m_;
  constexpr uint8_t kUnknown = static_cast<uint8_t>(VoxelState::kUnknown);
  constexpr uint8_t kFree = static_cast<uint8_t>(VoxelState::kFree);
  constexpr uint8_t kOccupied = static_cast<uint8_t>(VoxelState::kOccupied);
  float* tsdf = tsdf_.data();
  float* weight = weight_.data();
  uint8_t* state = state_.data();
  const FrameObservation* obs = frame_obs_.data();
  const uint8_t* locked = locked_.empty() ? nullptr : locked_.data();
  int64_t newly_known = 0;
  for (size_t i = 0; i < touched_count_; ++i) {
    const uint32_t lin = touched_[i];
    if (locked != nullptr && locked[lin] != 0) continue;  // keep-out: stays OCCUPIED
    const FrameObservation o = obs[lin];
    const float W = weight[lin];
    const float Wn = W + o.weight;
    const float d = (tsdf[lin] * W + o.sdf_m * o.weight) / Wn;
    const float Wc = std::min(Wn, max_w);
    tsdf[lin] = d;
    weight[lin] = Wc;
    // Same rule as classify().
    const uint8_t new_state = Wc < min_known ? kUnknown : (d < occ_sdf ? kOccupied : kFree);
    newly_known += (state[lin] == kUnknown) & (new_state != kUnknown);
    state[lin] = new_state;
  }
  known_count_ += newly_known;
  touched_count_ = 0;
}

namespace {

constexpr float kInf = 1e20f;

// Felzenszwalb-Huttenlocher 1-D squared distance transform of f (n samples, `stride`
// apart) into itself. Samples >= kInf are not sites.
void distance_transform_1d(float* f, int n, int64_t stride, std::vector<float>& in,
                           std::vector<int>& v, std::vector<double>& z) {
  in.resize(static_cast<size_t>(n));
  v.resize(static_cast<size_t>(n));
  z.resize(static_cast<size_t>(n) + 1);
  for (int q = 0; q < n; ++q) in[static_cast<size_t>(q)] = f[q * stride];
  int k = -1;
  for (int q = 0; q < n; ++q) {
    const double fq = static_cast<double>(in[static_cast<size_t>(q)]);
    if (fq >= static_cast<double>(kInf)) continue;
    if (k < 0) {
      k = 0;
      v[0] = q;
      z[0] = -std::numeric_limits<double>::infinity();
      z[1] = std::numeric_limits<double>::infinity();
      continue;
    }
    double s = 0.0;
    while (true) {
      const int p = v[static_cast<size_t>(k)];
      const double fp = static_cast<double>(in[static_cast<size_t>(p)]);
      s = ((fq + static_cast<double>(q) * q) - (fp + static_cast<double>(p) * p)) / (2.0 * (q - p));
      if (s > z[static_cast<size_t>(k)]) break;
      --k;
    }
    ++k;
    v[static_cast<size_t>(k)] = q;
    z[static_cast<size_t>(k)] = s;
    z[static_cast<size_t>(k) + 1] = std::numeric_limits<double>::infinity();
  }
  if (k < 0) {
    for (int q = 0; q < n; ++q) f[q * stride] = kInf;
    return;
  }
  int j = 0;
  for (int q = 0; q < n; ++q) {
    while (z[static_cast<size_t>(j) + 1] < q) ++j;
    const int p = v[static_cast<size_t>(j)];
    const double d =
        static_cast<double>(q - p) * (q - p) + static_cast<double>(in[static_cast<size_t>(p)]);
    f[q * stride] = static_cast<float>(d);
  }
}

VoxelBox grown(const VoxelBox& b, int margin, const Vector3i& dims) {
  VoxelBox g;
  g.min = (b.min.array() - margin).max(0);
  g.max = (b.max.array() + margin).min(dims.array() - 1);
  return g;
}

}  // namespace

void VoxelMap::set_voxel(const Eigen::Vector3i& voxel, float tsdf_m, float weight) {
  assert(is_in_box(voxel));
  const size_t lin = linear_index(voxel);
  if (!locked_.empty() && locked_[lin] != 0) return;  // keep-out: stays OCCUPIED
  const float t =
      std::clamp(tsdf_m, -static_cast<float>(truncation_m_), static_cast<float>(truncation_m_));
  const float w = std::clamp(weight, 0.0f, static_cast<float>(config_.max_weight));
  const bool was_known = state_[lin] != static_cast<uint8_t>(VoxelState::kUnknown);
  tsdf_[lin] = t;
  weight_[lin] = w;
  state_[lin] = static_cast<uint8_t>(classify(t, w));
  const bool is_known = state_[lin] != static_cast<uint8_t>(VoxelState::kUnknown);
  known_count_ += static_cast<int64_t>(is_known) - static_cast<int64_t>(was_known);
  accumulated_.expand(voxel);
  esdf_pending_.expand(voxel);
}

common::Result<int64_t> VoxelMap::set_keep_out(const std::vector<Eigen::AlignedBox3d>& boxes_m) {
  for (size_t k = 0; k < boxes_m.size(); ++k) {
    const auto& b = boxes_m[k];
    if (!b.min().allFinite() || !b.max().allFinite() ||
        !(b.min().array() < b.max().array()).all()) {
      return common::Error{"keep-out box " + std::to_string(k) +
                           ": needs finite corners with min < max on every axis"};
    }
  }
  // Unlock the previous set: its voxels become UNKNOWN, to be observed again.
  const std::vector<uint8_t> previous = std::move(locked_);
  locked_.clear();
  locked_count_ = 0;
  for (size_t i = 0; i < previous.size(); ++i) {
    if (previous[i] != 0) set_state(voxel_of_index(i), VoxelState::kUnknown);
  }
  if (boxes_m.empty()) return int64_t{0};
  locked_.assign(tsdf_.size(), 0);
  for (const auto& b : boxes_m) {
    // Voxels whose cell [origin + i res, origin + (i + 1) res) overlaps the box.
    const Eigen::Vector3d lo_f = (b.min() - origin_) * inv_res_;
    const Eigen::Vector3d hi_f = (b.max() - origin_) * inv_res_;
    Eigen::Vector3i lo, hi;
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max(0, static_cast<int>(std::floor(lo_f[a])));
      hi[a] = std::min(dims_[a] - 1, static_cast<int>(std::ceil(hi_f[a])) - 1);
    }
    for (int z = lo.z(); z <= hi.z(); ++z) {
      for (int y = lo.y(); y <= hi.y(); ++y) {
        for (int x = lo.x(); x <= hi.x(); ++x) {
          const Eigen::Vector3i v(x, y, z);
          const size_t lin = linear_index(v);
          if (locked_[lin] != 0) continue;
          set_state(v, VoxelState::kOccupied);  // before the lock (set_voxel skips locked)
          locked_[lin] = 1;
          ++locked_count_;
        }
      }
    }
  }
  if (locked_count_ == 0) locked_.clear();
  return locked_count_;
}

void VoxelMap::set_state(const Eigen::Vector3i& voxel, VoxelState s) {
  switch (s) {
    case VoxelState::kUnknown:
      set_voxel(voxel, static_cast<float>(truncation_m_), 0.0f);
      break;
    case VoxelState::kFree:
      set_voxel(voxel, static_cast<float>(truncation_m_), 1.0f);
      break;
    case VoxelState::kOccupied:
      set_voxel(voxel, 0.0f, 1.0f);
      break;
  }
}

void VoxelMap::set_state(const VoxelBox& box, VoxelState s) {
  if (box.empty()) return;
  const Eigen::Vector3i lo = box.min.cwiseMax(Eigen::Vector3i::Zero());
  const Eigen::Vector3i hi = box.max.cwiseMin(dims_ - Eigen::Vector3i::Ones());
  for (int z = lo.z(); z <= hi.z(); ++z) {
    for (int y = lo.y(); y <= hi.y(); ++y) {
      for (int x = lo.x(); x <= hi.x(); ++x) set_state(Eigen::Vector3i(x, y, z), s);
    }
  }
}

VoxelBox VoxelMap::update_esdf() {
  if (esdf_pending_.empty()) return VoxelBox{};
  const int margin = static_cast<int>(std::ceil(config_.esdf_max_distance_m * inv_res_ - 1e-9));
  const VoxelBox out = grown(esdf_pending_, margin, dims_);  // voxels that may change
  const VoxelBox src = grown(out, margin, dims_);            // occupied voxels that matter
  esdf_pending_ = VoxelBox{};

  const Vector3i s = src.max - src.min + Vector3i::Ones();
  const int64_t sx = s.x();
  const int64_t sy = s.y();
  const int64_t sxy = sx * sy;
  std::vector<float> buf(static_cast<size_t>(sxy * s.z()));
  for (int k = 0; k < s.z(); ++k) {
    for (int j = 0; j < s.y(); ++j) {
      const size_t base = linear_index(Vector3i(src.min.x(), src.min.y() + j, src.min.z() + k));
      float* dst = buf.data() + k * sxy + j * sx;
      for (int i = 0; i < s.x(); ++i) {
        dst[i] =
            state_[base + static_cast<size_t>(i)] == static_cast<uint8_t>(VoxelState::kOccupied)
                ? 0.0f
                : kInf;
      }
    }
  }
  std::vector<float> in;
  std::vector<int> v;
  std::vector<double> z;
  const Vector3i o = out.min - src.min;  // output box in buffer coordinates
  const Vector3i e = out.max - src.min;
  // x on every row; y only for the output x range; z only for output x and y.
  for (int k = 0; k < s.z(); ++k) {
    for (int j = 0; j < s.y(); ++j) {
      distance_transform_1d(buf.data() + k * sxy + j * sx, s.x(), 1, in, v, z);
    }
  }
  for (int k = 0; k < s.z(); ++k) {
    for (int i = o.x(); i <= e.x(); ++i) {
      distance_transform_1d(buf.data() + k * sxy + i, s.y(), sx, in, v, z);
    }
  }
  for (int j = o.y(); j <= e.y(); ++j) {
    for (int i = o.x(); i <= e.x(); ++i) {
      distance_transform_1d(buf.data() + j * sx + i, s.z(), sxy, in, v, z);
    }
  }
  const double res = config_.resolution_m;
  const float dmax = static_cast<float>(config_.esdf_max_distance_m);
  for (int k = o.z(); k <= e.z(); ++k) {
    for (int j = o.y(); j <= e.y(); ++j) {
      const size_t base = linear_index(Vector3i(out.min.x(), src.min.y() + j, src.min.z() + k));
      const float* b = buf.data() + k * sxy + j * sx;
      for (int i = o.x(); i <= e.x(); ++i) {
        const float d2 = b[i];
        float d = dmax;
        if (d2 < kInf)
          d = std::min(dmax, static_cast<float>(std::sqrt(static_cast<double>(d2)) * res));
        if (config_.esdf_box_faces_are_obstacles) {
          d = std::min(d, face_distance(
                              Vector3i(out.min.x() + i - o.x(), src.min.y() + j, src.min.z() + k)));
        }
        esdf_[base + static_cast<size_t>(i - o.x())] = d;
      }
    }
  }
  return out;
}

std::optional<DistanceAndGradient> VoxelMap::distance_and_gradient(const Vector3d& p_world) const {
  if (!is_in_box(p_world)) return std::nullopt;
  const Vector3d g = (p_world - origin_) * inv_res_ - Vector3d::Constant(0.5);
  int i0[3];
  int i1[3];
  double fr[3];
  for (int a = 0; a < 3; ++a) {
    const double n1 = static_cast<double>(dims_[a] - 1);
    const double ga = std::clamp(g[a], 0.0, n1);
    i0[a] = std::min(static_cast<int>(std::floor(ga)), std::max(dims_[a] - 2, 0));
    i1[a] = std::min(i0[a] + 1, dims_[a] - 1);
    fr[a] = ga - i0[a];
  }
  double c[2][2][2];
  for (int dz = 0; dz < 2; ++dz) {
    for (int dy = 0; dy < 2; ++dy) {
      for (int dx = 0; dx < 2; ++dx) {
        const Vector3i vx(dx ? i1[0] : i0[0], dy ? i1[1] : i0[1], dz ? i1[2] : i0[2]);
        c[dx][dy][dz] = static_cast<double>(esdf_[linear_index(vx)]);
      }
    }
  }
  const double fx = fr[0], fy = fr[1], fz = fr[2];
  // Interpolate along x, then y, then z.
  double cxy[2][2];
  double dcxy[2][2];
  for (int dy = 0; dy < 2; ++dy) {
    for (int dz = 0; dz < 2; ++dz) {
      cxy[dy][dz] = c[0][dy][dz] * (1.0 - fx) + c[1][dy][dz] * fx;
      dcxy[dy][dz] = c[1][dy][dz] - c[0][dy][dz];
    }
  }
  double cz[2];
  double dcz_dx[2];
  double dcz_dy[2];
  for (int dz = 0; dz < 2; ++dz) {
    cz[dz] = cxy[0][dz] * (1.0 - fy) + cxy[1][dz] * fy;
    dcz_dx[dz] = dcxy[0][dz] * (1.0 - fy) + dcxy[1][dz] * fy;
    dcz_dy[dz] = cxy[1][dz] - cxy[0][dz];
  }
  DistanceAndGradient out;
  out.distance_m = cz[0] * (1.0 - fz) + cz[1] * fz;
  out.gradient = Vector3d(dcz_dx[0] * (1.0 - fz) + dcz_dx[1] * fz,
                          dcz_dy[0] * (1.0 - fz) + dcz_dy[1] * fz, cz[1] - cz[0]) *
                 inv_res_;
  return out;
}

std::optional<double> VoxelMap::distance(const Vector3d& p_world) const {
  const auto dg = distance_and_gradient(p_world);
  if (!dg) return std::nullopt;
  return dg->distance_m;
}

void VoxelMap::save_layers(common::ByteWriter& w) const {
  w.u32(static_cast<uint32_t>(dims_.x()));
  w.u32(static_cast<uint32_t>(dims_.y()));
  w.u32(static_cast<uint32_t>(dims_.z()));
  w.f64(origin_.x());
  w.f64(origin_.y());
  w.f64(origin_.z());
  w.f64(config_.resolution_m);
  w.array(tsdf_);
  w.array(weight_);
  w.array(state_);
}

common::Status VoxelMap::restore_layers(common::ByteReader& r) {
  Eigen::Vector3i dims;
  for (int a = 0; a < 3; ++a) dims[a] = static_cast<int>(r.u32());
  Eigen::Vector3d origin;
  for (int a = 0; a < 3; ++a) origin[a] = r.f64();
  const double res = r.f64();
  std::vector<float> tsdf = r.array<float>();
  std::vector<float> weight = r.array<float>();
  std::vector<uint8_t> state = r.array<uint8_t>();
  if (auto s = r.status(); !s.ok()) return common::Error{"map layers: " + s.error().message};
  if (dims != dims_ || origin != origin_ || res != config_.resolution_m) {
    return common::Error{"map layers of another layout (dims " + std::to_string(dims.x()) + "x" +
                         std::to_string(dims.y()) + "x" + std::to_string(dims.z()) + ", " +
                         std::to_string(res) + " m) than this map's (" + std::to_string(dims_.x()) +
                         "x" + std::to_string(dims_.y()) + "x" + std::to_string(dims_.z()) + ", " +
                         std::to_string(config_.resolution_m) +
                         " m): the mission's task box and resolution must match"};
  }
  const size_t n = state_.size();
  if (tsdf.size() != n || weight.size() != n || state.size() != n) {
    return common::Error{"map layers of the wrong size"};
  }
  for (size_t i = 0; i < n; ++i) {
    if (state[i] > static_cast<uint8_t>(VoxelState::kOccupied) || !std::isfinite(tsdf[i]) ||
        !std::isfinite(weight[i]) || weight[i] < 0.0f) {
      return common::Error{"map layers: voxel " + std::to_string(i) + " is malformed"};
    }
  }
  int64_t known = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!locked_.empty() && locked_[i] != 0) continue;  // keep-out voxels stay locked
    tsdf_[i] = tsdf[i];
    weight_[i] = weight[i];
    state_[i] = state[i];
  }
  for (size_t i = 0; i < n; ++i) {
    known += state_[i] != static_cast<uint8_t>(VoxelState::kUnknown) ? 1 : 0;
  }
  known_count_ = known;
  VoxelBox all;
  all.min = Eigen::Vector3i::Zero();
  all.max = dims_ - Eigen::Vector3i::Ones();
  accumulated_.expand(all);
  esdf_pending_.expand(all);
  return common::ok_status();
}

}  // namespace sage::mapping
