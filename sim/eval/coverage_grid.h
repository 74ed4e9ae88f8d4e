// Ground-truth coverage of a mission (paper §4.1, "Vol."): a voxel grid of the scene inside
// the task box, the volume a drone of a given radius can reach from its start, and an
// accumulator of the voxels the depth camera has seen.
//
// Grid: origin = task_box.min, voxel (i, j, k) = [origin + res * (i, j, k), + res), centre
// at origin + res * (i + 0.5, ...); dims = ceil(task_box size / res). Voxels overhanging the
// task box max face are full voxels (their centre may lie outside the box by < res / 2).
//
// Occupancy (decision): a voxel is occupied if its CENTRE lies inside any structure box or
// object part (exact point-in-oriented-box), or if a box THINNER than one voxel along one of
// its axes (window panes, 1 cm ProcTHOR walls) overlaps the voxel cube (separating-axis
// test). Centre sampling keeps volumes unbiased; the thin-box rule keeps panes and thin walls
// from being stepped through. Any box at least one voxel thick leaves no 6-connected tunnel.
// Mesh triangles (Scene::meshes; surfaces without an inside): a voxel is occupied if a
// triangle meets the voxel cube (exact triangle-box separating-axis test, closed cube, 1e-9 m
// slack), so a closed mesh leaves no 6-connected tunnel; the inside of a closed mesh object
// is not occupied but cannot be reached from outside.
//
// Clearance: a voxel is clear if the exact Euclidean distance from its centre to every solid
// box and every triangle (inside or outside the task box) is at least drone_radius_m
// (inclusive, 1e-9 m slack).
//
// Reachable: clear voxels inside the task box connected (6-neighbourhood, through clear
// voxels) to the start voxel. reachable_m3 = count * res^3: the denominator of coverage.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "components/common/config_fwd.h"
#include "components/common/result.h"
#include "sim/scene/scene.h"

namespace sage::sim::eval {

struct CoverageGridConfig {
  double resolution_m = 0.1;     // voxel edge
  double drone_radius_m = 0.15;  // clearance of reachable voxel centres
};
void declare_config(CoverageGridConfig& c, common::ConfigDeclarer& d);

// Index arithmetic of a regular grid (no storage).
struct GridGeometry {
  Eigen::Vector3d origin_m = Eigen::Vector3d::Zero();  // min corner of voxel (0, 0, 0)
  double resolution_m = 0.1;
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();

  int64_t size() const { return int64_t{dims.x()} * dims.y() * dims.z(); }
  bool contains(const Eigen::Vector3i& v) const {
    return (v.array() >= 0).all() && (v.array() < dims.array()).all();
  }
  // Precondition: contains(v).
  int64_t linear(const Eigen::Vector3i& v) const {
    return (int64_t{v.z()} * dims.y() + v.y()) * dims.x() + v.x();
  }
  // Voxel containing p (floor); may lie outside the grid.
  Eigen::Vector3i voxel_of(const Eigen::Vector3d& p) const;
  Eigen::Vector3d center_of(const Eigen::Vector3i& v) const;
  double voxel_volume_m3() const { return resolution_m * resolution_m * resolution_m; }
  Eigen::Vector3d max_m() const { return origin_m + resolution_m * dims.cast<double>(); }
};

// Immutable ground truth: occupancy, clearance and reachability inside the task box.
// Move-only (a house at 0.1 m is a few hundred thousand voxels).
class GroundTruthGrid {
 public:
  // From a scene: solids = every structure box, every object part and every mesh triangle;
  // the task box is scene.task_box. Errors: invalid config, empty task box, start outside the
  // task box, or no clear voxel at the start (searched within one voxel of the start's voxel).
  static common::Result<GroundTruthGrid> build(const Scene& scene, const Eigen::Vector3d& start_m,
                                               const CoverageGridConfig& config);
  // Same from explicit solids (tests, other scene sources).
  static common::Result<GroundTruthGrid> build(std::span<const OrientedBox> solids,
                                               const AxisAlignedBox& task_box,
                                               const Eigen::Vector3d& start_m,
                                               const CoverageGridConfig& config);
  // Same with triangle meshes in addition to the boxes.
  static common::Result<GroundTruthGrid> build(std::span<const OrientedBox> solids,
                                               std::span<const MeshSurface> meshes,
                                               const AxisAlignedBox& task_box,
                                               const Eigen::Vector3d& start_m,
                                               const CoverageGridConfig& config);

  GroundTruthGrid(GroundTruthGrid&&) = default;
  GroundTruthGrid& operator=(GroundTruthGrid&&) = default;
  GroundTruthGrid(const GroundTruthGrid&) = delete;
  GroundTruthGrid& operator=(const GroundTruthGrid&) = delete;

  const GridGeometry& geometry() const { return geometry_; }
  const CoverageGridConfig& config() const { return config_; }
  const Eigen::Vector3i& start_voxel() const { return start_voxel_; }

  // Preconditions: geometry().contains(v).
  bool occupied(const Eigen::Vector3i& v) const { return flags_[index(v)] & kOccupied; }
  bool clear(const Eigen::Vector3i& v) const { return flags_[index(v)] & kClear; }
  bool reachable(const Eigen::Vector3i& v) const { return flags_[index(v)] & kReachable; }
  bool occupied_linear(int64_t i) const { return flags_[static_cast<size_t>(i)] & kOccupied; }
  bool reachable_linear(int64_t i) const { return flags_[static_cast<size_t>(i)] & kReachable; }

  int64_t occupied_count() const { return occupied_count_; }
  int64_t free_count() const { return geometry_.size() - occupied_count_; }
  int64_t clear_count() const { return clear_count_; }
  int64_t reachable_count() const { return reachable_count_; }
  double occupied_m3() const { return occupied_count_ * geometry_.voxel_volume_m3(); }
  double free_m3() const { return free_count() * geometry_.voxel_volume_m3(); }
  double reachable_m3() const { return reachable_count_ * geometry_.voxel_volume_m3(); }

 private:
  static constexpr uint8_t kOccupied = 1, kClear = 2, kReachable = 4;
  GroundTruthGrid() = default;
  size_t index(const Eigen::Vector3i& v) const { return static_cast<size_t>(geometry_.linear(v)); }

  GridGeometry geometry_;
  CoverageGridConfig config_;
  std::vector<uint8_t> flags_;
  Eigen::Vector3i start_voxel_ = Eigen::Vector3i::Zero();
  int64_t occupied_count_ = 0, clear_count_ = 0, reachable_count_ = 0;
};

// Depth camera intrinsics as the evaluator needs them. Depth convention (as the renderer's):
// the value is the optical-frame z of the hit (not the ray length); the ray through pixel
// (u, v) has optical direction ((u - cx) / fx, (v - cy) / fy, 1); optical frame x right,
// y down, z forward.
struct DepthCameraModel {
  int width = 0;                                  // px
  int height = 0;                                 // px
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;  // px
  double min_range_m = 0.1;                       // depth below this: no return
  double max_range_m = 5.0;                       // depth above this: truncated here, no hit voxel
};
void declare_config(DepthCameraModel& c, common::ConfigDeclarer& d);

struct ObservedVolumeConfig {
  // px: every pixel_stride-th column and row is cast. Keep the ray spacing at max range,
  // pixel_stride * max_range_m / fx, below the voxel size (EPEE, 0.1 m: 4 -> 6 cm at 5 m;
  // 16x fewer rays than 1 and within 0.2 % of its volume).
  int pixel_stride = 4;
  // No return (0, NaN, inf, or below min_range_m): false = the pixel tells nothing (default,
  // the planners' behaviour); true = free up to max_range_m along the ray.
  bool no_return_is_free_to_max_range = false;
};
void declare_config(ObservedVolumeConfig& c, common::ConfigDeclarer& d);

// Accumulates the voxels seen by depth frames: every voxel a ray traverses from the camera to
// its hit (free ones on the way, and the voxel containing the hit point). explored_gt_m3 =
// observed voxels (free and occupied, like the planner's "known voxels") * res^3.
// Holds a reference to `grid`, which must outlive it.
class ObservedVolume {
 public:
  ObservedVolume(const GroundTruthGrid& grid, const ObservedVolumeConfig& config);

  // depth_m: row-major, width * height floats. Errors: size mismatch, bad intrinsics.
  common::Status add_depth_frame(const Eigen::Isometry3d& T_world_camera,
                                 const DepthCameraModel& camera, std::span<const float> depth_m);
  // One ray from `from_m` to `to_m` (world); the voxel containing `to_m` is marked iff
  // mark_end. The segment is clipped to the grid. 3-D DDA (Amanatides & Woo).
  void add_ray(const Eigen::Vector3d& from_m, const Eigen::Vector3d& to_m, bool mark_end);

  bool observed(const Eigen::Vector3i& v) const;
  int64_t observed_count() const { return observed_count_; }
  int64_t observed_occupied_count() const { return observed_occupied_count_; }
  int64_t observed_reachable_count() const { return observed_reachable_count_; }
  double explored_gt_m3() const;
  // Observed reachable voxels / reachable voxels (0 when nothing is reachable).
  double reachable_fraction() const;
  void reset();

 private:
  void mark(int64_t linear);

  const GroundTruthGrid* grid_;
  ObservedVolumeConfig config_;
  std::vector<uint8_t> seen_;
  int64_t observed_count_ = 0, observed_occupied_count_ = 0, observed_reachable_count_ = 0;
};

}  // namespace sage::sim::eval
