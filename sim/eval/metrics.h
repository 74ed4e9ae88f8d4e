// Mission metrics of the paper (§4.1 "Setup and metrics", Table "full"): duration, path
// length, explored volume, and per proximity threshold the time to the first relevant
// object (T_1st), reached / total relevant instances (R/T) and whether all were reached
// (All). An object is reached when the vehicle comes within the threshold of the object's
// ground-truth bounding box (Euclidean distance from the vehicle position to the ORIENTED box,
// 0 inside).
//
// Between two trajectory samples the position is linear in time, so reach times are the exact
// crossing times on that polyline (not the next sample's time).
#pragma once

#include <cstdint>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "components/common/config_fwd.h"
#include "components/common/time.h"
#include "sim/scene/scene.h"

namespace sage::sim::eval {

struct TrajectorySample {
  common::Time stamp;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // vehicle (body origin), world ENU
};
using Trajectory = std::vector<TrajectorySample>;

// A ground-truth relevant instance.
struct TargetObject {
  int32_t instance_id = 0;
  std::string category;
  OrientedBox bounds;  // the object's bounding box (SceneObject::bounds)
};

// Objects of the scene whose category is in `categories` (e.g. from
// CategoryTable::relevant_categories(query)), in scene order.
std::vector<TargetObject> relevant_targets(const Scene& scene,
                                           const std::set<std::string>& categories);

// Distance from p to the oriented box (0 inside); sage::sim::distance.
double distance_to_box(const OrientedBox& box, const Eigen::Vector3d& p);

// Sum of segment lengths (m).
double path_length_m(std::span<const TrajectorySample> trajectory);

// First time the polyline comes within threshold_m of `box`, and where.
struct ReachEvent {
  common::Time stamp;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
};
std::optional<ReachEvent> first_reach(std::span<const TrajectorySample> trajectory,
                                      const OrientedBox& box, double threshold_m);

struct ThresholdMetrics {
  double threshold_m = 0.0;
  // Seconds from mission start to the first relevant object; nullopt if none was reached.
  // 0 with within_at_start = true if a relevant object is within the threshold at the start
  // (the paper prints "--" then).
  std::optional<double> t_first_s;
  bool within_at_start = false;
  std::optional<Eigen::Vector3d> first_reach_position_m;
  int32_t first_instance_id = 0;  // 0 if none
  int32_t reached = 0;
  int32_t total = 0;
  // Per target (same order as the input targets): seconds from mission start, or nullopt.
  std::vector<std::optional<double>> target_reach_s;
  bool all_reached() const { return total > 0 && reached == total; }
};

ThresholdMetrics threshold_metrics(std::span<const TrajectorySample> trajectory,
                                   std::span<const TargetObject> targets, double threshold_m,
                                   common::Time mission_start);

// Mean / p95 / max; all nullopt for an empty input. p95 interpolates linearly between order
// statistics (numpy's default): x[floor(h)] + (h - floor(h)) (x[floor(h)+1] - x[floor(h)]),
// h = 0.95 (n - 1).
struct SampleStats {
  std::optional<double> mean, p95, max;
};
SampleStats sample_stats(std::span<const double> values);

struct MetricsConfig {
  std::vector<double> thresholds_m = {1.0, 1.5};  // proximity thresholds (paper: 1 m, 1.5 m)
};
void declare_config(MetricsConfig& c, common::ConfigDeclarer& d);

// Everything the simulator knows at the end of a mission.
struct MissionInputs {
  Trajectory trajectory;              // time-ordered; the first sample is the mission start
  std::vector<TargetObject> targets;  // relevant instances for the query
  std::optional<common::Time> end;    // mission end (default: last trajectory sample)
  int32_t collisions = 0;
  bool completed = false;          // the planner reported exploration finished
  double wall_s = 0.0;             // wall-clock seconds the run took
  double explored_m3 = 0.0;        // the planner's explored (known) volume
  double explored_gt_m3 = 0.0;     // ObservedVolume::explored_gt_m3()
  double reachable_m3 = 0.0;       // GroundTruthGrid::reachable_m3()
  double reachable_covered = 0.0;  // ObservedVolume::reachable_fraction(), 0..1
  std::vector<double> replan_ms;   // planner replanning times
  // CLIP patch grids the planner fused / refused (its last MissionStatus_; 0 for falcon).
  int64_t patches_fused = 0, patches_rejected = 0;
};

struct MissionMetrics {
  double duration_s = 0.0;
  double path_m = 0.0;
  int32_t collisions = 0;
  bool completed = false;
  double wall_s = 0.0;
  double explored_m3 = 0.0;
  double explored_gt_m3 = 0.0;
  double reachable_m3 = 0.0;
  double reachable_covered = 0.0;            // observed fraction of the reachable volume
  int32_t total = 0;                         // relevant instances
  std::vector<ThresholdMetrics> thresholds;  // config order
  SampleStats replan_ms;
  int64_t patches_fused = 0, patches_rejected = 0;
};

// Errors: invalid config, empty trajectory, trajectory not time-ordered, non-finite positions.
common::Result<MissionMetrics> compute_mission_metrics(const MissionInputs& inputs,
                                                       const MetricsConfig& config = {});

}  // namespace sage::sim::eval
