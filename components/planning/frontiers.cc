#include "components/planning/frontiers.h"

#include "components/common/config.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <utility>

namespace sage::planning {

using common::Error;
using common::Result;
using common::Status;
using Eigen::Vector3d;
using Eigen::Vector3i;
using mapping::VoxelBox;
using mapping::VoxelMap;
using mapping::VoxelState;

void declare_config(FrontierConfig& c, common::ConfigDeclarer& d) {
  d.name("FrontierConfig");
  d.field("ground_height_m", c.ground_height_m, "m");
  d.field("ground_clearance_m", c.ground_clearance_m, "m").in_range(0.0, 10.0);
  d.field("layer_boundaries_m", c.layer_boundaries_m, "m");
  d.field("layer_boundary_margin_m", c.layer_boundary_margin_m, "m").in_range(0.0, 10.0);
  d.field("top_margin_m", c.top_margin_m, "m").in_range(0.0, 10.0);
  d.field("cluster_min_voxels", c.cluster_min_voxels, "voxels").in_range(0, 1000000);
  d.field("coarse_resolution_m", c.coarse_resolution_m, "m").greater_than(0.0);
  d.field("coarse_cluster_min_scale", c.coarse_cluster_min_scale).in_range(0.0, 1.0);
  d.field("cluster_size_xy_m", c.cluster_size_xy_m, "m").greater_than(0.0);
  d.field("split_tile_xy_m", c.split_tile_xy_m, "m").in_range(0.0, 1000.0);
  d.field("downsample_leaf_voxels", c.downsample_leaf_voxels, "voxels").in_range(1, 64);
  d.field("id_inherit_distance_m", c.id_inherit_distance_m, "m").greater_than(0.0);
  d.field("viewpoint_radii_m", c.viewpoint_radii_m, "m").non_empty().in_range(0.01, 100.0);
  d.field("viewpoint_angle_step_deg", c.viewpoint_angle_step_deg, "deg").in_range(0.1, 360.0);
  d.field("unknown_clearance_m", c.unknown_clearance_m, "m").in_range(0.0, 10.0);
  d.field("unknown_clearance_z_voxels", c.unknown_clearance_z_voxels, "voxels").in_range(0, 64);
  d.field("obstacle_clearance_m", c.obstacle_clearance_m, "m").in_range(0.0, 100.0);
  d.field("camera_hfov_deg", c.camera_hfov_deg, "deg").greater_than(0.0).less_than(180.0);
  d.field("camera_vfov_deg", c.camera_vfov_deg, "deg").greater_than(0.0).less_than(180.0);
  d.field("camera_range_m", c.camera_range_m, "m").in_range(0.01, 100.0);
  d.field("min_visib_num", c.min_visib_num, "cells").at_least(0);
  d.field("coarse_visib_scale", c.coarse_visib_scale).in_range(0.0, 1.0);
  d.field("unknown_rays_per_side", c.unknown_rays_per_side, "rays").in_range(1, 64);
  d.field("unknown_filter_sd_factor", c.unknown_filter_sd_factor).in_range(-10.0, 10.0);
  d.field("top_view_num", c.top_view_num, "viewpoints").in_range(1, 1000);
  d.field("top_view_visib_ratio", c.top_view_visib_ratio).in_range(0.0, 1.0);
  d.field("min_robot_distance_m", c.min_robot_distance_m, "m").at_least(0.0);
  d.field("refresh_kept_viewpoints", c.refresh_kept_viewpoints);
}

namespace {

constexpr int32_t kNoSlot = -1;
constexpr uint8_t kU = static_cast<uint8_t>(VoxelState::kUnknown);
constexpr uint8_t kF = static_cast<uint8_t>(VoxelState::kFree);
constexpr uint8_t kO = static_cast<uint8_t>(VoxelState::kOccupied);
constexpr double kDegToRad = common::kPi / 180.0;

// Visits, in order, the voxel containing a (map.voxel_of convention) and then every voxel the
// segment a -> b crosses over more than kSegmentEps of its length (Amanatides-Woo in voxel
// index space); voxels only touched at a point / edge / the far end are skipped, so the result
// does not depend on which neighbour a face-aligned ray is assigned to. Stops when visit()
// returns false. May leave the grid (the caller checks).
constexpr double kSegmentEps = 1e-9;

template <typename F>
void walk_segment(const VoxelMap& map, const Vector3d& a, const Vector3d& b, F&& visit) {
  const double inv_res = 1.0 / map.resolution_m();
  const Vector3d pa = (a - map.origin_m()) * inv_res;
  const Vector3d pb = (b - map.origin_m()) * inv_res;
  Vector3i v = map.voxel_of(a);
  const Vector3d d = pb - pa;
  const Vector3i& dims = map.dims();
  const int64_t stride[3] = {1, dims.x(), static_cast<int64_t>(dims.x()) * dims.y()};
  int64_t idx = v.x() * stride[0] + v.y() * stride[1] + v.z() * stride[2];
  int step[3];
  double tmax[3];
  double tdelta[3];
  constexpr double kInf = std::numeric_limits<double>::infinity();
  int64_t n = 3;  // face crossings in (0, 1) per axis <= |floor(pb) - floor(pa)| + 1
  for (int ax = 0; ax < 3; ++ax) {
    if (d[ax] > 0.0) {
      step[ax] = 1;
      tmax[ax] = (v[ax] + 1.0 - pa[ax]) / d[ax];
      tdelta[ax] = 1.0 / d[ax];
    } else if (d[ax] < 0.0) {
      step[ax] = -1;
      tmax[ax] = (v[ax] - pa[ax]) / d[ax];
      tdelta[ax] = -1.0 / d[ax];
    } else {
      step[ax] = 0;
      tmax[ax] = kInf;
      tdelta[ax] = kInf;
    }
    n += static_cast<int64_t>(std::abs(std::floor(pb[ax]) - std::floor(pa[ax])));
  }
  double t_enter = 0.0;
  for (int64_t s = 0; s <= n; ++s) {
    int ax = 0;
    if (tmax[1] < tmax[ax]) ax = 1;
    if (tmax[2] < tmax[ax]) ax = 2;
    const double t_exit = std::min(tmax[ax], 1.0);
    if (s == 0 || t_exit - t_enter > kSegmentEps) {
      const bool inside = static_cast<unsigned>(v.x()) < static_cast<unsigned>(dims.x()) &&
                          static_cast<unsigned>(v.y()) < static_cast<unsigned>(dims.y()) &&
                          static_cast<unsigned>(v.z()) < static_cast<unsigned>(dims.z());
      if (!visit(static_cast<const Vector3i&>(v), inside, static_cast<size_t>(inside ? idx : 0))) {
        return;
      }
    }
    if (tmax[ax] > 1.0 - kSegmentEps) return;
    v[ax] += step[ax];
    idx += step[ax] * stride[ax];
    t_enter = tmax[ax];
    tmax[ax] += tdelta[ax];
  }
}

// Cell centroids (voxel index units) of the leaf-cell downsampling of `members`, sorted by
// cell key. Deterministic for a given member set (integer sums per cell).
void downsample(const std::vector<Vector3i>& vox, const std::vector<uint32_t>& members, int leaf,
                const Vector3i& dims, std::vector<std::pair<int64_t, uint32_t>>& scratch,
                std::vector<Vector3d>& out) {
  const int64_t ncx = dims.x() / leaf + 1;
  const int64_t ncy = dims.y() / leaf + 1;
  scratch.clear();
  scratch.reserve(members.size());
  for (uint32_t m : members) {
    const Vector3i& v = vox[m];
    const int64_t key = v.x() / leaf + ncx * (v.y() / leaf + ncy * (v.z() / leaf));
    scratch.emplace_back(key, m);
  }
  std::sort(scratch.begin(), scratch.end());
  out.clear();
  size_t a = 0;
  while (a < scratch.size()) {
    size_t b = a;
    Eigen::Matrix<int64_t, 3, 1> sum = Eigen::Matrix<int64_t, 3, 1>::Zero();
    while (b < scratch.size() && scratch[b].first == scratch[a].first) {
      sum += vox[scratch[b].second].cast<int64_t>();
      ++b;
    }
    out.push_back(sum.cast<double>() / static_cast<double>(b - a));
    a = b;
  }
}

Vector3d mean_index(const std::vector<Vector3i>& vox, const std::vector<uint32_t>& members) {
  Eigen::Matrix<int64_t, 3, 1> sum = Eigen::Matrix<int64_t, 3, 1>::Zero();
  for (uint32_t m : members) sum += vox[m].cast<int64_t>();
  return sum.cast<double>() / static_cast<double>(members.size());
}

}  // namespace

// ---------------------------------------------------------------- viewpoint building blocks

std::vector<Vector3i> traverse_segment(const VoxelMap& map, const Vector3d& a_m,
                                       const Vector3d& b_m) {
  std::vector<Vector3i> out;
  if (!common::is_finite(a_m) || !common::is_finite(b_m)) return out;
  walk_segment(map, a_m, b_m, [&](const Vector3i& v, bool, size_t) {
    out.push_back(v);
    return true;
  });
  return out;
}

CandidateClass classify_viewpoint_candidate(const VoxelMap& map, const FrontierConfig& cfg,
                                            const Vector3d& p) {
  if (!common::is_finite(p)) return CandidateClass::kInvalid;
  const auto& mc = map.config();
  if ((p.array() < mc.box_min_m.array()).any() || (p.array() > mc.box_max_m.array()).any()) {
    return CandidateClass::kInvalid;
  }
  if (!map.is_in_box(p)) return CandidateClass::kInvalid;
  const Vector3i v = map.voxel_of(p);
  if (map.state(v) != VoxelState::kFree) return CandidateClass::kInvalid;
  const int n = static_cast<int>(std::floor(cfg.unknown_clearance_m / map.resolution_m() + 1e-9));
  const int nz = cfg.unknown_clearance_z_voxels;
  const uint8_t* st = map.state_data();
  for (int dz = -nz; dz <= nz; ++dz) {
    for (int dy = -n; dy <= n; ++dy) {
      for (int dx = -n; dx <= n; ++dx) {
        const Vector3i w = v + Vector3i(dx, dy, dz);
        if (map.is_in_box(w) && st[map.linear_index(w)] == kU) return CandidateClass::kInvalid;
      }
    }
  }
  if (static_cast<double>(map.esdf_at(v)) < cfg.obstacle_clearance_m) {
    return CandidateClass::kFallback;
  }
  return CandidateClass::kRegular;
}

double mean_bearing_yaw(const std::vector<Vector3d>& targets, const Vector3d& from) {
  double s = 0.0;
  double c = 0.0;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const Vector3d& t : targets) {
    const Eigen::Vector2d d = (t - from).head<2>();
    mean += d;
    const double n = d.norm();
    if (n < 1e-12) continue;
    c += d.x() / n;
    s += d.y() / n;
  }
  if (std::hypot(s, c) > 1e-9) return std::atan2(s, c);
  if (mean.norm() > 1e-12) return std::atan2(mean.y(), mean.x());
  return 0.0;
}

int count_visible_cells(const VoxelMap& map, const FrontierConfig& cfg,
                        const std::vector<Vector3d>& targets, const Vector3d& p, double yaw) {
  if (!common::is_finite(p) || !std::isfinite(yaw)) return 0;
  const double cy = std::cos(yaw);
  const double sy = std::sin(yaw);
  const double th = std::tan(0.5 * cfg.camera_hfov_deg * kDegToRad);
  const double tv = std::tan(0.5 * cfg.camera_vfov_deg * kDegToRad);
  const double range2 = cfg.camera_range_m * cfg.camera_range_m;
  const uint8_t* st = map.state_data();
  int count = 0;
  for (const Vector3d& t : targets) {
    const Vector3d d = t - p;
    const double fwd = d.x() * cy + d.y() * sy;
    const double left = -d.x() * sy + d.y() * cy;
    if (fwd <= 0.0 || std::abs(left) > fwd * th || std::abs(d.z()) > fwd * tv) continue;
    if (d.squaredNorm() > range2) continue;
    const Vector3i target = map.voxel_of(t);
    const size_t target_idx = map.is_in_box(target) ? map.linear_index(target) : SIZE_MAX;
    bool blocked = false;
    walk_segment(map, p, t, [&](const Vector3i& v, bool inside, size_t idx) {
      if (inside ? idx == target_idx : v == target) return false;
      if (!inside || st[idx] != kF) {
        blocked = true;
        return false;
      }
      return true;
    });
    if (!blocked) ++count;
  }
  return count;
}

int unknown_ray_score(const VoxelMap& map, const FrontierConfig& cfg, const Vector3d& p,
                      double yaw) {
  if (!common::is_finite(p) || !std::isfinite(yaw)) return 0;
  const Vector3d fwd(std::cos(yaw), std::sin(yaw), 0.0);
  const Vector3d left(-std::sin(yaw), std::cos(yaw), 0.0);
  const Vector3d up = Vector3d::UnitZ();
  const double R = cfg.camera_range_m;
  const double half_w = R * std::tan(0.5 * cfg.camera_hfov_deg * kDegToRad);
  const double half_h = R * std::tan(0.5 * cfg.camera_vfov_deg * kDegToRad);
  const int n = cfg.unknown_rays_per_side;
  const uint8_t* st = map.state_data();
  int score = 0;
  for (int a = 0; a < n; ++a) {
    const double sa = n == 1 ? 0.0 : -1.0 + 2.0 * a / (n - 1);
    for (int b = 0; b < n; ++b) {
      const double sb = n == 1 ? 0.0 : -1.0 + 2.0 * b / (n - 1);
      const Vector3d far = p + R * fwd + (half_w * sa) * left + (half_h * sb) * up;
      walk_segment(map, p, far, [&](const Vector3i&, bool inside, size_t idx) {
        if (!inside) return false;
        const uint8_t s = st[idx];
        if (s == kO) return false;
        if (s == kU) ++score;
        return true;
      });
    }
  }
  return score;
}

// ---------------------------------------------------------------- FrontierMap

Result<FrontierMap> FrontierMap::create(const FrontierConfig& config, const VoxelMap& map) {
  if (Status s = common::validate(config); !s.ok()) {
    return Error{"FrontierConfig: " + s.error().message};
  }
  if (map.config().esdf_max_distance_m < config.obstacle_clearance_m) {
    return Error{"FrontierConfig: obstacle_clearance_m (" +
                 std::to_string(config.obstacle_clearance_m) +
                 " m) exceeds the map's esdf_max_distance_m (" +
                 std::to_string(map.config().esdf_max_distance_m) + " m)"};
  }
  if (map.voxel_count() >= static_cast<size_t>(std::numeric_limits<uint32_t>::max())) {
    return Error{"FrontierMap: map has too many voxels"};
  }
  return FrontierMap(config, map);
}

FrontierMap::FrontierMap(const FrontierConfig& config, const VoxelMap& map)
    : config_(config), dims_(map.dims()), origin_(map.origin_m()), res_(map.resolution_m()) {
  const bool coarse = res_ > config_.coarse_resolution_m;
  cluster_min_ = coarse ? static_cast<int>(std::floor(config_.cluster_min_voxels *
                                                      config_.coarse_cluster_min_scale))
                        : config_.cluster_min_voxels;
  min_visib_ =
      coarse ? static_cast<int>(std::floor(config_.min_visib_num * config_.coarse_visib_scale))
             : config_.min_visib_num;
  const double ground = config_.ground_height_m.value_or(map.config().box_min_m.z());
  const double top = map.config().box_max_m.z();
  skip_layer_.assign(static_cast<size_t>(dims_.z()), 0);
  for (int k = 0; k < dims_.z(); ++k) {
    const double z = origin_.z() + (k + 0.5) * res_;
    bool skip = z < ground + config_.ground_clearance_m || z > top - config_.top_margin_m;
    for (double b : config_.layer_boundaries_m) {
      if (std::abs(z - b) < config_.layer_boundary_margin_m) skip = true;
    }
    skip_layer_[static_cast<size_t>(k)] = skip ? 1 : 0;
  }
  // Tiles in whole voxels (as the space decomposition's cells): round(tile / res) voxels.
  const int tile_voxels =
      config_.split_tile_xy_m > 0.0
          ? std::max(1, static_cast<int>(std::lround(config_.split_tile_xy_m / res_)))
          : 0;
  auto tiles = [&](int n, std::vector<int32_t>& out) {
    out.assign(static_cast<size_t>(n), 0);
    if (tile_voxels == 0) return;
    for (int i = 0; i < n; ++i) out[static_cast<size_t>(i)] = i / tile_voxels;
  };
  tiles(dims_.x(), tile_i_);
  tiles(dims_.y(), tile_j_);
  flag_.assign(map.voxel_count(), 0);
  seen_state_.assign(map.voxel_count(), kU);
  owner_.assign(map.voxel_count(), kNoSlot);
}

Status FrontierMap::check_map(const VoxelMap& map) const {
  if (map.dims() != dims_ || map.origin_m() != origin_ || map.resolution_m() != res_) {
    return Error{"FrontierMap::update: map layout (dims " +
                 common::to_string(Vector3d(map.dims().cast<double>())) +
                 ") differs from the one given to create()"};
  }
  if (!map.esdf_pending_box().empty()) {
    return Error{
        "FrontierMap::update: the map's ESDF is stale; call VoxelMap::update_esdf() "
        "before updating frontiers"};
  }
  return common::ok_status();
}

bool FrontierMap::predicate(const uint8_t* s, int i, int j, int k) const {
  const size_t nx = static_cast<size_t>(dims_.x());
  const size_t nxy = nx * static_cast<size_t>(dims_.y());
  const size_t idx =
      static_cast<size_t>(i) + nx * static_cast<size_t>(j) + nxy * static_cast<size_t>(k);
  if (s[idx] != kF || skip_layer_[static_cast<size_t>(k)]) return false;
  return (i > 0 && s[idx - 1] == kU) || (i + 1 < dims_.x() && s[idx + 1] == kU) ||
         (j > 0 && s[idx - nx] == kU) || (j + 1 < dims_.y() && s[idx + nx] == kU) ||
         (k > 0 && s[idx - nxy] == kU) || (k + 1 < dims_.z() && s[idx + nxy] == kU);
}

int32_t FrontierMap::allocate_slot() {
  int32_t s;
  if (!free_slots_.empty()) {
    s = free_slots_.back();
    free_slots_.pop_back();
  } else {
    s = static_cast<int32_t>(slots_.size());
    slots_.emplace_back();
  }
  Slot& slot = slots_[static_cast<size_t>(s)];
  slot.f = Frontier{};
  slot.live = true;
  slot.removed = false;
  slot.fresh = true;
  slot.identical = false;
  return s;
}

// Calls f(n) for the in-grid 26-neighbours n (linear indices) of voxel idx; `same_tile` limits
// them to the xy split tile of idx.
template <typename F>
void FrontierMap::for_each_neighbour(size_t idx, bool same_tile, F&& f) const {
  const int nx = dims_.x();
  const int ny = dims_.y();
  const size_t snx = static_cast<size_t>(nx);
  const size_t snxy = snx * static_cast<size_t>(ny);
  const int i = static_cast<int>(idx % snx);
  const int j = static_cast<int>((idx / snx) % static_cast<size_t>(ny));
  const int k = static_cast<int>(idx / snxy);
  for (int dz = -1; dz <= 1; ++dz) {
    const int kk = k + dz;
    if (kk < 0 || kk >= dims_.z()) continue;
    for (int dy = -1; dy <= 1; ++dy) {
      const int jj = j + dy;
      if (jj < 0 || jj >= ny) continue;
      if (same_tile && tile_j_[static_cast<size_t>(jj)] != tile_j_[static_cast<size_t>(j)])
        continue;
      for (int dx = -1; dx <= 1; ++dx) {
        const int ii = i + dx;
        if (ii < 0 || ii >= nx || (dx == 0 && dy == 0 && dz == 0)) continue;
        if (same_tile && tile_i_[static_cast<size_t>(ii)] != tile_i_[static_cast<size_t>(i)]) {
          continue;
        }
        f(static_cast<size_t>(ii) + snx * static_cast<size_t>(jj) + snxy * static_cast<size_t>(kk));
      }
    }
  }
}

// BFS over the 26-connected component of frontier voxels containing `seed`, stopping once it
// holds more than cluster_min voxels. Returns true (tiny) if the whole component has
// <= cluster_min voxels; then component_ holds it as (linear index, current owner).
bool FrontierMap::probe_component(size_t seed) {
  queue_.clear();
  queue_.push_back(seed);
  flag_[seed] |= kProbeBit;
  const size_t limit = static_cast<size_t>(std::max(0, cluster_min_));
  for (size_t head = 0; head < queue_.size() && queue_.size() <= limit; ++head) {
    for_each_neighbour(queue_[head], false, [&](size_t n) {
      if ((flag_[n] & (kFrontierBit | kProbeBit)) != kFrontierBit) return;
      flag_[n] |= kProbeBit;
      queue_.push_back(n);
    });
  }
  const bool tiny = queue_.size() <= limit;
  component_.clear();
  for (size_t n : queue_) {
    flag_[n] &= static_cast<uint8_t>(~kProbeBit);
    if (tiny) component_.emplace_back(n, owner_[n]);
  }
  return tiny;
}

// BFS over frontier voxels 26-connected to `seed` within its xy split tile that are not yet
// done; marks them done. Fills component_ with (linear index, current owner).
void FrontierMap::grow_block(size_t seed) {
  component_.clear();
  component_.emplace_back(seed, owner_[seed]);
  flag_[seed] |= kDoneBit;
  for (size_t head = 0; head < component_.size(); ++head) {
    for_each_neighbour(component_[head].first, true, [&](size_t n) {
      if ((flag_[n] & (kFrontierBit | kDoneBit)) != kFrontierBit) return;
      flag_[n] |= kDoneBit;
      component_.emplace_back(n, owner_[n]);
    });
  }
}

// Recursive PCA split of `members` (indices into comp_vox_, sorted) into pieces whose
// downsampled cells all lie within cluster_size_xy_m (xy) of the piece mean.
void FrontierMap::split(std::vector<uint32_t> members, std::vector<Piece>& out) const {
  // Scratch local to the call (allocation per piece, not per voxel).
  std::vector<std::pair<int64_t, uint32_t>> scratch;
  std::vector<Vector3d> cells;
  std::vector<std::vector<uint32_t>> stack;
  stack.push_back(std::move(members));
  const double limit = config_.cluster_size_xy_m / res_;  // in voxel units
  const double limit2 = limit * limit;
  // Depth-first, "front" half first, so the piece order is deterministic.
  while (!stack.empty()) {
    std::vector<uint32_t> m = std::move(stack.back());
    stack.pop_back();
    const Vector3d mean = mean_index(comp_vox_, m);
    downsample(comp_vox_, m, config_.downsample_leaf_voxels, dims_, scratch, cells);
    bool need = false;
    for (const Vector3d& c : cells) {
      if ((c - mean).head<2>().squaredNorm() > limit2) {
        need = true;
        break;
      }
    }
    if (!need || m.size() < 2) {
      out.push_back(Piece{std::move(m)});
      continue;
    }
    double a = 0.0;
    double b = 0.0;
    double d = 0.0;
    for (const Vector3d& c : cells) {
      const double x = c.x() - mean.x();
      const double y = c.y() - mean.y();
      a += x * x;
      b += x * y;
      d += y * y;
    }
    // First principal axis of [[a, b], [b, d]].
    const double lambda = 0.5 * (a + d) + std::sqrt(0.25 * (a - d) * (a - d) + b * b);
    Eigen::Vector2d axis;
    if (std::abs(b) > 1e-12 * std::max(1.0, a + d)) {
      axis = Eigen::Vector2d(lambda - d, b);
    } else {
      axis = a >= d ? Eigen::Vector2d(1.0, 0.0) : Eigen::Vector2d(0.0, 1.0);
    }
    axis.normalize();
    std::vector<uint32_t> front;
    std::vector<uint32_t> back;
    for (uint32_t idx : m) {
      const Vector3i& v = comp_vox_[idx];
      const double proj = (v.x() - mean.x()) * axis.x() + (v.y() - mean.y()) * axis.y();
      (proj >= 0.0 ? front : back).push_back(idx);
    }
    if (front.empty() || back.empty()) {
      out.push_back(Piece{std::move(m)});
      continue;
    }
    stack.push_back(std::move(back));
    stack.push_back(std::move(front));
  }
}

void FrontierMap::fill_geometry(Frontier& f) const {
  std::vector<uint32_t> all(f.voxels.size());
  std::iota(all.begin(), all.end(), 0u);
  const Vector3d mean = mean_index(f.voxels, all);
  f.mean_m = origin_ + (mean.array() + 0.5).matrix() * res_;
  f.box = VoxelBox{};
  for (const Vector3i& v : f.voxels) f.box.expand(v);
  f.box_m = common::AxisAlignedBox{};
  f.box_m.expand(origin_ + f.box.min.cast<double>() * res_);
  f.box_m.expand(origin_ + (f.box.max.cast<double>().array() + 1.0).matrix() * res_);
  std::vector<std::pair<int64_t, uint32_t>> scratch;
  std::vector<Vector3d> cells;
  downsample(f.voxels, all, config_.downsample_leaf_voxels, dims_, scratch, cells);
  f.downsampled_m.clear();
  f.downsampled_m.reserve(cells.size());
  for (const Vector3d& c : cells)
    f.downsampled_m.push_back(origin_ + (c.array() + 0.5).matrix() * res_);
}

void FrontierMap::compute_viewpoints(const VoxelMap& map, Frontier& f,
                                     FrontierUpdateReport& report) const {
  f.viewpoints.clear();
  f.dormant = false;
  f.viewpoints_update = update_count_;
  if (f.tiny) return;
  ++report.viewpoint_evaluations;
  std::vector<Viewpoint> regular;
  std::vector<Viewpoint> fallback;
  const int n_angles =
      std::max(1, static_cast<int>(std::floor(360.0 / config_.viewpoint_angle_step_deg + 1e-9)));
  const double step = config_.viewpoint_angle_step_deg * kDegToRad;
  for (size_t r = 0; r < config_.viewpoint_radii_m.size(); ++r) {
    const double radius = config_.viewpoint_radii_m[r];
    for (int a = 0; a < n_angles; ++a) {
      const double phi = -common::kPi + a * step;
      const Vector3d p = f.mean_m + radius * Vector3d(std::cos(phi), std::sin(phi), 0.0);
      ++report.candidates_evaluated;
      const CandidateClass cls = classify_viewpoint_candidate(map, config_, p);
      if (cls == CandidateClass::kInvalid) continue;
      Viewpoint vp;
      vp.position_m = p;
      vp.yaw_rad = mean_bearing_yaw(f.downsampled_m, p);
      vp.visib_num = count_visible_cells(map, config_, f.downsampled_m, p, vp.yaw_rad);
      if (vp.visib_num <= min_visib_) continue;
      vp.near_obstacle = cls == CandidateClass::kFallback;
      vp.candidate_index = static_cast<int>(r) * n_angles + a;
      (vp.near_obstacle ? fallback : regular).push_back(vp);
    }
  }
  std::vector<Viewpoint>& list = regular.empty() ? fallback : regular;
  if (list.empty()) {
    f.dormant = true;
    return;
  }
  // Unknown-ray filter.
  double sum = 0.0;
  int best_score = 0;
  for (Viewpoint& vp : list) {
    vp.unknown_score_voxels = unknown_ray_score(map, config_, vp.position_m, vp.yaw_rad);
    sum += vp.unknown_score_voxels;
    best_score = std::max(best_score, vp.unknown_score_voxels);
  }
  const double n = static_cast<double>(list.size());
  const double mean = sum / n;
  double var = 0.0;
  for (const Viewpoint& vp : list) {
    const double e = vp.unknown_score_voxels - mean;
    var += e * e;
  }
  const double sd = std::sqrt(var / n);
  const double thresh = mean + config_.unknown_filter_sd_factor * sd - 1e-9 * std::max(1.0, mean);
  std::vector<Viewpoint> kept;
  for (const Viewpoint& vp : list) {
    if (vp.unknown_score_voxels >= thresh) kept.push_back(vp);
  }
  if (kept.empty()) {
    for (const Viewpoint& vp : list) {
      if (vp.unknown_score_voxels == best_score) kept.push_back(vp);
    }
  }
  std::sort(kept.begin(), kept.end(), [](const Viewpoint& x, const Viewpoint& y) {
    if (x.visib_num != y.visib_num) return x.visib_num > y.visib_num;
    if (x.unknown_score_voxels != y.unknown_score_voxels) {
      return x.unknown_score_voxels > y.unknown_score_voxels;
    }
    return x.candidate_index < y.candidate_index;
  });
  const double min_keep = config_.top_view_visib_ratio * kept.front().visib_num;
  for (const Viewpoint& vp : kept) {
    if (static_cast<int>(f.viewpoints.size()) >= config_.top_view_num) break;
    if (&vp != &kept.front() && !(vp.visib_num > min_keep)) break;
    f.viewpoints.push_back(vp);
  }
}

Result<FrontierUpdateReport> FrontierMap::rebuild(const VoxelMap& map) {
  VoxelBox all;
  all.min = Vector3i::Zero();
  all.max = map.dims() - Vector3i::Ones();
  return update(map, all);
}

Result<FrontierUpdateReport> FrontierMap::update(const VoxelMap& map, const VoxelBox& update_box) {
  if (Status s = check_map(map); !s.ok()) return s.error();
  ++update_count_;
  FrontierUpdateReport rep;
  rep.update_index = update_count_;

  std::vector<FrontierId> before;
  before.reserve(regular_.size());
  for (const Frontier* f : regular_) before.push_back(f->id);
  for (Slot& s : slots_) {
    if (!s.live) continue;
    s.f.changed_fraction = 0.0;
    s.f.previous_voxel_count = static_cast<int64_t>(s.f.voxels.size());
  }

  // ---- 1. voxels whose state changed (update box vs. the last seen states), then the
  // frontier rule for them and their 6-neighbours (the only voxels it can change for)
  VoxelBox g;
  if (!update_box.empty()) {
    for (int a = 0; a < 3; ++a) {
      g.min[a] = std::max(0, update_box.min[a]);
      g.max[a] = std::min(dims_[a] - 1, update_box.max[a]);
    }
  }
  new_voxels_.clear();
  lost_voxels_.clear();
  dirty_blocks_.clear();
  state_changed_.clear();
  changed_box_ = VoxelBox{};
  const uint8_t* st = map.state_data();
  const size_t nx = static_cast<size_t>(dims_.x());
  const size_t ny = static_cast<size_t>(dims_.y());
  const size_t nxy = nx * ny;
  auto mark_dirty = [&](int32_t slot) {
    if (slot < 0) return;
    Slot& s = slots_[static_cast<size_t>(slot)];
    if (s.removed) return;
    s.removed = true;  // provisional; step 2 marks every cluster of the block
    dirty_blocks_.push_back(s.block);
  };
  if (!g.empty()) {
    rep.scanned_voxels = g.voxel_count();
    for (int k = g.min.z(); k <= g.max.z(); ++k) {
      for (int j = g.min.y(); j <= g.max.y(); ++j) {
        const size_t row = nx * static_cast<size_t>(j) + nxy * static_cast<size_t>(k);
        for (size_t idx = row + static_cast<size_t>(g.min.x());
             idx <= row + static_cast<size_t>(g.max.x()); ++idx) {
          if (st[idx] == seen_state_[idx]) continue;
          seen_state_[idx] = st[idx];
          state_changed_.push_back(idx);
        }
      }
    }
    rep.state_changed_voxels = static_cast<int64_t>(state_changed_.size());
    auto reclassify = [&](size_t idx) {
      if (flag_[idx] & kScanBit) return;
      flag_[idx] |= kScanBit;
      const int i = static_cast<int>(idx % nx);
      const int j = static_cast<int>((idx / nx) % ny);
      const int k = static_cast<int>(idx / nxy);
      const bool now = predicate(st, i, j, k);
      const bool was = (flag_[idx] & kFrontierBit) != 0;
      if (now == was) return;
      flag_[idx] = static_cast<uint8_t>((flag_[idx] & ~kFrontierBit) | (now ? kFrontierBit : 0));
      if (was) {
        ++rep.frontier_voxels_lost;
        --frontier_voxel_count_;
        mark_dirty(owner_[idx]);
        lost_voxels_.push_back(idx);
        return;
      }
      ++rep.frontier_voxels_gained;
      ++frontier_voxel_count_;
      new_voxels_.push_back(idx);
    };
    for (size_t idx : state_changed_) {
      const Vector3i v(static_cast<int>(idx % nx), static_cast<int>((idx / nx) % ny),
                       static_cast<int>(idx / nxy));
      changed_box_.expand(v);
      reclassify(idx);
      if (v.x() > 0) reclassify(idx - 1);
      if (v.x() + 1 < dims_.x()) reclassify(idx + 1);
      if (v.y() > 0) reclassify(idx - nx);
      if (v.y() + 1 < dims_.y()) reclassify(idx + nx);
      if (v.z() > 0) reclassify(idx - nxy);
      if (v.z() + 1 < dims_.z()) reclassify(idx + nxy);
    }
    // Clear the scan marks (a superset of the marked voxels; clearing is idempotent).
    for (size_t idx : state_changed_) {
      for (const size_t off : {size_t{0}, size_t{1}, nx, nxy}) {
        if (idx + off < flag_.size()) flag_[idx + off] &= static_cast<uint8_t>(~kScanBit);
        if (idx >= off) flag_[idx - off] &= static_cast<uint8_t>(~kScanBit);
      }
    }
    // A new voxel changes the block it joins (same tile) and any tiny component it touches.
    for (size_t idx : new_voxels_) {
      for_each_neighbour(idx, false, [&](size_t n) {
        const int32_t o = owner_[n];
        if (o < 0) return;
        const Slot& s = slots_[static_cast<size_t>(o)];
        if (s.f.tiny || (tile_i_[n % nx] == tile_i_[idx % nx] &&
                         tile_j_[(n / nx) % static_cast<size_t>(dims_.y())] ==
                             tile_j_[(idx / nx) % static_cast<size_t>(dims_.y())])) {
          mark_dirty(o);
        }
      });
    }
  }

  // ---- 2. every cluster of a dirty block is removed; its remaining voxels become seeds
  std::sort(dirty_blocks_.begin(), dirty_blocks_.end());
  dirty_blocks_.erase(std::unique(dirty_blocks_.begin(), dirty_blocks_.end()), dirty_blocks_.end());
  std::vector<int32_t> removed_slots;
  seeds_ = new_voxels_;
  auto remove_slot = [&](int32_t s) {
    Slot& slot = slots_[static_cast<size_t>(s)];
    slot.removed = true;
    removed_slots.push_back(s);
    for (const Vector3i& v : slot.f.voxels) {
      const size_t idx = map.linear_index(v);
      if ((flag_[idx] & (kFrontierBit | kDoneBit)) == kFrontierBit) seeds_.push_back(idx);
    }
  };
  for (size_t s = 0; s < slots_.size(); ++s) {
    Slot& slot = slots_[s];
    if (!slot.live) continue;
    slot.removed = false;
    if (std::binary_search(dirty_blocks_.begin(), dirty_blocks_.end(), slot.block)) {
      remove_slot(static_cast<int32_t>(s));
    }
  }

  // ---- 3. regrow: a seed's component is one tiny cluster if it has <= cluster_min voxels,
  // else the seed's block (component within one split tile) is split into regular clusters.
  created_.clear();
  inherit_.clear();
  std::vector<Piece> pieces;
  std::vector<int32_t> olds;
  auto regrow = [&](bool tiny) {
    // Any other owner of these voxels is removed too (a tiny component that became part of a
    // larger one, or regular blocks of a component that shrank to tiny).
    for (const auto& [idx, o] : component_) {
      (void)idx;
      if (o >= 0 && !slots_[static_cast<size_t>(o)].removed) remove_slot(o);
    }
    const uint64_t block = next_block_++;
    std::sort(component_.begin(), component_.end());
    comp_vox_.resize(component_.size());
    for (size_t c = 0; c < component_.size(); ++c) {
      const size_t idx = component_[c].first;
      comp_vox_[c] = Vector3i(static_cast<int>(idx % nx),
                              static_cast<int>((idx / nx) % static_cast<size_t>(dims_.y())),
                              static_cast<int>(idx / nxy));
    }
    std::vector<uint32_t> members(component_.size());
    std::iota(members.begin(), members.end(), 0u);
    pieces.clear();
    if (tiny) {
      pieces.push_back(Piece{std::move(members)});
    } else {
      split(std::move(members), pieces);
    }
    for (Piece& piece : pieces) {
      std::sort(piece.members.begin(), piece.members.end());
      const int32_t ns = allocate_slot();
      Slot& slot = slots_[static_cast<size_t>(ns)];
      slot.block = block;
      slot.f.tiny = tiny;
      slot.f.voxels.reserve(piece.members.size());
      olds.clear();
      for (uint32_t mi : piece.members) {
        slot.f.voxels.push_back(comp_vox_[mi]);
        owner_[component_[mi].first] = ns;
        if (component_[mi].second >= 0) olds.push_back(component_[mi].second);
      }
      fill_geometry(slot.f);
      std::sort(olds.begin(), olds.end());
      const size_t first_voxel = component_[piece.members.front()].first;
      for (size_t a = 0; a < olds.size();) {
        size_t b = a;
        while (b < olds.size() && olds[b] == olds[a]) ++b;
        inherit_.push_back(Inherit{static_cast<int64_t>(b - a),
                                   slots_[static_cast<size_t>(olds[a])].f.id, first_voxel, ns,
                                   olds[a]});
        a = b;
      }
      created_.push_back(ns);
    }
  };
  // A component that lost voxels may have shrunk to tiny even where none of its blocks
  // changed: probe from the frontier neighbours of lost voxels (each such component reaches
  // one, or holds a seed).
  probe_seeds_.clear();
  for (size_t idx : lost_voxels_) {
    for_each_neighbour(idx, false, [&](size_t n) {
      if (flag_[n] & kFrontierBit) probe_seeds_.push_back(n);
    });
  }
  auto probe_tiny = [&](size_t seed) {
    if (flag_[seed] & kRegularBit) return false;  // already probed: more than cluster_min
    if (probe_component(seed)) return true;
    for (size_t n : queue_) flag_[n] |= kRegularBit;
    regular_marked_.insert(regular_marked_.end(), queue_.begin(), queue_.end());
    return false;
  };
  auto regrow_tiny = [&]() {
    for (const auto& [idx, o] : component_) {
      (void)o;
      flag_[idx] |= kDoneBit;
    }
    regrow(true);
  };
  regular_marked_.clear();
  for (size_t seed : probe_seeds_) {
    if ((flag_[seed] & (kFrontierBit | kDoneBit)) != kFrontierBit) continue;
    if (probe_tiny(seed)) regrow_tiny();
  }
  for (size_t q = 0; q < seeds_.size(); ++q) {  // regrow() may append seeds
    const size_t seed = seeds_[q];
    if ((flag_[seed] & (kFrontierBit | kDoneBit)) != kFrontierBit) continue;
    if (probe_tiny(seed)) {
      regrow_tiny();
    } else {
      grow_block(seed);
      regrow(false);
    }
  }
  for (int32_t ns : created_) {
    for (const Vector3i& v : slots_[static_cast<size_t>(ns)].f.voxels) {
      flag_[map.linear_index(v)] &= static_cast<uint8_t>(~kDoneBit);
    }
  }
  for (size_t n : regular_marked_) flag_[n] &= static_cast<uint8_t>(~kRegularBit);
  rep.clusters_removed = static_cast<int64_t>(removed_slots.size());
  rep.clusters_created = static_cast<int64_t>(created_.size());

  // ---- 4. ids: greedy by overlap, then (optionally) by distance, else fresh
  std::sort(inherit_.begin(), inherit_.end(), [](const Inherit& x, const Inherit& y) {
    if (x.overlap != y.overlap) return x.overlap > y.overlap;
    if (x.old_id != y.old_id) return x.old_id < y.old_id;
    return x.first_voxel < y.first_voxel;
  });
  std::vector<char> taken(slots_.size(), 0);
  for (const Inherit& e : inherit_) {
    Frontier& nf = slots_[static_cast<size_t>(e.new_slot)].f;
    if (taken[static_cast<size_t>(e.old_slot)] || nf.id != kNoFrontier) continue;
    taken[static_cast<size_t>(e.old_slot)] = 1;
    Frontier& of = slots_[static_cast<size_t>(e.old_slot)].f;
    const int64_t old_n = static_cast<int64_t>(of.voxels.size());
    nf.id = of.id;
    nf.first_update = of.first_update;
    nf.previous_voxel_count = old_n;
    nf.changed_fraction = 1.0 - static_cast<double>(e.overlap) / static_cast<double>(old_n);
    const bool same = e.overlap == old_n && static_cast<int64_t>(nf.voxels.size()) == old_n;
    nf.last_changed_update = same ? of.last_changed_update : update_count_;
    if (same && !nf.tiny && !of.tiny) {
      // Same voxels (a piece of a regrown block that did not change): keep its viewpoints
      // unless step 6 decides to refresh them, exactly as for a kept cluster.
      slots_[static_cast<size_t>(e.new_slot)].identical = true;
      ++rep.clusters_regrown_unchanged;
      nf.viewpoints = std::move(of.viewpoints);
      nf.dormant = of.dormant;
      nf.viewpoints_update = of.viewpoints_update;
    }
  }
  auto first_voxel_of = [&](int32_t s) {
    return map.linear_index(slots_[static_cast<size_t>(s)].f.voxels.front());
  };
  if (config_.id_inherit_distance_m) {
    struct Near {
      double dist;
      FrontierId old_id;
      size_t first_voxel;
      int32_t new_slot;
      int32_t old_slot;
    };
    std::vector<Near> near;
    const double dmax = *config_.id_inherit_distance_m;
    for (int32_t ns : created_) {
      const Frontier& nf = slots_[static_cast<size_t>(ns)].f;
      if (nf.id != kNoFrontier) continue;
      for (int32_t rs : removed_slots) {
        if (taken[static_cast<size_t>(rs)]) continue;
        const Frontier& of = slots_[static_cast<size_t>(rs)].f;
        const double dist = (of.mean_m - nf.mean_m).norm();
        if (dist <= dmax) near.push_back(Near{dist, of.id, first_voxel_of(ns), ns, rs});
      }
    }
    std::sort(near.begin(), near.end(), [](const Near& x, const Near& y) {
      if (x.dist != y.dist) return x.dist < y.dist;
      if (x.old_id != y.old_id) return x.old_id < y.old_id;
      return x.first_voxel < y.first_voxel;
    });
    for (const Near& e : near) {
      Frontier& nf = slots_[static_cast<size_t>(e.new_slot)].f;
      if (taken[static_cast<size_t>(e.old_slot)] || nf.id != kNoFrontier) continue;
      taken[static_cast<size_t>(e.old_slot)] = 1;
      const Frontier& of = slots_[static_cast<size_t>(e.old_slot)].f;
      nf.id = of.id;
      nf.first_update = of.first_update;
      nf.previous_voxel_count = static_cast<int64_t>(of.voxels.size());
      nf.changed_fraction = 1.0;
      nf.last_changed_update = update_count_;
    }
  }
  std::vector<std::pair<size_t, int32_t>> fresh;
  for (int32_t ns : created_) {
    if (slots_[static_cast<size_t>(ns)].f.id == kNoFrontier)
      fresh.emplace_back(first_voxel_of(ns), ns);
  }
  std::sort(fresh.begin(), fresh.end());
  for (const auto& [fv, ns] : fresh) {
    (void)fv;
    Frontier& nf = slots_[static_cast<size_t>(ns)].f;
    nf.id = next_id_++;
    nf.first_update = update_count_;
    nf.last_changed_update = update_count_;
    nf.previous_voxel_count = 0;
    nf.changed_fraction = 1.0;
  }

  // ---- 5. release removed slots (their remaining voxels are no longer frontiers)
  for (int32_t rs : removed_slots) {
    Slot& slot = slots_[static_cast<size_t>(rs)];
    for (const Vector3i& v : slot.f.voxels) {
      const size_t idx = map.linear_index(v);
      if (owner_[idx] == rs) {
        assert(!(flag_[idx] & kFrontierBit));
        owner_[idx] = kNoSlot;
      }
    }
    slot.f = Frontier{};
    slot.live = false;
    slot.removed = false;
    slot.fresh = false;
    free_slots_.push_back(rs);
  }

  // ---- 6. viewpoints: new clusters; kept (or identically regrown) ones only when their
  // viewpoint region overlaps the update box and they are dormant or refresh is on
  for (Slot& s : slots_) {
    if (!s.live || s.f.tiny) continue;
    const bool kept_like = !s.fresh || s.identical;
    if (kept_like) {
      if (!region_overlaps(s.f, changed_box_) || !region_has_change(s.f, nx, ny)) continue;
      if (!s.f.dormant && !config_.refresh_kept_viewpoints) {
        // Cheap re-validation: drop viewpoints whose position is no longer valid (or no
        // longer clear of obstacles); recompute only if none is left.
        ++rep.viewpoint_revalidations;
        const size_t before_n = s.f.viewpoints.size();
        std::erase_if(s.f.viewpoints, [&](const Viewpoint& vp) {
          const CandidateClass cls = classify_viewpoint_candidate(map, config_, vp.position_m);
          return cls == CandidateClass::kInvalid ||
                 (cls == CandidateClass::kFallback && !vp.near_obstacle);
        });
        rep.viewpoints_dropped += static_cast<int64_t>(before_n - s.f.viewpoints.size());
        if (!s.f.viewpoints.empty()) continue;
      }
    }
    compute_viewpoints(map, s.f, rep);
  }
  for (int32_t ns : created_) {
    slots_[static_cast<size_t>(ns)].fresh = false;
    slots_[static_cast<size_t>(ns)].identical = false;
  }

  // ---- 7. lists and report
  rebuild_lists();
  for (const Frontier* f : regular_) {
    const bool was = std::binary_search(before.begin(), before.end(), f->id);
    if (!was) {
      rep.added.push_back(f->id);
    } else if (f->last_changed_update == update_count_) {
      rep.changed.push_back(f->id);
    }
  }
  std::vector<FrontierId> after;
  after.reserve(regular_.size());
  for (const Frontier* f : regular_) after.push_back(f->id);
  for (FrontierId id : before) {
    if (!std::binary_search(after.begin(), after.end(), id)) rep.removed.push_back(id);
  }
  rep.frontier_count = static_cast<int64_t>(regular_.size());
  rep.tiny_count = static_cast<int64_t>(tiny_.size());
  for (const Frontier* f : regular_) rep.dormant_count += f->dormant ? 1 : 0;
  rep.frontier_voxel_count = frontier_voxel_count_;
  return rep;
}

// The region whose map content the viewpoints read (ring positions, clearance, rays to the
// cells): the cluster box grown by the largest radius + clearance (+1 voxel).
bool FrontierMap::region_overlaps(const Frontier& f, const VoxelBox& box) const {
  if (box.empty()) return false;
  double rmax = 0.0;
  for (double r : config_.viewpoint_radii_m) rmax = std::max(rmax, r);
  const int grow = static_cast<int>(std::ceil((rmax + config_.unknown_clearance_m) / res_)) + 1;
  const Vector3i lo = f.box.min - Vector3i::Constant(grow);
  const Vector3i hi = f.box.max + Vector3i::Constant(grow);
  return (lo.array() <= box.max.array()).all() && (hi.array() >= box.min.array()).all();
}

// Whether a voxel of state_changed_ lies in f's viewpoint region (see region_overlaps).
bool FrontierMap::region_has_change(const Frontier& f, size_t nx, size_t ny) const {
  double rmax = 0.0;
  for (double r : config_.viewpoint_radii_m) rmax = std::max(rmax, r);
  const int grow = static_cast<int>(std::ceil((rmax + config_.unknown_clearance_m) / res_)) + 1;
  const Vector3i lo = f.box.min - Vector3i::Constant(grow);
  const Vector3i hi = f.box.max + Vector3i::Constant(grow);
  for (size_t idx : state_changed_) {
    const int i = static_cast<int>(idx % nx);
    const int j = static_cast<int>((idx / nx) % ny);
    const int k = static_cast<int>(idx / (nx * ny));
    if (i >= lo.x() && i <= hi.x() && j >= lo.y() && j <= hi.y() && k >= lo.z() && k <= hi.z()) {
      return true;
    }
  }
  return false;
}

void FrontierMap::rebuild_lists() {
  regular_.clear();
  tiny_.clear();
  for (const Slot& s : slots_) {
    if (!s.live) continue;
    (s.f.tiny ? tiny_ : regular_).push_back(&s.f);
  }
  auto by_id = [](const Frontier* a, const Frontier* b) { return a->id < b->id; };
  std::sort(regular_.begin(), regular_.end(), by_id);
  std::sort(tiny_.begin(), tiny_.end(), by_id);
}

std::vector<FrontierId> FrontierMap::dormant_ids() const {
  std::vector<FrontierId> out;
  for (const Frontier* f : regular_) {
    if (f->dormant) out.push_back(f->id);
  }
  return out;
}

const Frontier* FrontierMap::find(FrontierId id) const {
  auto by_id = [](const Frontier* a, FrontierId b) { return a->id < b; };
  for (const auto* list : {&regular_, &tiny_}) {
    auto it = std::lower_bound(list->begin(), list->end(), id, by_id);
    if (it != list->end() && (*it)->id == id) return *it;
  }
  return nullptr;
}

FrontierId FrontierMap::owner_of_index(size_t linear_index) const {
  if (linear_index >= owner_.size()) return kNoFrontier;
  const int32_t s = owner_[linear_index];
  return s >= 0 ? slots_[static_cast<size_t>(s)].f.id : kNoFrontier;
}

FrontierId FrontierMap::owner(const Vector3i& v) const {
  if ((v.array() < 0).any() || (v.array() >= dims_.array()).any()) return kNoFrontier;
  return owner_of_index(static_cast<size_t>(v.x()) +
                        static_cast<size_t>(dims_.x()) *
                            (static_cast<size_t>(v.y()) +
                             static_cast<size_t>(dims_.y()) * static_cast<size_t>(v.z())));
}

bool FrontierMap::is_frontier_voxel(const Vector3i& v) const {
  if ((v.array() < 0).any() || (v.array() >= dims_.array()).any()) return false;
  return flag_[static_cast<size_t>(v.x()) +
               static_cast<size_t>(dims_.x()) *
                   (static_cast<size_t>(v.y()) +
                    static_cast<size_t>(dims_.y()) * static_cast<size_t>(v.z()))] &
         kFrontierBit;
}

const Viewpoint* FrontierMap::best_viewpoint(const Frontier& f, const Vector3d& robot_m) const {
  if (f.viewpoints.empty()) return nullptr;
  if (common::is_finite(robot_m)) {
    for (const Viewpoint& vp : f.viewpoints) {
      if ((vp.position_m - robot_m).norm() >= config_.min_robot_distance_m) return &vp;
    }
  }
  return &f.viewpoints.front();
}

}  // namespace sage::planning
