// Conversions between DDS messages and core types, with validation at the
// boundary. A rejected message yields a Rejection: a short stable `reason`
// (the counter key, logged once) and a specific `detail`. Adapters count them
// with common::RejectCounter and keep running.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "sage_msgs/builtin_interfaces.h"
#include "sage_msgs/nav_msgs.h"
#include "sage_msgs/sage_msgs.h"
#include "sage_msgs/sensor_msgs.h"

#include "components/clip/encoder.h"
#include "components/common/frames.h"
#include "components/common/image.h"
#include "components/common/odometry.h"
#include "components/common/time.h"
#include "components/detection/detection.h"
#include "components/lockstep/client.h"
#include "components/mission/goal_decision.h"
#include "components/mission/mission.h"
#include "components/trajectory/poly_trajectory.h"

namespace sage::transport {

struct Rejection {
  std::string reason;  // stable category, e.g. "data length", "unknown encoding"
  std::string detail;  // this occurrence, e.g. "data length 614399 != height*step 614400"
};

template <class T>
struct Checked {
  std::optional<T> value;
  Rejection rejection;
  bool ok() const { return value.has_value(); }
  static Checked reject(std::string reason, std::string detail) {
    return Checked{std::nullopt, {std::move(reason), std::move(detail)}};
  }
};

// ---- time ----
builtin_interfaces_msg_dds__Time_ to_msg(common::Time t);
common::Time from_msg(const builtin_interfaces_msg_dds__Time_& t);

// ---- images ----
// Rejects: unknown encoding, big-endian multi-byte pixels, zero size, step < width*bpp,
// data length != height*step.
Checked<common::Image> from_msg(const sensor_msgs_msg_dds__Image_& m);
// A message that BORROWS img's buffers (no copy); valid while img lives and is unchanged.
sensor_msgs_msg_dds__Image_ borrow_msg(const common::Image& img);
// from_msg(), plus the encoding a consumer needs (reason "encoding"): a colour frame rgb8 /
// bgr8, the simulator's instance image 32SC1.
Checked<common::Image> color_image_from_msg(const sensor_msgs_msg_dds__Image_& m);
Checked<common::Image> instance_image_from_msg(const sensor_msgs_msg_dds__Image_& m);

// An undistorted pinhole CameraInfo (k, p, identity r; distortion model `model` with no
// coefficients) that BORROWS `frame_id` and `model`, which must outlive it. Stamp unset (0)
// for latched camera info.
sensor_msgs_msg_dds__CameraInfo_ camera_info_msg(const common::PinholeIntrinsics& K,
                                                 const std::string& frame_id,
                                                 const std::string& model, common::Time stamp = {});

// ---- odometry ----
// Rejects: non-finite position/velocity, NaN / non-unit quaternion (normalised
// within 1e-3), empty frame ids.
Checked<common::Odometry> from_msg(const nav_msgs_msg_dds__Odometry_& m);
// Borrows the frame id strings of `o`.
nav_msgs_msg_dds__Odometry_ borrow_msg(const common::Odometry& o);

// ---- trajectories ----
// A PolyTrajectory_ message (header.stamp = t0, frame_id = `frame_id`) that BORROWS the
// coefficient buffers of `t` and the `frame_id` string, which must outlive it; it owns the
// segment array.
// Copies a PolyTrajectory_ (t0 = header.stamp). Rejects what PolyTrajectory::validate()
// refuses (no segment, > 20 segments, non-positive / non-finite durations, empty or > 12
// or non-finite coefficients), with its message as the detail.
Checked<trajectory::PolyTrajectory> from_msg(const sage_msgs_msg_dds__PolyTrajectory_& m);

class PolyTrajectoryMsg {
 public:
  PolyTrajectoryMsg(const trajectory::PolyTrajectory& t, const std::string& frame_id);
  PolyTrajectoryMsg(const PolyTrajectoryMsg&) = delete;
  PolyTrajectoryMsg& operator=(const PolyTrajectoryMsg&) = delete;
  const sage_msgs_msg_dds__PolyTrajectory_& get() const { return msg_; }

 private:
  std::vector<sage_msgs_msg_dds__PolySegment_> segments_;
  sage_msgs_msg_dds__PolyTrajectory_ msg_;
};

// ---- patch embeddings ----
// Rejects: empty grid (rows, cols or dim zero), patches length != rows*cols*dim,
// global length not 0 or dim, non-finite values, degenerate crop.
std::optional<Rejection> validate(const sage_msgs_msg_dds__PatchEmbeddings_& m);
// validate(), plus: global embedding present, every vector of unit length (+-1e-3), image
// size non-zero. The stamp and frame id of the source frame are returned beside it.
struct StampedPatches {
  common::Time stamp;
  std::string frame_id;
  clip::PatchEmbeddings patches;
};
Checked<StampedPatches> from_msg(const sage_msgs_msg_dds__PatchEmbeddings_& m);
// A message that BORROWS the buffers and strings of `p` and `frame_id` (no copy).
sage_msgs_msg_dds__PatchEmbeddings_ borrow_msg(const clip::PatchEmbeddings& p, common::Time stamp,
                                               const std::string& frame_id);

// ---- detections (detector -> explorer) ----
// Rejects what detection::validate() refuses: zero image size, an empty label, a confidence
// outside [0, 1] or NaN, a box that is empty or leaves the image, mask runs that do not sum
// to the box area.
Checked<detection::DetectionFrame> from_msg(const sage_msgs_msg_dds__Detections_& m);
// A Detections_ that BORROWS the strings and masks of `f`; it owns the detection array.
class DetectionsMsg {
 public:
  explicit DetectionsMsg(const detection::DetectionFrame& f);
  DetectionsMsg(const DetectionsMsg&) = delete;
  DetectionsMsg& operator=(const DetectionsMsg&) = delete;
  const sage_msgs_msg_dds__Detections_& get() const { return msg_; }

 private:
  std::vector<sage_msgs_msg_dds__Detection_> detections_;
  sage_msgs_msg_dds__Detections_ msg_;
};

// ---- the simulator's ground truth (for the simulation oracles) ----
// One scene object with the world-axis-aligned box around its oriented box.
struct GroundTruthObject {
  int32_t instance_id = 0;
  std::string category;
  Eigen::Vector3d box_center_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d box_size_m = Eigen::Vector3d::Zero();  // full extents of the hull
};
// Every object of the message (a degenerate orientation counts as the identity); the
// consumer validates ids and boxes.
std::vector<GroundTruthObject> ground_truth_objects(const sage_msgs_msg_dds__SimGroundTruth_& m);

// ---- goal decisions (the goal trace) ----
// Rejects an unknown end / goal kind and what mission::validate(GoalDecision) refuses
// (non-finite values, negative costs, a goal kind without a goal, inverted boxes).
Checked<mission::GoalDecision> from_msg(const sage_msgs_msg_dds__GoalDecision_& m);

// A GoalDecision_ message that BORROWS the strings of `d` and `frame_id`; it owns the
// candidate array.
class GoalDecisionMsg {
 public:
  GoalDecisionMsg(const mission::GoalDecision& d, const std::string& frame_id);
  GoalDecisionMsg(const GoalDecisionMsg&) = delete;
  GoalDecisionMsg& operator=(const GoalDecisionMsg&) = delete;
  const sage_msgs_msg_dds__GoalDecision_& get() const { return msg_; }

 private:
  std::vector<sage_msgs_msg_dds__ObjectCandidate_> candidates_, withheld_;
  sage_msgs_msg_dds__GoalDecision_ msg_;
};

// ---- mission commands (the one mission model: mission::MissionRequest) ----
// Rejects an unknown command, an unknown planner (START), a non-finite or inverted box, more
// than mission::kMaxQueries queries and what mission::validate() refuses (a semantic planner
// without a query, a malformed query or weight, a query twice).
// A box of all zeros is "unset" (the explorer's configured box).
Checked<mission::MissionRequest> from_msg(const sage_msgs_msg_dds__MissionCommand_& m);
// A MissionCommand_ that BORROWS the strings of `r` (and owns the planner name).
class MissionCommandMsg {
 public:
  MissionCommandMsg(const mission::MissionRequest& r, common::Time stamp);
  MissionCommandMsg(const MissionCommandMsg&) = delete;
  MissionCommandMsg& operator=(const MissionCommandMsg&) = delete;
  const sage_msgs_msg_dds__MissionCommand_& get() const { return msg_; }

 private:
  std::string planner_;
  const std::string empty_;
  std::vector<sage_msgs_msg_dds__Box_> keep_out_;
  std::vector<sage_msgs_msg_dds__Query_> queries_;
  sage_msgs_msg_dds__MissionCommand_ msg_;
};

// ---- text queries (explorer -> CLIP server) and their embeddings (CLIP server -> explorer) ----
struct TextQuery {
  uint32_t query_id = 0;
  common::Time stamp;
  std::string text;
};
// Rejects query id 0 (ids start at 1) and what mission::validate() refuses of a query.
Checked<TextQuery> from_msg(const sage_msgs_msg_dds__TextQuery_& m);
// A TextQuery_ that BORROWS the text of `q`.
sage_msgs_msg_dds__TextQuery_ borrow_msg(const TextQuery& q);

struct QueryAnswer {
  uint32_t query_id = 0;
  common::Time stamp;
  clip::TextEmbedding embedding;
};
// Rejects an empty embedding, non-finite values and a vector not of unit length (+-1e-3).
Checked<QueryAnswer> from_msg(const sage_msgs_msg_dds__QueryEmbedding_& m);
// A QueryEmbedding_ that BORROWS the strings and the vector of `a`.
sage_msgs_msg_dds__QueryEmbedding_ borrow_msg(const QueryAnswer& a);

// ---- lockstep (components/lockstep) ----
// A consumer's registration heartbeat (lockstep = true); BORROWS `node`.
sage_msgs_msg_dds__Heartbeat_ registration_msg(const std::string& node, uint64_t sequence,
                                               common::Time stamp);
// The Ack of a frame; BORROWS `node`.
sage_msgs_msg_dds__Ack_ borrow_msg(const lockstep::Ack& a, const std::string& node);

}  // namespace sage::transport
