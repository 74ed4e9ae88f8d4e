// One FTU planning iteration (ftu-reference.md "One planning iteration"; docs/ftu.md), core,
// no DDS: sample candidates (sampler.h), a path to each (our voxel A*; partial paths
// accepted: an unreachable candidate is replaced by the nearest reachable point on the line
// back to the robot), the ray image and best yaw at the path's end (gains.h), utility
// U = gain / max(t_path, t_yaw); the argmax is the next goal. Greedy, one goal at a time,
// no tour ordering - what makes FTU slow and what the baseline reproduces. The current pose
// (candidate 0) counts only with a yaw change above the goal yaw tolerance (ours: a plan that
// neither moves nor turns would repeat forever).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "components/common/clock.h"
#include "components/common/config_fwd.h"
#include "components/common/result.h"
#include "components/detection/detection.h"
#include "components/ftu/gains.h"
#include "components/ftu/object_map.h"
#include "components/ftu/sampler.h"
#include "components/mapping/voxel_map.h"
#include "components/planning/frontiers.h"
#include "components/planning/voxel_astar.h"

namespace sage::ftu {

struct FtuConfig {
  // FTU's gains with far_m = our depth range (the integrator's max_ray_length_m, 5 m; FTU
  // cast to 10 m in Habitat): unknown space the camera cannot reach from a pose is no gain
  // there, or the current pose would keep its gain forever.
  GainConfig gains = [] {
    GainConfig g;
    g.far_m = 5.0;
    return g;
  }();
  SamplerConfig sampler;
  ObjectMapConfig objects;
  planning::VoxelAstarConfig astar = [] {
    planning::VoxelAstarConfig c;
    c.grid_step_m = 0.2;
    c.max_expansions = 60000;
    return c;
  }();
  // ESDF along the path: A* first asks for path_clearance_m, then (a doorway, a corridor)
  // for min_path_clearance_m, which goals need too. 0.45 m keeps the smoothed trajectory
  // off walls (its check's safety radius is 0.3 m and the spline cuts corners); 0.3 m
  // alone made paths whose trajectories the check refused, 0.45 m alone closed doorways.
  double path_clearance_m = 0.45;
  double min_path_clearance_m = 0.3;
  // A goal the explorer could not fly to (reject_goal: its trajectory was refused) is not
  // chosen again within this radius for this many iterations (ours: FTU resamples, but a
  // map that does not change while the vehicle stands gives the same argmax again).
  double rejected_goal_radius_m = 0.5;
  int rejected_goal_iterations = 10;
  double partial_step_m = 0.2;  // partial paths: back off towards the robot in these steps
  double pose_history_cell_m = 0.5;
  // Stop and go: the next plan starts when the vehicle is at the goal within these (FTU:
  // 0.2 m xy, 0.2 m z, 5 deg yaw) and a depth frame was integrated there.
  double goal_tolerance_xy_m = 0.2;
  double goal_tolerance_z_m = 0.2;
  double goal_tolerance_yaw_deg = 5.0;
  // ... or, when the vehicle cannot settle that well, this long after the trajectory ended.
  double settle_timeout_s = 2.0;
  // The detector's closed class set: a query outside it is refused ("ftu is closed-set").
  std::vector<std::string> classes = detection::coco_indoor_classes();
  double min_confidence = 0.75;  // FTU's detection filters
  double min_mask_fraction = 0.02;
  uint64_t seed = 0;  // candidate sampling
};
void declare_config(FtuConfig& c, common::ConfigDeclarer& d);

// The closed-set check of a query: ok, or "ftu is closed-set: 'plant' is not one of ...".
common::Status check_query(const FtuConfig& c, const std::string& query);

struct FtuChoice {
  Candidate candidate;                               // what was sampled (kind, id, position)
  Eigen::Vector3d goal_m = Eigen::Vector3d::Zero();  // the path's end
  double yaw_rad = 0.0;
  double gain = 0.0, utility = 0.0, path_length_m = 0.0, time_s = 0.0;
  std::vector<Eigen::Vector3d> path;  // robot .. goal
  bool partial = false;               // the candidate itself was not reachable
};

struct FtuIteration {
  std::optional<FtuChoice> choice;  // nullopt: nothing worth flying to (finished or stuck)
  int candidates = 0, reachable = 0;
  int frontier_samples = 0, unfinished_objects = 0;
  int frontiers_left = 0;  // not tiny, with or without a viewpoint
  // No frontier left (a dormant one, without a viewpoint yet, still counts: at the start
  // every frontier may be one) and every object finished: our stop rule.
  bool finished = false;
  std::string message;
};

class FtuPlanner {
 public:
  static common::Result<FtuPlanner> create(const FtuConfig& config, const common::Clock& clock);

  // One iteration from the robot at `robot_m` with yaw `robot_yaw_rad`. Frontier samples are
  // the viewpoints of `frontiers` (not dormant, not tiny); the camera's field of view gives
  // the ray image's rows and the yaw window.
  common::Result<FtuIteration> plan(const mapping::VoxelMap& map,
                                    const std::vector<const planning::Frontier*>& frontiers,
                                    const ObjectMap& objects, const PoseHistory& history,
                                    const Eigen::Vector3d& robot_m, double robot_yaw_rad,
                                    double horizontal_fov_rad, double vertical_fov_rad);
  // The explorer could not fly to `goal_m` (trajectory refused): skip goals within
  // rejected_goal_radius_m of it for the next rejected_goal_iterations iterations.
  void reject_goal(const Eigen::Vector3d& goal_m);
  size_t rejected_goals() const { return rejected_.size(); }
  const FtuConfig& config() const { return config_; }

 private:
  FtuPlanner(const FtuConfig& c, planning::VoxelAstar astar)
      : config_(c), astar_(std::move(astar)), rng_(c.seed) {}
  FtuConfig config_;
  planning::VoxelAstar astar_;
  UnitRandom rng_;
  struct Rejected {
    Eigen::Vector3d goal_m;
    int64_t until_iteration;  // skipped while iteration_ < this
  };
  std::vector<Rejected> rejected_;
  int64_t iteration_ = 0;
  bool is_rejected(const Eigen::Vector3d& goal_m) const;
};

}  // namespace sage::ftu
