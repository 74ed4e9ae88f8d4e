// sage-detector's DDS adapter: colour frames in, closed-set instance detections out
// (rt/sage/detections, stamped with the SOURCE frame), health; lockstep.
//
// Inputs:  rt/sage/camera/color, lockstep heartbeats; the oracle backend also
//          rt/sage/sim/instance, rt/sage/sim/ground_truth and rt/sage/odometry.
// Outputs: rt/sage/detections (one Detections_ per selected frame, also when it holds no
//          detection: the consumer knows the frame was looked at), rt/sage/detector/health
//          (latched, 1 Hz), Acks.
//
// Frames are detected in the DDS thread as they complete (the oracle takes about a
// millisecond per frame); a slow real model would get ClipNode's drop-oldest queue and
// encoder thread. Lockstep: every simulator frame in stamp order once its inputs are in
// (colour; for the oracle also the instance image and an odometry at or after its stamp),
// acknowledged after its Detections_ was written, with Ack_.outputs = 1 when it has one.
// The ordering and pairing of the input streams is clip::FrameSync (the CLIP server's,
// unit-tested without DDS), the lockstep protocol lockstep::LockstepClient, the message
// validation transport/convert.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "components/clip/frame_sync.h"
#include "components/clip/serving.h"
#include "components/common/log.h"
#include "components/detector_node/detector_config.h"
#include "components/lockstep/client.h"
#include "components/mapping/pose_buffer.h"
#include "components/transport/endpoint.h"
#include "components/transport/participant.h"
#include "components/transport/waitset.h"

namespace sage::detection {

struct DetectorNodeOptions {
  DetectorServerConfig config;
  bool lockstep = false;
};

class DetectorNode {
 public:
  // Errors: the detector cannot be created.
  static common::Result<std::unique_ptr<DetectorNode>> create(const DetectorNodeOptions& options,
                                                              const transport::Participant& p);
  DetectorNode(const DetectorNode&) = delete;
  DetectorNode& operator=(const DetectorNode&) = delete;

  // ---- inputs (one method per topic) ----
  void on_heartbeat(const sage_msgs_msg_dds__Heartbeat_& m);
  void on_ground_truth(const sage_msgs_msg_dds__SimGroundTruth_& m);  // oracle
  void on_odometry(const nav_msgs_msg_dds__Odometry_& m);             // oracle
  void on_instance(const sensor_msgs_msg_dds__Image_& m);             // oracle
  void on_color(const sensor_msgs_msg_dds__Image_& m);

  // ---- timers and the loop ----
  // One round: the lockstep registration timer, a wait of at most `wait` for input, every
  // input taken, the complete frames detected, the health timer.
  void spin_once(std::chrono::milliseconds wait);
  void shut_down();

 private:
  DetectorNode(const DetectorNodeOptions& options, const transport::Participant& p,
               std::unique_ptr<Detector> detector);
  bool detect_and_publish(const clip::CameraFrame& f);
  std::optional<Eigen::Vector3d> camera_position(common::Time stamp);
  void process_lockstep();
  void process_realtime();
  void health_timer();
  void publish_health(const std::string& state, const std::string& message);

  DetectorNodeOptions o_;
  std::shared_ptr<spdlog::logger> log_;
  std::unique_ptr<Detector> detector_;
  bool oracle_;

  transport::Reader<sensor_msgs_msg_dds__Image_> color_r_;
  transport::Reader<sage_msgs_msg_dds__Heartbeat_> hb_r_;
  std::optional<transport::Reader<sensor_msgs_msg_dds__Image_>> instance_r_;
  std::optional<transport::Reader<sage_msgs_msg_dds__SimGroundTruth_>> gt_r_;
  std::optional<transport::Reader<nav_msgs_msg_dds__Odometry_>> odom_r_;
  transport::Writer<sage_msgs_msg_dds__Detections_> detections_w_;
  transport::Writer<sage_msgs_msg_dds__ComponentHealth_> health_w_;
  transport::Writer<sage_msgs_msg_dds__Heartbeat_> hb_w_;
  transport::Writer<sage_msgs_msg_dds__Ack_> ack_w_;
  transport::WaitSet ws_;

  common::RejectCounter color_rejects_, instance_rejects_, odom_rejects_, detect_rejects_;
  clip::ThroughputMeter meter_;
  clip::FrameSync sync_;
  mapping::PoseBuffer pose_buffer_;
  lockstep::LockstepClient lockstep_;
  std::vector<clip::CameraFrame> ready_;  // real time: complete frames to detect
  bool have_gt_ = false;
  bool warned_no_pose_ = false;
  bool warned_no_gt_ = false;
  uint64_t dropped_ = 0, failures_ = 0, detections_ = 0;
  std::string last_error_;
  std::chrono::steady_clock::time_point last_health_;
  std::string prev_state_;
};

// Runs until SIGINT/SIGTERM. Returns the process exit code (2: no detector).
int run_detector_node(const DetectorNodeOptions& options, const transport::DomainOptions& dds);

}  // namespace sage::detection
