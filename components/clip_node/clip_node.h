// sage-clip-server's DDS adapter: colour frames in (raw or JPEG/PNG CompressedImage), CLIP
// patch embeddings out; text queries in, query embeddings out; health; lockstep.
//
// Inputs:  rt/sage/camera/color (or .../compressed), rt/sage/clip/query; oracle backend also
//          rt/sage/sim/instance, rt/sage/sim/ground_truth and rt/sage/odometry.
// Outputs: rt/sage/clip/patches (stamped with the SOURCE frame's stamp and frame id),
//          rt/sage/clip/query_embedding (latched), rt/sage/clip/health (latched, 1 Hz).
//
// Real time: frames selected by the FrameSelector (components/clip/serving.h) wait in a
// drop-oldest queue of queue_depth frames for one encoder thread, so a slow encoder drops
// frames instead of queueing them without bound (counted in the health message).
// Lockstep: every simulator frame is processed in stamp order once its inputs are in
// (colour; for the oracle also instance image and odometry), selected frames are encoded
// synchronously, and the frame is acknowledged after its PatchEmbeddings_ was written, with
// Ack_.outputs = 1 when the frame has one (0 otherwise), so that a consumer in lockstep
// (sage-explorer) knows whether to wait for it.
//
// ClipNode has one method per input and per timer and translates; the ordering and pairing
// of its input streams is clip::FrameSync (components/clip/frame_sync.h), the lockstep
// protocol lockstep::LockstepClient, the message validation transport/convert: all
// unit-tested without DDS.
#pragma once

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "components/clip/frame_sync.h"
#include "components/clip/serving.h"
#include "components/clip_node/server_config.h"
#include "components/common/log.h"
#include "components/lockstep/client.h"
#include "components/mapping/pose_buffer.h"
#include "components/transport/endpoint.h"
#include "components/transport/participant.h"
#include "components/transport/waitset.h"

namespace sage::clip {

struct ClipNodeOptions {
  ClipServerConfig config;
  bool lockstep = false;
};

class ClipNode {
 public:
  // Errors: the encoder cannot be created (e.g. a missing model file).
  static common::Result<std::unique_ptr<ClipNode>> create(const ClipNodeOptions& options,
                                                          const transport::Participant& p);
  ~ClipNode();  // stops the encoder thread
  ClipNode(const ClipNode&) = delete;
  ClipNode& operator=(const ClipNode&) = delete;

  // ---- inputs (one method per topic) ----
  void on_heartbeat(const sage_msgs_msg_dds__Heartbeat_& m);
  void on_query(const sage_msgs_msg_dds__TextQuery_& m);
  void on_ground_truth(const sage_msgs_msg_dds__SimGroundTruth_& m);  // oracle
  void on_odometry(const nav_msgs_msg_dds__Odometry_& m);             // oracle
  void on_instance(const sensor_msgs_msg_dds__Image_& m);             // oracle
  void on_color(const sensor_msgs_msg_dds__Image_& m);
  void on_compressed_color(const sensor_msgs_msg_dds__CompressedImage_& m);

  // ---- timers and the loop ----
  // One round: the lockstep registration timer, a wait of at most `wait` for input, every
  // input taken, the frames that are complete encoded, the health timer.
  void spin_once(std::chrono::milliseconds wait);
  // Stops the encoder thread, publishes the last health, logs the summaries.
  void shut_down();
  const std::string& input_topic() const;

 private:
  ClipNode(const ClipNodeOptions& options, const transport::Participant& p,
           std::unique_ptr<Encoder> encoder);

  bool encode_and_publish(CameraFrame& f);  // caller holds mu_
  void stop_worker();                        // idempotent
  void queue_for_encoder(CameraFrame f);
  std::optional<Eigen::Vector3d> camera_position(common::Time stamp);
  void process_lockstep();
  void process_realtime_pairs();
  void publish_health(const std::string& state, const std::string& message);
  void health_timer();

  ClipNodeOptions o_;
  std::shared_ptr<spdlog::logger> log_;
  std::unique_ptr<Encoder> encoder_;
  bool oracle_;
  bool compressed_;

  // DDS endpoints.
  std::optional<transport::Reader<sensor_msgs_msg_dds__Image_>> color_r_;
  std::optional<transport::Reader<sensor_msgs_msg_dds__CompressedImage_>> jpeg_r_;
  transport::Reader<sage_msgs_msg_dds__TextQuery_> query_r_;
  transport::Reader<sage_msgs_msg_dds__Heartbeat_> hb_r_;
  std::optional<transport::Reader<sensor_msgs_msg_dds__Image_>> instance_r_;
  std::optional<transport::Reader<sage_msgs_msg_dds__SimGroundTruth_>> gt_r_;
  std::optional<transport::Reader<nav_msgs_msg_dds__Odometry_>> odom_r_;
  transport::Writer<sage_msgs_msg_dds__PatchEmbeddings_> patches_w_;
  transport::Writer<sage_msgs_msg_dds__QueryEmbedding_> query_w_;
  transport::Writer<sage_msgs_msg_dds__ComponentHealth_> health_w_;
  transport::Writer<sage_msgs_msg_dds__Heartbeat_> hb_w_;
  transport::Writer<sage_msgs_msg_dds__Ack_> ack_w_;
  transport::WaitSet ws_;

  common::RejectCounter color_rejects_, instance_rejects_, odom_rejects_, query_rejects_,
      encode_rejects_;

  // Shared between the DDS thread and the encoder thread (real time).
  std::mutex mu_;  // guards everything below up to worker_, and the encoder
  std::condition_variable cv_;
  DropOldestQueue<CameraFrame> queue_;
  ThroughputMeter meter_;
  uint64_t dropped_ = 0;
  uint64_t failures_ = 0;
  std::string last_error_;
  std::thread worker_;
  bool stopping_ = false;

  bool have_gt_ = false;
  FrameSync sync_;
  std::optional<mapping::PoseBuffer> pose_buffer_;
  lockstep::LockstepClient lockstep_;
  bool warned_no_pose_ = false;
  bool warned_no_gt_ = false;
  uint64_t out_of_order_reported_ = 0;
  std::chrono::steady_clock::time_point last_health_;
  std::string prev_state_;
};

// Runs until SIGINT/SIGTERM. Returns the process exit code (2: the encoder could not be
// created, e.g. a missing model file).
int run_clip_node(const ClipNodeOptions& options, const transport::DomainOptions& dds);

}  // namespace sage::clip
