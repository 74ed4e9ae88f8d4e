// FTU's objects and observation distances on our map (docs/ftu.md), core, no DDS.
//
// FTU keeps one TSDF submap per object instance and marks an object finished when > 90 % of
// it has been integrated at the finest scale. Here (a documented substitution) an object is
// the set of map voxels its detections' pixels fell in, each with d_min, the closest
// distance it was observed from; the background keeps d_min per block of
// background_block_m. Per integrated RGB-D frame (semantics::DepthFrame: depth, its camera,
// its pose and the colour camera the detections were made on):
//   1. every pixel_stride-th depth pixel with a return is back-projected to its voxel and
//      projected into the colour image;
//   2. a detection's sample set is the samples inside its mask; an object's sample set is
//      the samples whose voxel it owns (its rendering in this frame, occlusion included:
//      only what the depth sees);
//   3. a detection joins the object with the largest mask IoU of the two sample sets when
//      that IoU > iou_threshold (FTU: 0.25), else it founds a new object;
//   4. the detection's voxels join the object (a voxel belongs to the first object that
//      claimed it); every sample's voxel of an object updates that voxel's d_min, every other
//      sample the background block's.
// An object is finished when more than finished_fraction (0.9) of its voxels have d_min <=
// object_distance_m (FTU's d* = 1 m: "observed from close enough").
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "components/common/config_fwd.h"
#include "components/common/result.h"
#include "components/detection/detection.h"
#include "components/ftu/gains.h"
#include "components/mapping/voxel_map.h"
#include "components/semantics/depth_frame.h"

namespace sage::ftu {

struct ObjectMapConfig {
  double iou_threshold = 0.25;      // FTU's detection-to-object association
  double finished_fraction = 0.9;   // FTU: > 90 % observed close enough
  double object_distance_m = 1.0;   // d* of objects (the gains' object_distance_m)
  double background_block_m = 0.8;  // background d_min cells
  int pixel_stride = 2;             // px, depth samples per frame
  uint32_t min_object_samples = 4;  // a detection with fewer depth samples founds nothing
  // Ours (FTU has no such rule and runs to a time cap): an object the vehicle has flown to
  // max_stalled_visits times in a row without its observed fraction growing by
  // min_visit_progress is given up on (it stops drawing samples; the stop rule counts it as
  // finished): parts of an object no pose within d* sees (its back to a wall, its underside)
  // would otherwise keep the mission going forever.
  int max_stalled_visits = 3;
  double min_visit_progress = 0.02;
};
void declare_config(ObjectMapConfig& c, common::ConfigDeclarer& d);

struct ObjectInstance {
  uint64_t id = 0;
  std::string label;
  std::unordered_map<size_t, float> d_min;  // map voxel linear index -> m
  Eigen::Vector3d centroid_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d box_min_m = Eigen::Vector3d::Zero(), box_max_m = Eigen::Vector3d::Zero();
  uint64_t detections = 0;
  double observed_fraction = 0.0;  // voxels with d_min <= object_distance_m
  bool finished = false;
  bool abandoned = false;  // max_stalled_visits visits without progress
  int stalled_visits = 0;
  double fraction_at_last_visit = 0.0;
};

struct IntegrateReport {
  uint64_t samples = 0;  // depth samples with a return
  uint32_t joined = 0;   // detections associated with an existing object
  uint32_t founded = 0;  // new objects
  uint32_t ignored = 0;  // detections with too few depth samples
};

class ObjectMap final : public ObservationDistances {
 public:
  static common::Result<ObjectMap> create(const ObjectMapConfig& config);

  // One RGB-D frame with the (filtered) detections of its colour frame. Errors (nothing
  // changes): an invalid frame, a detection frame of another colour image size.
  common::Result<IntegrateReport> integrate(const semantics::DepthFrame& frame,
                                            const detection::DetectionFrame& detections,
                                            const mapping::VoxelMap& map);

  const std::vector<ObjectInstance>& objects() const { return objects_; }
  // Not finished and not abandoned: what the sampler draws and the stop rule waits for.
  std::vector<const ObjectInstance*> unfinished() const;
  // The vehicle has arrived at a goal chosen for object `id` (no-op for an unknown id).
  void record_visit(uint64_t id);
  size_t background_blocks() const { return background_.size(); }

  // ObservationDistances: the voxel or one of its 6 face neighbours (a surface voxel of the
  // map and the voxel a depth point fell in may differ by one).
  std::optional<double> object_min_distance(const Eigen::Vector3i& voxel) const override;
  std::optional<double> background_min_distance(const Eigen::Vector3i& voxel) const override;

 private:
  explicit ObjectMap(const ObjectMapConfig& c) : config_(c) {}
  int64_t block_key(const Eigen::Vector3d& p) const;
  void refresh(ObjectInstance& o, const mapping::VoxelMap& map) const;

  ObjectMapConfig config_;
  const mapping::VoxelMap* map_ = nullptr;  // of the last integrate(): index <-> position
  std::vector<ObjectInstance> objects_;
  std::unordered_map<size_t, uint32_t> owner_;  // voxel index -> index into objects_
  std::unordered_map<int64_t, float> background_;
  uint64_t next_id_ = 1;
};

// Rays whose depth was invalid from each pose-history cell (FTU's pose-history mask):
// per cell of cell_m, a RayMask of the gains' ray image layout. observe() marks, for the
// frame's camera cell, the rays of its no-return depth pixels.
class PoseHistory {
 public:
  PoseHistory(double cell_m, const GainConfig& gains, double vertical_fov_rad, int pixel_stride);
  void observe(const semantics::DepthFrame& frame);
  // The mask at `position_m` (empty when the cell was never visited).
  RayMask mask_at(const Eigen::Vector3d& position_m) const;
  // Share of the masked rays there: FTU's rejection probability of a candidate.
  double masked_share(const Eigen::Vector3d& position_m) const;
  size_t cells() const { return cells_.size(); }

 private:
  int64_t key(const Eigen::Vector3d& p) const;
  double cell_m_;
  int rows_, cols_, stride_;
  std::vector<double> elevations_;  // row centres, top to bottom
  double half_row_rad_;
  std::unordered_map<int64_t, RayMask> cells_;
};

}  // namespace sage::ftu
