// DDS adapter of the explorer (not core): subscribes depth + camera info + odometry +
// mission commands, drives explorer::Explorer, publishes PolyTrajectory, MissionStatus,
// MarkerArray (frontiers, viewpoints, coverage path, goal path) and the OctoMap; writes the
// map as .bt when a mission ends.
//
// ExplorerNode has one method per input and per timer and translates: the rules live in
// core libraries with unit tests (the mission model and message validation in
// components/mission and components/transport/convert, the stream ordering and lockstep tick
// rules in components/explorer/input_sync.h, the lockstep protocol in
// components/lockstep/client.h).
// Real time: inputs are processed as they arrive (images once a pose at their stamp is in).
// Lockstep: heartbeat registration once the inputs are matched and the camera info is in;
// then tick by tick in stamp order, each once its frame announcement, its odometry and (when
// the announcement says it has images) its depth frame have all arrived, whatever order DDS
// delivered them in; one Ack per tick with the newest trajectory id.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>

#include "components/common/clock.h"
#include "components/common/log.h"
#include "components/explorer/explorer.h"
#include "components/explorer/input_sync.h"
#include "components/lockstep/client.h"
#include "components/mapping_dds/octomap_publisher.h"
#include "components/mission/mission.h"
#include "components/transport/endpoint.h"
#include "components/transport/participant.h"
#include "components/transport/waitset.h"

namespace sage::explorer {

struct ExplorerNodeOptions {
  ExplorerConfig config;
  // Start this mission at the first odometry (else: a START command).
  std::optional<mission::MissionRequest> start;
  // Resume the mission saved in this directory at the first odometry (instead of start).
  std::string resume_dir;
  // Save the running mission into this directory every save_every_s of mission time and when
  // it ends (empty = only on a SAVE command).
  std::string save_dir;
  double save_every_s = 10.0;
  bool lockstep = false;
  bool exit_when_done = false;  // exit after the mission ends (and, in lockstep, the sim left)
  std::string map_out;          // .bt written at mission end (empty = none)
  double status_rate_hz = 2.0;
  // Sampled setpoints of the current trajectory on rt/sage/planner/setpoint, for controllers
  // that take setpoints rather than polynomials (0 = off). Stamped on the input time line,
  // at most once per input tick.
  double setpoint_rate_hz = 0.0;
  // Map and plan, never command: no trajectory or setpoint is published (replaying a
  // recorded flight into the explorer, docs/recording.md; safe on a domain with a vehicle).
  bool map_only = false;
};

class ExplorerNode {
 public:
  // Errors: a configuration the explorer refuses, an OctoMap publisher that cannot be made.
  static common::Result<std::unique_ptr<ExplorerNode>> create(const ExplorerNodeOptions& options,
                                                              const transport::Participant& p);
  ExplorerNode(const ExplorerNode&) = delete;
  ExplorerNode& operator=(const ExplorerNode&) = delete;

  // ---- inputs (one method per topic) ----
  void on_heartbeat(const sage_msgs_msg_dds__Heartbeat_& m);
  void on_clip_ack(const sage_msgs_msg_dds__Ack_& m);  // the CLIP server's and the detector's
  void on_color_camera_info(const sensor_msgs_msg_dds__CameraInfo_& m);
  void on_query_embedding(const sage_msgs_msg_dds__QueryEmbedding_& m);
  void on_color(const sensor_msgs_msg_dds__Image_& m);
  void publish_found(const FoundEvent& e, common::Time stamp);
  void on_patches(const sage_msgs_msg_dds__PatchEmbeddings_& m);
  void on_detections(const sage_msgs_msg_dds__Detections_& m);  // ftu
  void on_command(const sage_msgs_msg_dds__MissionCommand_& m);
  void on_camera_info(const sensor_msgs_msg_dds__CameraInfo_& m);
  void on_depth(const sensor_msgs_msg_dds__Image_& m);
  void on_odometry(const nav_msgs_msg_dds__Odometry_& m);

  // ---- timers and the loop ----
  // One round: the lockstep registration timer, a wait of at most `wait` for input, every
  // input taken (the methods above), the ticks that are complete, the status timer.
  void spin_once(std::chrono::milliseconds wait);
  // The node is done: exit_when_done and the mission ended (in lockstep: the simulator has
  // gone too), or a --start mission could not start.
  bool done() const;
  // 0, or 2 when a --start mission could not start.
  int exit_code() const { return start_failed_ ? 2 : 0; }
  // The rejection summaries, once at exit.
  void log_summaries();

 private:
  ExplorerNode(const ExplorerNodeOptions& options, const transport::Participant& p);

  void process_tick(TickInputs tick);
  void process_realtime();
  void process_lockstep();
  void fuse_patches(common::Time stamp, const PatchesPtr& patches);
  void fuse_detections(common::Time stamp, const DetectionsPtr& detections);
  void begin_mission(const mission::MissionRequest& r, common::Time stamp);
  void publish_status(common::Time stamp);
  void publish_trajectory(const trajectory::PolyTrajectory& tr);
  void publish_setpoint();
  void request_query(const std::string& text, common::Time stamp);
  void publish_objects(common::Time stamp);
  void publish_markers(common::Time stamp);
  void on_end(common::Time stamp);
  common::Time wall_now() const;

  ExplorerNodeOptions o_;
  std::shared_ptr<spdlog::logger> log_;
  // Lockstep: plan durations on the simulated clock (set to each odometry stamp), so they
  // are 0 and the future offset is the same in every run. Real time: the wall clock.
  common::ManualClock sim_clock_;
  common::WallClock wall_clock_;
  std::optional<Explorer> ex_;

  // DDS endpoints.
  transport::Reader<sensor_msgs_msg_dds__Image_> depth_r_;
  transport::Reader<sensor_msgs_msg_dds__CameraInfo_> info_r_;
  transport::Reader<nav_msgs_msg_dds__Odometry_> odom_r_;
  transport::Reader<sage_msgs_msg_dds__MissionCommand_> cmd_r_;
  transport::Reader<sage_msgs_msg_dds__Heartbeat_> hb_r_;
  transport::Writer<sage_msgs_msg_dds__Heartbeat_> hb_w_;
  transport::Writer<sage_msgs_msg_dds__Ack_> ack_w_;
  transport::Writer<sage_msgs_msg_dds__PolyTrajectory_> traj_w_;
  std::optional<transport::Writer<sage_msgs_msg_dds__Setpoint_>> setpoint_w_;
  transport::Writer<sage_msgs_msg_dds__MissionStatus_> status_w_;
  transport::Writer<visualization_msgs_msg_dds__MarkerArray_> markers_w_;
  transport::Reader<sage_msgs_msg_dds__PatchEmbeddings_> patches_r_;
  transport::Reader<sage_msgs_msg_dds__Detections_> detections_r_;
  transport::Reader<sage_msgs_msg_dds__QueryEmbedding_> qemb_r_;
  transport::Reader<sensor_msgs_msg_dds__CameraInfo_> color_info_r_;
  transport::Reader<sensor_msgs_msg_dds__Image_> color_r_;  // for the found-object crops
  transport::Writer<sage_msgs_msg_dds__FoundObject_> found_w_;
  transport::Reader<sage_msgs_msg_dds__Ack_> ack_r_;
  transport::Writer<sage_msgs_msg_dds__TextQuery_> query_w_;
  transport::Writer<sage_msgs_msg_dds__ObjectInstances_> objects_w_;
  transport::Writer<sage_msgs_msg_dds__GoalDecision_> decision_w_;
  std::unique_ptr<mapping::OctomapPublisher> octomap_;
  transport::WaitSet ws_;

  common::RejectCounter depth_rejects_, info_rejects_, odom_rejects_, cmd_rejects_, patch_rejects_,
      detection_rejects_, query_rejects_, clip_waits_, color_rejects_;

  InputSync inputs_;
  lockstep::LockstepClient lockstep_;
  uint32_t query_id_ = 0;                      // the last TextQuery_.query_id sent
  std::map<uint32_t, std::string> query_ids_;  // requests not answered yet: id -> text
  bool start_failed_ = false;                  // a --start mission could not start: the node stops
  bool ended_ = false;
  bool pending_start_ = false;
  std::optional<double> last_save_s_;  // mission time of the last automatic save
  void save(const std::string& dir, const char* why);
  std::optional<common::Time> now_;  // newest odometry stamp: the explorer's time line
  common::Time last_status_ = common::Time::from_nanoseconds(0);
  std::chrono::steady_clock::time_point last_status_wall_;
  bool status_sent_ = false;
  uint32_t last_traj_id_ = 0;
  std::optional<common::Time> last_setpoint_;
  uint64_t replans_from_odometry_ = 0;  // logged when it grows
};

// Runs until SIGINT/SIGTERM (or, with exit_when_done, the end of the mission). Returns the
// process exit code.
int run_explorer_node(const ExplorerNodeOptions& options, const transport::DomainOptions& dds);

}  // namespace sage::explorer
