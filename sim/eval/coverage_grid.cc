#include "sim/eval/coverage_grid.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <string>

#include "components/common/config.h"
#include "sim/scene/geometry.h"

namespace sage::sim::eval {
namespace {

constexpr double kInf = 1e30;

}  // namespace

void declare_config(CoverageGridConfig& c, common::ConfigDeclarer& d) {
  d.name("CoverageGridConfig");
  d.field("resolution_m", c.resolution_m, "m").in_range(0.01, 1.0);
  d.field("drone_radius_m", c.drone_radius_m, "m").in_range(0.0, 2.0);
}

void declare_config(DepthCameraModel& c, common::ConfigDeclarer& d) {
  d.name("DepthCameraModel");
  d.field("width", c.width, "px").at_least(1);
  d.field("height", c.height, "px").at_least(1);
  d.field("fx", c.fx, "px").greater_than(0.0);
  d.field("fy", c.fy, "px").greater_than(0.0);
  d.field("cx", c.cx, "px");
  d.field("cy", c.cy, "px");
  d.field("min_range_m", c.min_range_m, "m").at_least(0.0);
  d.field("max_range_m", c.max_range_m, "m").greater_than(0.0);
  d.check(c.min_range_m < c.max_range_m, "min_range_m must be < max_range_m");
}

void declare_config(ObservedVolumeConfig& c, common::ConfigDeclarer& d) {
  d.name("ObservedVolumeConfig");
  d.field("pixel_stride", c.pixel_stride, "px").in_range(1, 64);
  d.field("no_return_is_free_to_max_range", c.no_return_is_free_to_max_range);
}

Eigen::Vector3i GridGeometry::voxel_of(const Eigen::Vector3d& p) const {
  return ((p - origin_m) / resolution_m).array().floor().cast<int>().matrix();
}

Eigen::Vector3d GridGeometry::center_of(const Eigen::Vector3i& v) const {
  return origin_m + resolution_m * (v.cast<double>().array() + 0.5).matrix();
}

common::Result<GroundTruthGrid> GroundTruthGrid::build(const Scene& scene,
                                                       const Eigen::Vector3d& start_m,
                                                       const CoverageGridConfig& config) {
  std::vector<OrientedBox> solids = scene.structure;
  for (const SceneObject& o : scene.objects)
    solids.insert(solids.end(), o.parts.begin(), o.parts.end());
  return build(solids, scene.meshes, scene.task_box, start_m, config);
}

common::Result<GroundTruthGrid> GroundTruthGrid::build(std::span<const OrientedBox> solids,
                                                       const AxisAlignedBox& task_box,
                                                       const Eigen::Vector3d& start_m,
                                                       const CoverageGridConfig& config) {
  return build(solids, std::span<const MeshSurface>(), task_box, start_m, config);
}

common::Result<GroundTruthGrid> GroundTruthGrid::build(std::span<const OrientedBox> solids,
                                                       std::span<const MeshSurface> meshes,
                                                       const AxisAlignedBox& task_box,
                                                       const Eigen::Vector3d& start_m,
                                                       const CoverageGridConfig& config) {
  if (common::Status s = common::validate(config); !s.ok()) {
    return common::Error{"coverage grid: " + s.error().message};
  }
  const Eigen::Vector3d size = task_box.size();
  if (!(size.array() > 0.0).all()) return common::Error{"coverage grid: empty task box"};
  if (!task_box.contains(start_m)) {
    return common::Error{"coverage grid: start position is outside the task box"};
  }
  const double res = config.resolution_m;
  GroundTruthGrid g;
  g.config_ = config;
  g.geometry_.origin_m = task_box.min;
  g.geometry_.resolution_m = res;
  g.geometry_.dims =
      (size / res - Eigen::Vector3d::Constant(1e-9)).array().ceil().cast<int>().max(1).matrix();
  const GridGeometry& geo = g.geometry_;

  // One pass per solid over the voxels of its bounding box grown by the drone radius: exact
  // centre-to-box distances give occupancy (distance 0) and clearance (distance < radius
  // blocks). Solids outside the task box still block voxels within the radius.
  g.flags_.assign(static_cast<size_t>(geo.size()), 0);
  constexpr uint8_t kBlocked = kClear;  // set while building, inverted below
  const double r = config.drone_radius_m;
  const Eigen::Vector3i last = geo.dims - Eigen::Vector3i::Ones();
  for (const OrientedBox& box : solids) {
    const AxisAlignedBox bb = aabb_of(box);
    const Eigen::Vector3d grow = Eigen::Vector3d::Constant(r + 1e-9);
    const Eigen::Vector3i lo = geo.voxel_of(bb.min - grow).cwiseMax(0);
    const Eigen::Vector3i hi = geo.voxel_of(bb.max + grow).cwiseMin(last);
    const bool thin = 2.0 * box.half_extents.minCoeff() < res;
    OrientedBox cube =
        OrientedBox::FromMinMax(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(res));
    for (int k = lo.z(); k <= hi.z(); ++k) {
      for (int j = lo.y(); j <= hi.y(); ++j) {
        for (int i = lo.x(); i <= hi.x(); ++i) {
          const Eigen::Vector3i v(i, j, k);
          uint8_t& f = g.flags_[g.index(v)];
          if (f & kOccupied) continue;
          const Eigen::Vector3d c = geo.center_of(v);
          const double d = sage::sim::distance(box, c);
          bool occ = d <= 1e-9;
          if (!occ && thin) {
            cube.center = c;
            occ = overlaps(box, cube, 1e-9);
          }
          if (occ) {
            f |= kOccupied | kBlocked;
            ++g.occupied_count_;
          } else if (d < r - 1e-9) {
            f |= kBlocked;
          }
        }
      }
    }
  }
  // Triangles: one pass per triangle over the voxels of its bounds grown by the radius.
  const Eigen::Vector3d half = Eigen::Vector3d::Constant(0.5 * res);
  for (const MeshSurface& mesh : meshes) {
    for (const Eigen::Vector3i& t : mesh.triangles) {
      const Eigen::Vector3d& a = mesh.vertices[static_cast<size_t>(t[0])];
      const Eigen::Vector3d& b = mesh.vertices[static_cast<size_t>(t[1])];
      const Eigen::Vector3d& c = mesh.vertices[static_cast<size_t>(t[2])];
      const Eigen::Vector3d grow = Eigen::Vector3d::Constant(r + 1e-9);
      const Eigen::Vector3i lo = geo.voxel_of(a.cwiseMin(b).cwiseMin(c) - grow).cwiseMax(0);
      const Eigen::Vector3i hi = geo.voxel_of(a.cwiseMax(b).cwiseMax(c) + grow).cwiseMin(last);
      for (int k = lo.z(); k <= hi.z(); ++k) {
        for (int j = lo.y(); j <= hi.y(); ++j) {
          for (int i = lo.x(); i <= hi.x(); ++i) {
            const Eigen::Vector3i v(i, j, k);
            uint8_t& f = g.flags_[g.index(v)];
            if (f & kOccupied) continue;
            const Eigen::Vector3d center = geo.center_of(v);
            const double d = distance_to_triangle(center, a, b, c);
            if (d > 0.87 * res && d >= r - 1e-9) continue;  // beyond the cube and the radius
            if (triangle_overlaps_box(a, b, c, center, half, 1e-9)) {
              f |= kOccupied | kBlocked;
              ++g.occupied_count_;
            } else if (d < r - 1e-9) {
              f |= kBlocked;
            }
          }
        }
      }
    }
  }
  for (uint8_t& f : g.flags_) {
    f ^= kBlocked;  // blocked -> not clear, unblocked -> clear
    if (f & kClear) ++g.clear_count_;
  }

  // Start voxel: the start's voxel, or the clear voxel nearest to the start among its 26
  // neighbours (quantisation only; a start in an obstacle is an error).
  const Eigen::Vector3i sv =
      geo.voxel_of(start_m).cwiseMax(0).cwiseMin(geo.dims - Eigen::Vector3i::Ones());
  std::optional<Eigen::Vector3i> start;
  double best = kInf;
  for (int dz = -1; dz <= 1; ++dz) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const Eigen::Vector3i v = sv + Eigen::Vector3i(dx, dy, dz);
        if (!geo.contains(v) || !g.clear(v)) continue;
        const double d = (geo.center_of(v) - start_m).squaredNorm();
        const bool own = dx == 0 && dy == 0 && dz == 0;
        if (own || d < best - 1e-12) {
          best = own ? -1.0 : d;
          start = v;
        }
      }
    }
  }
  if (!start) {
    return common::Error{"coverage grid: no voxel with " + std::to_string(config.drone_radius_m) +
                         " m clearance at the start position"};
  }
  g.start_voxel_ = *start;

  // 6-connected flood fill over clear voxels.
  std::deque<Eigen::Vector3i> queue{*start};
  g.flags_[g.index(*start)] |= kReachable;
  g.reachable_count_ = 1;
  static const Eigen::Vector3i kSteps[6] = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                            {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
  while (!queue.empty()) {
    const Eigen::Vector3i v = queue.front();
    queue.pop_front();
    for (const Eigen::Vector3i& s : kSteps) {
      const Eigen::Vector3i w = v + s;
      if (!geo.contains(w)) continue;
      uint8_t& f = g.flags_[g.index(w)];
      if ((f & kClear) && !(f & kReachable)) {
        f |= kReachable;
        ++g.reachable_count_;
        queue.push_back(w);
      }
    }
  }
  return g;
}

// ---------------------------------------------------------------------------------------

ObservedVolume::ObservedVolume(const GroundTruthGrid& grid, const ObservedVolumeConfig& config)
    : grid_(&grid), config_(config), seen_(static_cast<size_t>(grid.geometry().size()), 0) {
  assert(common::validate(config).ok());
}

void ObservedVolume::reset() {
  std::fill(seen_.begin(), seen_.end(), 0);
  observed_count_ = observed_occupied_count_ = observed_reachable_count_ = 0;
}

bool ObservedVolume::observed(const Eigen::Vector3i& v) const {
  return grid_->geometry().contains(v) && seen_[static_cast<size_t>(grid_->geometry().linear(v))];
}

double ObservedVolume::explored_gt_m3() const {
  return observed_count_ * grid_->geometry().voxel_volume_m3();
}

double ObservedVolume::reachable_fraction() const {
  return grid_->reachable_count() == 0
             ? 0.0
             : static_cast<double>(observed_reachable_count_) / grid_->reachable_count();
}

void ObservedVolume::mark(int64_t linear) {
  uint8_t& s = seen_[static_cast<size_t>(linear)];
  if (s) return;
  s = 1;
  ++observed_count_;
  if (grid_->occupied_linear(linear)) ++observed_occupied_count_;
  if (grid_->reachable_linear(linear)) ++observed_reachable_count_;
}

void ObservedVolume::add_ray(const Eigen::Vector3d& from_m, const Eigen::Vector3d& to_m,
                             bool mark_end) {
  const GridGeometry& geo = grid_->geometry();
  const Eigen::Vector3d lo = geo.origin_m, hi = geo.max_m();
  const Eigen::Vector3d dir = to_m - from_m;
  // Slab clipping of the segment to the grid box.
  double t0 = 0.0, t1 = 1.0;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(dir[a]) < 1e-15) {
      if (from_m[a] < lo[a] || from_m[a] >= hi[a]) return;
      continue;
    }
    double ta = (lo[a] - from_m[a]) / dir[a], tb = (hi[a] - from_m[a]) / dir[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return;
  }
  const Eigen::Vector3d p0 = from_m + t0 * dir;
  const Eigen::Vector3i v0 =
      geo.voxel_of(p0).cwiseMax(0).cwiseMin(geo.dims - Eigen::Vector3i::Ones());
  const Eigen::Vector3i end = geo.voxel_of(to_m);
  const int64_t end_linear = geo.contains(end) ? geo.linear(end) : -1;
  // Scalar DDA state: voxel coordinate, linear index, and per axis the step, the linear
  // stride, the ray parameter of the next boundary and the parameter span of one voxel.
  int v[3] = {v0.x(), v0.y(), v0.z()};
  const int dims[3] = {geo.dims.x(), geo.dims.y(), geo.dims.z()};
  const int64_t strides[3] = {1, dims[0], int64_t{dims[0]} * dims[1]};
  int step[3];
  int64_t lstep[3];
  double t_max[3], t_delta[3];
  for (int a = 0; a < 3; ++a) {
    if (dir[a] > 0.0) {
      step[a] = 1;
      t_delta[a] = geo.resolution_m / dir[a];
      t_max[a] = (geo.origin_m[a] + (v[a] + 1) * geo.resolution_m - from_m[a]) / dir[a];
    } else if (dir[a] < 0.0) {
      step[a] = -1;
      t_delta[a] = -geo.resolution_m / dir[a];
      t_max[a] = (geo.origin_m[a] + v[a] * geo.resolution_m - from_m[a]) / dir[a];
    } else {
      step[a] = 0;
      t_delta[a] = kInf;
      t_max[a] = kInf;
    }
    lstep[a] = step[a] * strides[a];
  }
  int64_t linear = geo.linear(v0);
  uint8_t* seen = seen_.data();
  while (true) {
    if (linear == end_linear) {
      if (mark_end) mark(linear);
      return;
    }
    if (!seen[linear]) mark(linear);
    const int a =
        t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    if (t_max[a] > t1) return;
    v[a] += step[a];
    if (v[a] < 0 || v[a] >= dims[a]) return;
    linear += lstep[a];
    t_max[a] += t_delta[a];
  }
}

common::Status ObservedVolume::add_depth_frame(const Eigen::Isometry3d& T_world_camera,
                                               const DepthCameraModel& camera,
                                               std::span<const float> depth_m) {
  if (common::Status s = common::validate(camera); !s.ok()) {
    return common::Error{"observed volume: " + s.error().message};
  }
  const size_t expected = static_cast<size_t>(camera.width) * static_cast<size_t>(camera.height);
  if (depth_m.size() != expected) {
    return common::Error{"observed volume: depth image has " + std::to_string(depth_m.size()) +
                         " pixels, expected " + std::to_string(expected)};
  }
  const Eigen::Vector3d origin = T_world_camera.translation();
  const Eigen::Matrix3d R = T_world_camera.linear();
  const int stride = config_.pixel_stride;
  for (int v = 0; v < camera.height; v += stride) {
    const double y = (v - camera.cy) / camera.fy;
    for (int u = 0; u < camera.width; u += stride) {
      const double d =
          static_cast<double>(depth_m[static_cast<size_t>(v) * static_cast<size_t>(camera.width) +
                                      static_cast<size_t>(u)]);
      const Eigen::Vector3d ray_c((u - camera.cx) / camera.fx, y, 1.0);
      const bool valid = std::isfinite(d) && d > 0.0 && d >= camera.min_range_m;
      if (valid && d <= camera.max_range_m) {
        add_ray(origin, origin + R * (ray_c * d), true);
      } else if ((valid && d > camera.max_range_m) || config_.no_return_is_free_to_max_range) {
        add_ray(origin, origin + R * (ray_c * camera.max_range_m), false);
      }
    }
  }
  return common::ok_status();
}

}  // namespace sage::sim::eval
