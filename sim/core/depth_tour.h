// Depth frames along a scene's scripted tour, rendered offline (no vehicle dynamics, no
// DDS): the realistic, deterministic workload of the mapping and planning benchmarks and
// of tests that need a map "as a mission builds it".
//
//   Result<DepthTour> tour = render_depth_tour("builtin:apartment", {.frames = 30});
//   for (const DepthTourFrame& f : tour->frames) map.integrate_depth(f.depth, tour->K, f.T_world_camera);
//
// Frames are evenly spaced in time over the tour (seeded start and room order), EPEE camera
// (640x480, fx = fy = 320, 0.1-5 m), 32FC1 depth in metres (NaN = no return), level body at
// the setpoint's position and yaw, camera pose = T_world_body * T_body_camera.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "components/common/frames.h"
#include "components/common/image.h"
#include "components/common/result.h"
#include "components/common/time.h"

namespace sage::sim {

struct DepthTourOptions {
  int frames = 30;            // frames over the whole tour, >= 1
  uint64_t seed = 1;          // start pose and room order
  double flight_height_m = 1.2;
  int render_threads = 2;     // rendering is set-up work, not what benchmarks time
  // Called after each rendered frame (i, n) — progress output for long runs; may be empty.
  std::function<void(int, int)> progress;
};

struct DepthTourFrame {
  common::Time stamp;
  common::Image depth;  // 32FC1, metres
  Eigen::Isometry3d T_world_camera = Eigen::Isometry3d::Identity();  // optical frame
  Eigen::Isometry3d T_world_body = Eigen::Isometry3d::Identity();
};

struct DepthTour {
  std::string description;  // "builtin:apartment, scripted tour (93 s), 30 frames"
  common::PinholeIntrinsics K;
  Eigen::Vector3d task_box_min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d task_box_max_m = Eigen::Vector3d::Zero();
  double duration_s = 0.0;
  std::vector<DepthTourFrame> frames;
};

// Errors: unknown scene spec, no valid start, a tour that cannot be planned, frames < 1.
common::Result<DepthTour> render_depth_tour(const std::string& scene_spec,
                                            const DepthTourOptions& options);

}  // namespace sage::sim
