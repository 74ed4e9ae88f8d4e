// The simulator core (no DDS): a scene rendered by Embree, a vehicle that follows
// commanded trajectories under EPEE's limits, and the ground-truth coverage and
// trajectory record that the evaluator scores. Time advances only in step(); the
// same scene, start, config and commands give bit-identical frames.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "components/common/config_fwd.h"
#include "components/common/odometry.h"
#include "components/common/result.h"
#include "sim/eval/coverage_grid.h"
#include "sim/eval/metrics.h"
#include "sim/render/camera.h"
#include "sim/render/renderer.h"
#include "sim/scene/scene.h"
#include "sim/vehicle/vehicle.h"

namespace sage::sim {

struct SimConfig {
  std::string camera_rig = "epee";  // "epee" (640x480, fx=fy=320) | "starling2"
  double odometry_rate_hz = 30.0;   // one simulation tick per odometry message
  int camera_every_n_ticks = 2;     // camera frames at odometry_rate / n (15 Hz)
  // Colour (+ instance) images on every Nth camera frame only (depth on all): what a link
  // that ships every Nth colour frame gives the CLIP server (the VOXL bridge's option).
  // 1 = every camera frame; each skipped colour frame is a render and ~2 MB not sent.
  int color_every_n_frames = 1;
  // Colour (+ instance) frames this many ticks after the camera frame they belong to: 0 = the
  // same instant as depth (one RGB-D camera); > 0 = an independent colour camera (the VOXL's
  // hi-res camera beside its ToF), its frames rendered at their own tick and pose and stamped
  // with them. Must be < camera_every_n_ticks.
  int color_offset_ticks = 0;
  double max_mission_s = 600.0;            // the mission is cut (not completed) past this
  double depth_noise_sigma_m_at_1m = 0.0;  // sigma = this * z^2, 0 = noiseless
  double depth_dropout_probability = 0.0;
  int render_threads = 2;
  int coverage_pixel_stride = 4;  // px, ground-truth observed-volume ray stride (4 keeps 99.9 %)
  double start_height_m = 1.2;    // m above the floor for the start pose
  VehicleConfig vehicle;
  eval::CoverageGridConfig coverage;
};
void declare_config(SimConfig& c, common::ConfigDeclarer& d);

// What the sensors produce at one tick.
struct SimFrame {
  uint64_t tick = 0;
  common::Time stamp;
  common::Odometry odometry;
  bool has_camera = false;
  bool has_color = false;    // colour + instance images too (every Nth camera frame; with
                             // color_offset_ticks, on a tick of its own without depth)
  render::RigImages images;  // depth valid when has_camera, colour when has_color
};

class Simulator {
 public:
  // Errors: invalid config, a start pose in collision, an empty scene.
  static common::Result<std::unique_ptr<Simulator>> create(Scene scene, const StartPose& start,
                                                           const SimConfig& config,
                                                           uint64_t noise_seed);
  ~Simulator();

  // The first call returns tick 0 (the start state) without moving; every later call
  // advances the vehicle by one tick and returns the new sensor data.
  const SimFrame& step();
  common::Status command(const PolyTrajectory& trajectory);
  common::Status command(const Setpoint& setpoint);

  common::Time now() const { return frame_.stamp; }
  common::Time start_time() const { return start_time_; }
  double tick_s() const { return 1.0 / config_.odometry_rate_hz; }
  bool timed_out() const;
  const Scene& scene() const { return scene_; }
  const render::CameraRig& rig() const { return rig_; }
  const SimConfig& config() const { return config_; }
  const VehicleModel& vehicle() const { return *vehicle_; }

  // Evaluation record.
  const eval::Trajectory& trajectory() const { return trajectory_; }
  int32_t collisions() const;
  double explored_gt_m3() const { return observed_->explored_gt_m3(); }
  double reachable_m3() const { return grid_.reachable_m3(); }
  // Observed reachable voxels / reachable voxels (the coverage of the mission).
  double reachable_covered() const { return observed_->reachable_fraction(); }

  // The instant simulation time starts at (0 means "unset" to ROS tools).
  static common::Time epoch() { return common::Time::from_seconds(1.0); }

 private:
  Simulator(Scene scene, const SimConfig& config, render::CameraRig rig,
            eval::GroundTruthGrid grid);
  void sense();

  Scene scene_;
  SimConfig config_;
  render::CameraRig rig_;
  eval::DepthCameraModel depth_model_;  // rig_.depth for the coverage ray marcher
  eval::GroundTruthGrid grid_;
  std::unique_ptr<eval::ObservedVolume> observed_;
  std::unique_ptr<render::Renderer> renderer_;
  std::unique_ptr<VehicleModel> vehicle_;
  uint64_t noise_seed_ = 0;
  bool started_ = false;
  common::Time start_time_;
  SimFrame frame_;
  eval::Trajectory trajectory_;
};

// The start pose of trial `seed`: one of the scene's most open start candidates,
// with a heading drawn uniformly, both from the seed (std::mt19937_64).
common::Result<StartPose> seeded_start(const Scene& scene, uint64_t seed, double height_m);

// Triangles of the scene for the renderer: structure as instance 0 / category 0,
// objects by instance id and a stable category index.
render::TriangleScene triangle_scene(const Scene& scene);

}  // namespace sage::sim
