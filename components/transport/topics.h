// Every DDS topic of SAGE, declared once: name, message type, QoS profile, rate,
// producers and consumers. docs/messages.md is checked against this table by a
// test (`sage-topic list --markdown`).
#pragma once

#include <span>
#include <string_view>

#include "sage_msgs/builtin_interfaces.h"
#include "sage_msgs/nav_msgs.h"
#include "sage_msgs/octomap_msgs.h"
#include "sage_msgs/rosgraph_msgs.h"
#include "sage_msgs/sage_msgs.h"
#include "sage_msgs/sensor_msgs.h"
#include "sage_msgs/traits.h"
#include "sage_msgs/visualization_msgs.h"

#include "components/transport/qos.h"

namespace sage::transport {

// A topic bound to its message type at compile time.
template <class T>
struct TopicDef {
  using Message = T;
  std::string_view name;
  QosProfile qos;
};

struct TopicInfo {
  std::string_view name;
  std::string_view type_name;  // DDS / ROS 2 type name
  QosProfile qos;
  std::string_view rate;
  std::string_view producers;
  std::string_view consumers;
  std::string_view description;
};

// X(ident, name, C type, QoS, rate, producers, consumers, description)
#define SAGE_TOPIC_TABLE(X)                                                                        \
  X(kClock, "rt/clock", rosgraph_msgs_msg_dds__Clock_, kStream,                                    \
    "per sim step (lockstep) or 100 Hz", "sage-sim", "all (simulation time)",                      \
    "Simulation time; absent on the real vehicle")                                                 \
  X(kDepth, "rt/sage/camera/depth", sensor_msgs_msg_dds__Image_, kSensor,                          \
    "15 Hz (EPEE), 10 Hz (ToF)", "sage-sim, sage-voxl-bridge", "sage-explorer",                    \
    "Depth image, 16UC1 mm or 32FC1 m, depth optical frame")                                       \
  X(kDepthInfo, "rt/sage/camera/depth/camera_info", sensor_msgs_msg_dds__CameraInfo_, kLatched,    \
    "with each depth frame", "sage-sim, sage-voxl-bridge", "sage-explorer",                        \
    "Depth camera intrinsics; frame_id = depth optical frame")                                     \
  X(kColor, "rt/sage/camera/color", sensor_msgs_msg_dds__Image_, kSensor, "15 Hz",                 \
    "sage-sim, sage-voxl-bridge", "sage-clip-server", "Colour image, rgb8, colour optical frame")  \
  X(kColorCompressed, "rt/sage/camera/color/compressed", sensor_msgs_msg_dds__CompressedImage_,    \
    kSensor, "every Nth frame (Wi-Fi, 2 Hz in the paper)", "sage-voxl-bridge", "sage-clip-server", \
    "JPEG colour image for the Wi-Fi link")                                                        \
  X(kColorInfo, "rt/sage/camera/color/camera_info", sensor_msgs_msg_dds__CameraInfo_, kLatched,    \
    "with each colour frame", "sage-sim, sage-voxl-bridge", "sage-clip-server, sage-explorer",     \
    "Colour camera intrinsics")                                                                    \
  X(kOdometry, "rt/sage/odometry", nav_msgs_msg_dds__Odometry_, kStream, "30 Hz",                  \
    "sage-sim, sage-voxl-bridge", "sage-explorer, sage-clip-server",                               \
    "Body pose in world ENU, twist in body FLU")                                                   \
  X(kPatches, "rt/sage/clip/patches", sage_msgs_msg_dds__PatchEmbeddings_, kSensor,                \
    "2 Hz (configurable)", "sage-clip-server", "sage-explorer",                                    \
    "CLIP patch grid (7x7x512) + global embedding of one colour frame")                            \
  X(kDetections, "rt/sage/detections", sage_msgs_msg_dds__Detections_, kSensor,                    \
    "with each selected colour frame", "sage-detector", "sage-explorer (ftu)",                     \
    "Closed-set instance detections (label, confidence, box, mask) of one colour frame")           \
  X(kDetectorHealth, "rt/sage/detector/health", sage_msgs_msg_dds__ComponentHealth_, kLatched,     \
    "1 Hz", "sage-detector", "sage (CLI), operators",                                              \
    "Detector backend, model, classes, rate, latency")                                             \
  X(kTextQuery, "rt/sage/clip/query", sage_msgs_msg_dds__TextQuery_, kRequests, "on change",       \
    "sage-explorer", "sage-clip-server", "Text query to embed")                                    \
  X(kQueryEmbedding, "rt/sage/clip/query_embedding", sage_msgs_msg_dds__QueryEmbedding_,           \
    kRequests, "on change", "sage-clip-server", "sage-explorer",                                   \
    "512-D text embedding of the query")                                                           \
  X(kClipHealth, "rt/sage/clip/health", sage_msgs_msg_dds__ComponentHealth_, kLatched, "1 Hz",     \
    "sage-clip-server", "sage (CLI), operators",                                                   \
    "Encoder backend, model, rate, queue depth, latency")                                          \
  X(kVoxlHealth, "rt/sage/voxl/health", sage_msgs_msg_dds__ComponentHealth_, kLatched,             \
    "1 Hz and on change", "sage-voxl-bridge", "sage (CLI), operators",                             \
    "VOXL bridge: pipes, rates, safety state (HOLD / STOP / geofence)")                            \
  X(kMissionCommand, "rt/sage/mission/command", sage_msgs_msg_dds__MissionCommand_, kCommand,      \
    "on demand", "sage mission (CLI), sage eval", "sage-explorer, sage-voxl-bridge (geofence)",    \
    "Start / stop / change query")                                                                 \
  X(kMissionStatus, "rt/sage/mission/status", sage_msgs_msg_dds__MissionStatus_, kLatched,         \
    "2 Hz and on change", "sage-explorer",                                                         \
    "sage-sim, sage-voxl-bridge (planner alive), sage (CLI), sage eval",                           \
    "State machine, explored volume, replan timings")                                              \
  X(kTrajectory, "rt/sage/planner/trajectory", sage_msgs_msg_dds__PolyTrajectory_, kCommand,       \
    "per replan", "sage-explorer", "sage-sim, sage-voxl-bridge",                                   \
    "Piecewise-polynomial trajectory, world ENU")                                                  \
  X(kSetpoint, "rt/sage/planner/setpoint", sage_msgs_msg_dds__Setpoint_, kStream, "50 Hz",         \
    "sage-explorer", "sage-sim, sage-voxl-bridge", "Sampled trajectory setpoint, world ENU")       \
  X(kGoalDecision, "rt/sage/planner/decision", sage_msgs_msg_dds__GoalDecision_, kCommand,         \
    "per replan", "sage-explorer", "sage-sim (goal trace), operators",                             \
    "What each replanning cycle chose: goal kind, id, cost terms, object candidates")              \
  X(kObjects, "rt/sage/semantics/objects", sage_msgs_msg_dds__ObjectInstances_, kLatched,          \
    "per replan", "sage-explorer", "sage objects (CLI), viewers",                                  \
    "Object instances with query similarity")                                                      \
  X(kFound, "rt/sage/semantics/found", sage_msgs_msg_dds__FoundObject_, kEvents, "on event",       \
    "sage-explorer", "sage mission found / objects --report (CLI), viewers",                       \
    "Found-object events: sighted / reached, with a JPEG crop")                                    \
  X(kOctomap, "rt/sage/map/octomap", octomap_msgs_msg_dds__Octomap_, kLatched, "0.2 Hz",           \
    "sage-explorer", "viewers (rviz2, octovis)", "Occupancy map, binary OctoMap layout")           \
  X(kMarkers, "rt/sage/viz/markers", visualization_msgs_msg_dds__MarkerArray_, kLatched,           \
    "per replan", "sage-explorer", "viewers (rviz2)",                                              \
    "Frontiers, viewpoints, coverage path, object boxes")                                          \
  X(kSimInstance, "rt/sage/sim/instance", sensor_msgs_msg_dds__Image_, kSensor,                    \
    "with each colour frame", "sage-sim", "sage-clip-server (oracle)",                             \
    "Instance-id image aligned with colour, 32SC1")                                                \
  X(kSimGroundTruth, "rt/sage/sim/ground_truth", sage_msgs_msg_dds__SimGroundTruth_, kLatched,     \
    "once per mission", "sage-sim", "sage-clip-server (oracle), sage eval",                        \
    "Scene objects, task box, reachable free volume")                                              \
  X(kLockstepHeartbeat, "rt/sage/lockstep/heartbeat", sage_msgs_msg_dds__Heartbeat_, kStream,      \
    "2 Hz", "lockstep consumers", "sage-sim, lockstep consumers",                                  \
    "Registers a consumer for lockstep")                                                           \
  X(kLockstepAck, "rt/sage/lockstep/ack", sage_msgs_msg_dds__Ack_, kCommand, "per sim frame",      \
    "lockstep consumers", "sage-sim, lockstep consumers",                                          \
    "Frame consumed; the simulator advances when all acked")                                       \
  X(kBenchEcho, "rt/sage/diag/echo", sensor_msgs_msg_dds__Image_, kSensor, "benchmarks only",      \
    "sage-bench-transport (pong)", "sage-bench-transport (ping)",                                  \
    "Round-trip echo for latency benchmarks")

namespace topics {
#define SAGE_DECLARE_TOPIC(ident, name, type, qos, ...) \
  inline constexpr TopicDef<type> ident{name, QosProfile::qos};
SAGE_TOPIC_TABLE(SAGE_DECLARE_TOPIC)
#undef SAGE_DECLARE_TOPIC
}  // namespace topics

std::span<const TopicInfo> all_topics();
const TopicInfo* find_topic(std::string_view name);  // nullptr if not a SAGE topic

}  // namespace sage::transport
