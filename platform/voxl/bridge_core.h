// The VOXL bridge's logic without DDS: MPA packets in, SAGE types out, and back.
//
//   DepthProjector      ToF points (tof_pc point cloud or tof2_data_t, ToF camera frame)
//                       -> a depth image of a virtual pinhole camera mounted where the
//                       extrinsics put the ToF, pitched like it, without roll or yaw: the
//                       mount model of the explorer (integrator.camera_position_m,
//                       camera_pitch_down_deg), so one pair of numbers describes it.
//   color_to_rgb        NV12 / NV21 / RGB / RAW8 camera frames -> rgb8 (OpenCV); JPEG for the
//                       Wi-Fi link is components/codec's.
//   TrajectoryForwarder PolyTrajectory (world ENU, absolute t0) -> trajectory_t for
//                       voxl-vision-hub (local NED, time from the start of each segment):
//                       LOAD_AND_START when nothing runs, INSERT at the split point of t0 in
//                       the running trajectory otherwise; late trajectories are cut at now
//                       (exact polynomial time shift). Feedback (ACK / NACK / EVALUATED /
//                       ESTOP) is tracked. Also the reverse conversion for the fake vvhub.
//   SafetyMonitor       VIO not OK or stale -> HOLD (PAUSE) and report; planner silent longer
//                       than a timeout while a trajectory runs -> STOP and report; a
//                       trajectory leaving the geofence (task box + margin) -> refused, STOP.
//
// Frames: VOXL local NED / body FRD / camera (x right, y down, z out) are converted here
// once (voxl_frames.h); everything that leaves is world ENU, body FLU, camera optical.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "components/common/config_fwd.h"
#include "components/common/frames.h"
#include "components/common/image.h"
#include "components/common/odometry.h"
#include "components/common/result.h"
#include "components/common/time.h"
#include "components/trajectory/poly_trajectory.h"
#include "platform/voxl/extrinsics.h"
#include "platform/voxl/mpa_packets.h"

namespace sage::voxl {

// ---------------------------------------------------------------- config

struct BridgeConfig {
  // MPA pipes (names under --mpa-root; checked against <root>/<pipe>/info at start-up).
  std::string depth_pipe = "tof_pc";              // tof_pc (point cloud) or tof (tof2_data_t)
  std::string depth_pipe_format = "point_cloud";  // point_cloud | tof2
  std::string color_pipe = "hires_color";         // NV12 on Starling 2 ("hires_front_color" on Max)
  std::string odometry_pipe = "vvhub_body_wrt_local";  // pose_vel_6dof_t, or qvio (vio_data_t)
  std::string odometry_pipe_format = "pose_vel_6dof";  // pose_vel_6dof | vio
  std::string plan_pipe = "plan_msgs";  // served by the bridge, read by voxl-vision-hub
  std::string client_name = "sage-bridge";

  // Extrinsics (/etc/modalai/extrinsics.conf) and the frame names in it.
  std::string extrinsics_file = "/etc/modalai/extrinsics.conf";
  std::string body_frame = "body";
  std::string tof_frame = "tof";
  std::string color_frame = "hires";
  std::string imu_frame = "imu_apps";

  // Virtual depth camera (pinhole, square pixels) the ToF points are projected into.
  int depth_width_px = 224;
  int depth_height_px = 172;
  double depth_hfov_deg = 110.0;
  double depth_min_m = 0.1;
  double depth_max_m = 6.0;  // PMD ToF range on Starling 2

  // Colour: every Nth frame of the colour pipe is sent (the paper: 2 Hz of 10 Hz -> 5).
  int color_every_n_frames = 5;
  bool color_jpeg = true;  // rt/sage/camera/color/compressed (Wi-Fi) instead of raw rgb8
  int color_jpeg_quality = 85;
  // Colour intrinsics (undistorted pinhole) at the pipe's resolution; from the camera's
  // calibration (/data/modalai/opencv_hires_intrinsics.yml on VOXL 2): fx, fy, cx, cy.
  double color_fx_px = 0.0;  // 0 = from color_hfov_deg and the frame size
  double color_fy_px = 0.0;
  double color_cx_px = 0.0;
  double color_cy_px = 0.0;
  double color_hfov_deg = 90.0;

  // Safety.
  double odometry_timeout_s = 0.5;  // no OK odometry for this long -> HOLD
  double planner_timeout_s = 1.5;   // no planner message for this long while flying -> STOP
  double geofence_margin_m = 0.5;   // around the mission's task box
  double geofence_sample_s = 0.05;  // trajectory sampling step of the geofence check

  std::string command_mode = "trajectory";  // trajectory (plan_msgs) | setpoint
  double setpoint_rate_hz = 50.0;
  std::string setpoint_pipe = "sage_setpoint";  // served when command_mode = setpoint
};
void declare_config(BridgeConfig& c, common::ConfigDeclarer& d);

// ---------------------------------------------------------------- depth

class DepthProjector {
 public:
  // T_body_tof: the ToF camera (VOXL camera convention = optical) in body FLU.
  static common::Result<DepthProjector> create(const BridgeConfig& config,
                                               const Eigen::Isometry3d& T_body_flu_tof_optical);

  // The virtual camera: intrinsics and its mount (position in body FLU, pitch down).
  const common::PinholeIntrinsics& intrinsics() const { return K_; }
  const Eigen::Vector3d& mount_position_m() const { return mount_position_m_; }
  double mount_pitch_down_deg() const { return pitch_down_deg_; }
  const Eigen::Isometry3d& T_body_virtual() const { return T_body_virtual_; }

  // Points in the ToF camera frame -> 32FC1 depth (m, 0 = no return), nearest point per
  // pixel. Non-finite points and points outside [depth_min_m, depth_max_m] are skipped.
  common::Image project(const std::vector<Eigen::Vector3f>& points_tof, common::Time stamp) const;
  uint64_t points_skipped() const { return skipped_; }

 private:
  common::PinholeIntrinsics K_;
  Eigen::Isometry3d T_virtual_tof_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d T_body_virtual_ = Eigen::Isometry3d::Identity();
  Eigen::Vector3d mount_position_m_ = Eigen::Vector3d::Zero();
  double pitch_down_deg_ = 0.0;
  double min_m_ = 0.1, max_m_ = 6.0;
  mutable uint64_t skipped_ = 0;
};

// ---------------------------------------------------------------- colour

// NV12 / NV21 / RGB / RAW8 -> rgb8 (row stride respected). Other formats: error.
common::Result<common::Image> color_to_rgb(const CameraFrame& frame, common::Time stamp);
// Colour intrinsics for a frame size from the config (explicit fx..cy, or the FOV).
common::Result<common::PinholeIntrinsics> color_intrinsics(const BridgeConfig& config, int width,
                                                           int height);

// ---------------------------------------------------------------- trajectories

// Coefficients of q(t) = p(t + s) for p given in increasing order (exact, binomial).
std::vector<double> shift_polynomial(const std::vector<double>& c, double s);

// ENU world -> VOXL local NED: x_ned = y_enu, y_ned = x_enu, z_ned = -z_enu,
// yaw_ned = pi/2 - yaw_enu (linear in the coefficients). Segment ids from `first_id`.
common::Result<Trajectory> to_voxl_trajectory(const trajectory::PolyTrajectory& traj,
                                              TrajCommand command, int32_t first_id);
// The reverse (the fake vvhub's side): local NED -> world ENU, starting at `t0`.
common::Result<trajectory::PolyTrajectory> from_voxl_trajectory(const Trajectory& traj,
                                                                common::Time t0);

// A sampled trajectory state (world ENU) as voxl-vision-hub's setpoint_position_t (local NED,
// MAV_FRAME_LOCAL_NED, type_mask 0 = position, velocity, acceleration, yaw and yaw rate all
// used): the command_mode "setpoint" alternative to trajectory_t.
SetpointPosition setpoint_from_enu(const trajectory::Setpoint& sp);

struct ForwarderStats {
  uint64_t sent = 0, inserts = 0, loads = 0, cut_late = 0, refused = 0;
  uint64_t acks = 0, nacks = 0, evaluated = 0, estops = 0;
  std::string last_feedback;
};

class TrajectoryForwarder {
 public:
  // The packet for a new planner trajectory at `now`: LOAD_AND_START (with the part before
  // now cut off) when nothing is running, else INSERT at t0 (or at now when t0 is past).
  common::Result<Trajectory> forward(const trajectory::PolyTrajectory& traj, common::Time now);
  // A command without segments (STOP, PAUSE, ESTOP, START ...); STOP and ESTOP end the
  // running trajectory.
  Trajectory command(TrajCommand c);
  void on_feedback(const TrajProtocol& msg);

  // True while the last trajectory sent has not ended (by its own timing) nor been stopped.
  bool active(common::Time now) const;
  bool estopped() const { return estopped_; }
  void reset_estop() { estopped_ = false; }
  const ForwarderStats& stats() const { return stats_; }

 private:
  struct Running {
    common::Time start;                                // when segment 0 of `segments` starts
    std::vector<std::pair<int32_t, double>> segments;  // (id, duration_s)
  };
  std::optional<Running> running_;
  int32_t next_id_ = 1;
  bool estopped_ = false;
  ForwarderStats stats_;
};

// ---------------------------------------------------------------- safety

enum class SafetyAction { kNone, kHold, kStop };
const char* to_string(SafetyAction a);

struct SafetyEvent {
  SafetyAction action = SafetyAction::kNone;
  std::string reason;  // human-readable, for the log and the health message
};

class SafetyMonitor {
 public:
  explicit SafetyMonitor(const BridgeConfig& config) : config_(config) {}

  void on_odometry_ok(common::Time now) { last_odometry_ok_ = now; }
  void on_odometry_bad(common::Time now, const std::string& why);
  void on_planner_message(common::Time now) { last_planner_ = now; }
  // The mission's task box (world ENU, m); the geofence is the box grown by the margin.
  void set_geofence(const Eigen::Vector3d& box_min_m, const Eigen::Vector3d& box_max_m);
  void clear_geofence() { fence_.reset(); }
  // The mission's keep-out zones (world ENU, m): a trajectory sample inside one is refused
  // as a geofence violation too (no margin: the explorer keeps its own clearance). START
  // replaces them; none = no zones.
  void set_keep_out(std::vector<Eigen::AlignedBox3d> zones) { keep_out_ = std::move(zones); }
  size_t keep_out_zones() const { return keep_out_.size(); }

  // Checks a trajectory against the geofence and the keep-out zones; the error names the
  // first sample outside the fence or inside a zone.
  common::Status check_geofence(const trajectory::PolyTrajectory& traj) const;
  // The action due at `now` (edge-triggered: each condition is reported once when it
  // starts; kNone while it persists or when all is well). `flying` = a trajectory runs.
  SafetyEvent tick(common::Time now, bool flying);
  bool holding() const { return holding_; }
  const std::string& status() const { return status_; }  // "ok" or the active condition

 private:
  BridgeConfig config_;
  std::optional<common::Time> last_odometry_ok_;
  std::optional<common::Time> last_planner_;
  std::string odometry_error_;
  std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> fence_;
  std::vector<Eigen::AlignedBox3d> keep_out_;
  bool holding_ = false;
  bool planner_lost_ = false;
  std::string status_ = "ok";
};

}  // namespace sage::voxl
