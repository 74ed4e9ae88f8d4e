#include "components/mapping/voxel_map.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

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
  const Eigen::Matrix3d R = T_world_camera.linear();
  const Vector3d o = T_world_camera.translation();
  const int stride = config_.pixel_stride;
  const double max_len = config_.max_ray_length_m;
  const double min_len = config_.min_ray_length_m;
  VoxelBox box;
  for (uint32_t v = 0; v < depth.height; v += static_cast<uint32_t>(stride)) {
    const uint8_t* row = depth.data.data() + static_cast<size_t>(v) * depth.step;
    const double ry = (static_cast<double>(v) - K.cy) / K.fy;
    for (uint32_t u = 0; u < depth.width; u += static_cast<uint32_t>(stride)) {
      double z = 0.0;
      if (is16) {
        uint16_t mm = 0;
        std::memcpy(&mm, row + static_cast<size_t>(u) * 2, 2);
        if (mm == 0) continue;
        z = static_cast<double>(mm) / 1000.0;
      } else {
        float m = 0.0f;
        std::memcpy(&m, row + static_cast<size_t>(u) * 4, 4);
        if (!std::isfinite(m) || m <= 0.0f) continue;
        z = static_cast<double>(m);
      }
      const Vector3d r_opt((static_cast<double>(u) - K.cx) / K.fx, ry, 1.0);
      const double norm = r_opt.norm();
      const double range = z * norm;
      if (range < min_len) continue;
      const Vector3d dir = R * (r_opt / norm);
      if (range > max_len) {
        const double z_clip = max_len / norm;
        integrate_ray(o, dir, max_len, max_len, false, static_cast<float>(1.0 / (z_clip * z_clip)),
                      box);
      } else {
        integrate_ray(o, dir, range + truncation_m_, range, true, static_cast<float>(1.0 / (z * z)),
                      box);
      }
    }
  }
  accumulated_.expand(box);
  esdf_pending_.expand(box);
  return box;
}

void VoxelMap::integrate_ray(const Vector3d& o_world, const Vector3d& dir, double end_m,
                             double range_m, bool surface, float base_weight, VoxelBox& box) {
  // Segment in voxel coordinates g = (p - origin) / res, parameter t in [0, 1].
  const Vector3d go = (o_world - origin_) * inv_res_;
  const Vector3d dg = dir * (end_m * inv_res_);
  double t0 = 0.0;
  double t1 = 1.0;
  for (int a = 0; a < 3; ++a) {
    const double n = static_cast<double>(dims_[a]);
    if (std::abs(dg[a]) < 1e-12) {
      if (go[a] < 0.0 || go[a] >= n) return;
      continue;
    }
    double ta = (0.0 - go[a]) / dg[a];
    double tb = (n - go[a]) / dg[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (t0 >= t1) return;

  int ix[3];
  int step[3];
  double t_max[3];
  double t_delta[3];
  int64_t lin_step[3];
  const int64_t strides[3] = {1, dims_.x(), static_cast<int64_t>(dims_.x()) * dims_.y()};
  const double res = config_.resolution_m;
  double proj = 0.0;  // projection of the current voxel centre onto the ray, m
  int64_t lin = 0;
  for (int a = 0; a < 3; ++a) {
    const double gs = go[a] + t0 * dg[a];
    ix[a] = std::clamp(static_cast<int>(std::floor(gs)), 0, dims_[a] - 1);
    if (dg[a] > 0.0) {
      step[a] = 1;
      t_max[a] = (static_cast<double>(ix[a] + 1) - go[a]) / dg[a];
      t_delta[a] = 1.0 / dg[a];
    } else if (dg[a] < 0.0) {
      step[a] = -1;
      t_max[a] = (static_cast<double>(ix[a]) - go[a]) / dg[a];
      t_delta[a] = -1.0 / dg[a];
    } else {
      step[a] = 0;
      t_max[a] = std::numeric_limits<double>::infinity();
      t_delta[a] = 0.0;
    }
    lin += ix[a] * strides[a];
    lin_step[a] = step[a] * strides[a];
    proj += ((static_cast<double>(ix[a]) + 0.5) * res + origin_[a] - o_world[a]) * dir[a];
  }
  const double proj_step[3] = {step[0] * res * dir[0], step[1] * res * dir[1],
                               step[2] * res * dir[2]};

  // Locals only inside the loop (stores through uint8_t* may alias any member), one
  // scalar per axis so the traversal state stays in registers.
  const double trunc = truncation_m_;
  const double inv_trunc = 1.0 / trunc;
  const float max_w = static_cast<float>(config_.max_weight);
  const float min_known = min_known_weight_;
  const float occ_sdf = occupied_sdf_m_;
  const unsigned nx = static_cast<unsigned>(dims_.x());
  const unsigned ny = static_cast<unsigned>(dims_.y());
  const unsigned nz = static_cast<unsigned>(dims_.z());
  int x = ix[0], y = ix[1], z = ix[2];
  const int sx = step[0], sy = step[1], sz = step[2];
  double tmx = t_max[0], tmy = t_max[1], tmz = t_max[2];
  const double tdx = t_delta[0], tdy = t_delta[1], tdz = t_delta[2];
  const int64_t lsx = lin_step[0], lsy = lin_step[1], lsz = lin_step[2];
  const double psx = proj_step[0], psy = proj_step[1], psz = proj_step[2];
  float* tsdf = tsdf_.data();
  float* weight = weight_.data();
  uint8_t* state = state_.data();
  int64_t newly_known = 0;
  bool any = false;
  Vector3i first = Vector3i::Zero();
  Vector3i last = Vector3i::Zero();
  constexpr uint8_t kUnknown = static_cast<uint8_t>(VoxelState::kUnknown);
  constexpr uint8_t kFree = static_cast<uint8_t>(VoxelState::kFree);
  constexpr uint8_t kOccupied = static_cast<uint8_t>(VoxelState::kOccupied);
  while (true) {
    double sdf = trunc;
    float w = base_weight;
    if (surface) {
      sdf = range_m - proj;
      if (sdf >= trunc) {
        sdf = trunc;
      } else if (sdf < 0.0) {
        // Linear drop-off behind the surface, zero at -truncation.
        w = static_cast<float>(static_cast<double>(base_weight) * (1.0 + sdf * inv_trunc));
      }
    }
    if (w > 0.0f) {
      const float W = weight[lin];
      const float Wn = W + w;
      const float d = (tsdf[lin] * W + static_cast<float>(sdf) * w) / Wn;
      const float Wc = std::min(Wn, max_w);
      tsdf[lin] = d;
      weight[lin] = Wc;
      // Same rule as classify().
      const uint8_t new_state = Wc < min_known ? kUnknown : (d < occ_sdf ? kOccupied : kFree);
      newly_known += (state[lin] == kUnknown) & (new_state != kUnknown);
      state[lin] = new_state;
      if (!any) {
        any = true;
        first = Vector3i(x, y, z);
      }
      last = Vector3i(x, y, z);
    }
    // Next voxel (Amanatides-Woo): cross the nearest boundary. Branch-free axis choice
    // (the axis sequence is not predictable).
    const bool bx = tmx < tmy && tmx < tmz;
    const bool by = !bx && tmy < tmz;
    const bool bz = !bx && !by;
    const double tmin = bx ? tmx : (by ? tmy : tmz);
    if (tmin > t1) break;
    x += bx ? sx : 0;
    y += by ? sy : 0;
    z += bz ? sz : 0;
    if ((static_cast<unsigned>(x) >= nx) | (static_cast<unsigned>(y) >= ny) |
        (static_cast<unsigned>(z) >= nz)) {
      break;
    }
    tmx = bx ? tmx + tdx : tmx;
    tmy = by ? tmy + tdy : tmy;
    tmz = bz ? tmz + tdz : tmz;
    lin += bx ? lsx : (by ? lsy : lsz);
    proj += bx ? psx : (by ? psy : psz);
  }
  known_count_ += newly_known;
  if (any) {
    // Updated voxels lie on a straight segment: its end voxels bound them.
    box.expand(first);
    box.expand(last);
  }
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
  const float t = std::clamp(tsdf_m, -static_cast<float>(truncation_m_),
                             static_cast<float>(truncation_m_));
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

void VoxelMap::set_state(const Eigen::Vector3i& voxel, VoxelState s) {
  switch (s) {
    case VoxelState::kUnknown: set_voxel(voxel, static_cast<float>(truncation_m_), 0.0f); break;
    case VoxelState::kFree: set_voxel(voxel, static_cast<float>(truncation_m_), 1.0f); break;
    case VoxelState::kOccupied: set_voxel(voxel, 0.0f, 1.0f); break;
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

}  // namespace sage::mapping
