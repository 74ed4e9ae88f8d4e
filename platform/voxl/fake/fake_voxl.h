// A fake VOXL 2 for tests and bench work without a vehicle (project code, no ModalAI
// library): the simulator (Starling 2 camera rig) in real time behind the MPA pipes of a
// Starling 2, in the exact packet layouts:
//
//   tof_pc                 point_cloud_metadata_t + XYZ floats, ToF camera frame
//   hires_small_color      camera_image_metadata_t + NV12, the hi-res camera at half size
//                          (a full 1024x768 NV12 frame, 1.2 MB, exceeds the 1 MiB FIFO an
//                          unprivileged process may have; vehicles serve both)
//   vvhub_body_wrt_local   pose_vel_6dof_t, body FRD in local NED
//   <root>/extrinsics.conf body -> tof, hires, imu_apps (VOXL FRD / RPY convention)
//
// and the voxl-vision-hub side of plan_msgs: a client of the planner's pipe that decodes
// trajectory_t (LOAD_AND_START, INSERT at the split, STOP / PAUSE hover), flies it in the
// simulator and answers ACK / NACK through the control pipe. Faults can be injected at given
// times (corrupt and truncated ToF packets, a restart of every sensor server, an odometry
// gap, VIO reported FAILED) to test the bridge.
#pragma once

#include <atomic>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "components/common/result.h"
#include "sim/core/simulator.h"

namespace sage::voxl {

struct FakeVoxlOptions {
  std::string mpa_root = "/tmp/sage-fake-mpa";
  std::string scene = "builtin:apartment";
  uint64_t seed = 0;
  double duration_s = 60.0;
  sim::SimConfig sim = [] {
    sim::SimConfig c;
    c.camera_rig = "starling2";
    c.color_every_n_frames = 3;  // 5 Hz colour: the bridge sends 2 Hz of it at most
    // The hi-res camera is its own sensor: its frames come one tick (33 ms) after the ToF's,
    // from the pose of that instant (as on a Starling 2, where the two are not synchronised).
    c.color_offset_ticks = 1;
    c.coverage_pixel_stride = 8;  // ground-truth coverage is not scored here
    return c;
  }();
  std::string extrinsics_out;  // default <mpa_root>/extrinsics.conf
  // Faults (< 0 = off), in seconds of mission time.
  double corrupt_at_s = -1.0;       // garbage + a truncated packet + a bad header on tof_pc
  double restart_at_s = -1.0;       // every sensor pipe server destroyed and re-created
  double odometry_gap_at_s = -1.0;  // no pose packets for odometry_gap_s
  double odometry_gap_s = 1.0;
};

struct FakeVoxlSummary {
  uint64_t ticks = 0, tof_packets = 0, color_packets = 0, pose_packets = 0;
  uint64_t trajectories = 0, loads = 0, inserts = 0, stops = 0, pauses = 0, rejected = 0;
  uint64_t plan_connects = 0;
  double flown_s = 0.0, path_m = 0.0;
  int32_t collisions = 0;
  std::string last_error;
  nlohmann::json to_json() const;
};

// Writes extrinsics.conf for a camera rig (body FLU optical poses -> FRD / RPY degrees).
common::Status write_extrinsics(const std::string& path, const sim::render::CameraRig& rig);

// Runs for duration_s of simulated time, paced to real time (or until `stop`). Packets are
// stamped with CLOCK_MONOTONIC at emission, as a real sensor is, so a fake that falls behind
// real time (a loaded machine) shows up as latency, not as stamps in the past. Errors: bad scene,
// pipe servers that cannot be created.
common::Result<FakeVoxlSummary> run_fake_voxl(const FakeVoxlOptions& options,
                                              const std::atomic<bool>& stop);

}  // namespace sage::voxl
