// sage-voxl-bridge: the DDS adapter of the VOXL 2 bridge (bridge_core.h holds the logic).
//
// MPA -> DDS: depth (ToF points projected into the virtual depth camera), colour (every Nth
// hi-res frame, NV12 -> rgb8, JPEG for Wi-Fi), camera info, odometry (vvhub_body_wrt_local
// or VIO), health. DDS -> vehicle: planner trajectories served to voxl-vision-hub on
// plan_msgs (or setpoints), with the safety rules of SafetyMonitor.
//
// BridgeNode has one method per input (the MPA pipes' bytes, on_command, on_status,
// on_trajectory, the vehicle's feedback) and per timer (setpoints, safety, health) and
// translates; the logic is the core's (platform/voxl/bridge_core.h: DepthProjector,
// color_to_rgb, TrajectoryForwarder, SafetyMonitor; platform/voxl packet streams), unit-tested.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "components/common/clock.h"
#include "components/common/log.h"
#include "components/transport/endpoint.h"
#include "components/transport/participant.h"
#include "platform/voxl/bridge_core.h"
#include "platform/voxl/mpa_packets.h"
#include "platform/voxl/mpa_pipe.h"
#include "platform/voxl/voxl_frames.h"

namespace sage::voxl {

struct BridgeNodeOptions {
  std::string mpa_root = "/run/mpa";
  BridgeConfig config;
  double run_for_s = 0.0;  // 0 = until SIGINT / SIGTERM
};

// One input pipe: its client, its framing and a rate counter.
struct BridgeInput {
  std::string role;  // "depth", "colour", "odometry"
  std::unique_ptr<PipeClient> client;
  std::vector<uint8_t> bytes;
  uint64_t packets = 0, packets_at_last_health = 0;
  uint64_t stream_errors_seen = 0;  // decode errors + resyncs already reported
  bool was_connected = false;
};

class BridgeNode {
 public:
  // Errors (a configuration that cannot work): extrinsics missing, a pipe of the wrong type,
  // the vehicle-side pipe already served.
  static common::Result<std::unique_ptr<BridgeNode>> create(const BridgeNodeOptions& options,
                                                            const transport::Participant& p);
  BridgeNode(const BridgeNode&) = delete;
  BridgeNode& operator=(const BridgeNode&) = delete;

  // ---- DDS inputs ----
  void on_command(const sage_msgs_msg_dds__MissionCommand_& m);  // START: the geofence
  void on_status(const sage_msgs_msg_dds__MissionStatus_& m, common::Time now);
  void on_trajectory(const sage_msgs_msg_dds__PolyTrajectory_& m, common::Time now);

  // One round: the MPA pipes (up to 5 ms), the vehicle's feedback, the DDS inputs, the
  // timers. False once run_for_s has passed.
  bool spin_once();
  void log_summaries();

 private:
  BridgeNode(const BridgeNodeOptions& options, const transport::Participant& p,
             DepthProjector projector, VioConversion vio_conv, std::vector<BridgeInput> inputs,
             std::unique_ptr<PipeServer> server, std::string server_pipe);

  void poll_mpa(common::Time& now);
  void on_depth_bytes(BridgeInput& in);
  void on_colour_bytes(BridgeInput& in);
  void on_odometry_bytes(BridgeInput& in, common::Time now);
  void on_vehicle();  // clients and trajectory feedback on the vehicle-side pipe
  void send(const std::vector<uint8_t>& bytes, const std::string& what);
  void send_command(TrajCommand cmd, const std::string& why);
  void setpoint_timer(common::Time now);
  void safety_timer(common::Time now);
  void health_timer(common::Time now);

  BridgeNodeOptions o_;
  const BridgeConfig& c_;
  std::shared_ptr<spdlog::logger> log_;
  DepthProjector projector_;
  VioConversion vio_conv_;
  std::vector<BridgeInput> inputs_;
  std::unique_ptr<PipeServer> server_;
  std::string server_pipe_;
  bool setpoint_mode_;
  SizedPacketStream<PointCloud> cloud_stream_;
  PacketStream<Tof2Frame> tof2_stream_;
  SizedPacketStream<CameraFrame> color_stream_;
  PacketStream<PoseVel6Dof> pose_stream_;
  PacketStream<VioData> vio_stream_;
  PacketStream<TrajProtocol> feedback_stream_;

  transport::Writer<sensor_msgs_msg_dds__Image_> depth_w_;
  transport::Writer<sensor_msgs_msg_dds__CameraInfo_> depth_info_w_;
  std::optional<transport::Writer<sensor_msgs_msg_dds__Image_>> color_w_;
  std::optional<transport::Writer<sensor_msgs_msg_dds__CompressedImage_>> jpeg_w_;
  transport::Writer<sensor_msgs_msg_dds__CameraInfo_> color_info_w_;
  transport::Writer<nav_msgs_msg_dds__Odometry_> odom_w_;
  transport::Writer<sage_msgs_msg_dds__ComponentHealth_> health_w_;
  transport::Reader<sage_msgs_msg_dds__PolyTrajectory_> traj_r_;
  transport::Reader<sage_msgs_msg_dds__MissionCommand_> command_r_;
  transport::Reader<sage_msgs_msg_dds__MissionStatus_> status_r_;
  common::RejectCounter depth_rejects_, color_rejects_, odom_rejects_, traj_rejects_, cmd_rejects_;

  common::WallClock wall_;
  common::Duration stamp_offset_;  // VOXL monotonic -> wall clock
  TrajectoryForwarder forwarder_;
  SafetyMonitor safety_;
  std::optional<common::PinholeIntrinsics> color_K_;
  uint64_t color_frames_ = 0, depth_frames_ = 0, odometry_msgs_ = 0, trajectories_ = 0;
  std::optional<trajectory::PolyTrajectory> setpoint_traj_;
  common::Time next_setpoint_, next_health_, started_;
  std::string last_safety_ = "ok";
  bool warned_no_vehicle_ = false;
  const std::string jpeg_format_;
};

// Runs until a signal (or run_for_s). Returns the process exit code: 0 after a clean stop,
// 2 for a configuration that cannot work (extrinsics missing, a pipe of the wrong type).
int run_bridge_node(const BridgeNodeOptions& options, const transport::DomainOptions& dds);

}  // namespace sage::voxl
