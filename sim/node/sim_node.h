// DDS adapter of the simulator: publishes clock, odometry, depth / colour /
// instance images, camera info and ground truth; applies trajectories and
// setpoints; runs in real time or in lockstep; ends on the planner's status or
// the time limit, then writes the evaluator's run result and picture.
//
// SimNode has one method per input (on_trajectory, on_setpoint, on_status, on_heartbeat,
// on_ack, on_objects, on_decision) and per step of the loop, and translates; what it keeps of
// the planner's side (the end of the mission, the explored volume at the end, the lockstep
// advance rule) is sim::MissionMonitor (sim/core/mission_monitor.h), the scoring sim/eval:
// both unit-tested without DDS.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "components/common/log.h"
#include "components/lockstep/coordinator.h"
#include "components/transport/endpoint.h"
#include "components/transport/participant.h"
#include "components/transport/waitset.h"
#include "sim/core/mission_monitor.h"
#include "sim/core/simulator.h"
#include "sim/eval/found.h"
#include "sim/eval/goal_trace.h"
#include "sim/eval/metrics.h"

namespace sage::sim {

struct SimNodeOptions {
  std::string scene_spec = "builtin:apartment";
  uint64_t seed = 0;
  int32_t trial = 0;
  std::string query = "chair";
  // Also score the trajectory for these queries (query-agnostic planners: one run, a result
  // per query; the explorer only ever got `query`).
  std::vector<std::string> score_queries;
  std::vector<std::string> targets;  // explicit target categories (override the query)
  std::string planner = "scripted";  // recorded in the result
  bool lockstep = false;
  double realtime_factor = 1.0;  // real-time mode: sim seconds per wall second
  std::string result_out;        // run JSON (empty = none)
  std::string picture_out;       // top-down PNG (empty = none)
  std::string objects_out;       // the explorer's object instances vs ground truth (Markdown)
  // Goal trace (sim/eval/goal_trace.h): the explorer's decisions matched to the ground truth
  // and each target's timeline, one trace per scored query (JSON; empty = none).
  std::string trace_out;
  // Also publish each colour frame as JPEG on rt/sage/camera/color/compressed, at this
  // quality (1..100); 0 = off. (The link a real drone uses for its colour stream.)
  int color_jpeg_quality = 0;
  SimConfig sim;
  lockstep::LockstepConfig lockstep_config;
};

class SimNode {
 public:
  // Loads the scene, its targets for every scored query, the start pose and the simulator.
  // Errors: an unknown scene, query or target category, no start pose.
  static common::Result<std::unique_ptr<SimNode>> create(const SimNodeOptions& options,
                                                         const transport::Participant& p);
  SimNode(const SimNode&) = delete;
  SimNode& operator=(const SimNode&) = delete;

  // ---- inputs (one method per topic) ----
  void on_heartbeat(const sage_msgs_msg_dds__Heartbeat_& m);
  void on_ack(const sage_msgs_msg_dds__Ack_& m);
  void on_trajectory(const sage_msgs_msg_dds__PolyTrajectory_& m);
  void on_setpoint(const sage_msgs_msg_dds__Setpoint_& m);
  void on_status(const sage_msgs_msg_dds__MissionStatus_& m);
  void on_objects(const sage_msgs_msg_dds__ObjectInstances_& m);
  void on_decision(const sage_msgs_msg_dds__GoalDecision_& m);

  // ---- the mission ----
  // The whole mission: registration (lockstep), the ticks, the score. The exit code.
  int run();

 private:
  SimNode(const SimNodeOptions& options, const transport::Participant& p, Scene scene,
          std::vector<eval::TargetObject> targets,
          std::vector<std::vector<eval::TargetObject>> score_targets,
          std::unique_ptr<Simulator> sim);

  void drain();              // every input received so far
  void publish_latched();    // camera info and ground truth
  int wait_for_consumers();  // lockstep registration; 0, or the exit code
  void publish_frame(const SimFrame& f);
  void wait_for_frame(const SimFrame& f);  // lockstep Acks, or real-time pacing
  int finish();                            // the score and the files; the exit code
  common::Time wall_now() const;

  SimNodeOptions o_;
  std::shared_ptr<spdlog::logger> log_;
  Scene scene_;
  std::vector<eval::TargetObject> targets_;
  std::vector<std::vector<eval::TargetObject>> score_targets_;
  std::unique_ptr<Simulator> sim_;
  std::chrono::steady_clock::time_point wall_start_;

  transport::Writer<rosgraph_msgs_msg_dds__Clock_> clock_w_;
  transport::Writer<nav_msgs_msg_dds__Odometry_> odom_w_;
  transport::Writer<sensor_msgs_msg_dds__Image_> depth_w_;
  transport::Writer<sensor_msgs_msg_dds__CameraInfo_> depth_info_w_;
  transport::Writer<sensor_msgs_msg_dds__Image_> color_w_;
  transport::Writer<sensor_msgs_msg_dds__CameraInfo_> color_info_w_;
  transport::Writer<sensor_msgs_msg_dds__Image_> instance_w_;
  std::optional<transport::Writer<sensor_msgs_msg_dds__CompressedImage_>> jpeg_w_;
  transport::Writer<sage_msgs_msg_dds__SimGroundTruth_> gt_w_;
  transport::Writer<sage_msgs_msg_dds__Heartbeat_> hb_w_;
  transport::Reader<sage_msgs_msg_dds__PolyTrajectory_> traj_r_;
  transport::Reader<sage_msgs_msg_dds__Setpoint_> setpoint_r_;
  transport::Reader<sage_msgs_msg_dds__MissionStatus_> status_r_;
  transport::Reader<sage_msgs_msg_dds__Heartbeat_> hb_r_;
  transport::Reader<sage_msgs_msg_dds__Ack_> ack_r_;
  transport::Reader<sage_msgs_msg_dds__ObjectInstances_> objects_r_;  // for the picture
  transport::Reader<sage_msgs_msg_dds__GoalDecision_> decision_r_;    // the goal trace
  transport::WaitSet ws_;
  common::RejectCounter decision_rejects_, traj_rejects_, setpoint_rejects_;

  MissionMonitor monitor_;
  std::vector<eval::TraceRecorder> recorders_;  // one per scored query
  std::vector<eval::FoundObject> found_;
  std::optional<common::Time> found_stamp_;
  size_t dropped_reported_ = 0;
};

// Runs one mission to its end. Returns the process exit code.
int run_sim_node(const SimNodeOptions& options, const transport::DomainOptions& dds);

}  // namespace sage::sim
