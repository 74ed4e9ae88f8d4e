// The explorer's input streams put in order (core, no DDS): odometry, depth frames and patch
// embeddings arrive on separate topics in whatever order DDS delivers them; the explorer must
// see them in stamp order, each depth frame after the poses up to its stamp, and, in
// lockstep, each simulator frame exactly once its inputs are in (like Cartographer's ordered
// multi-queue). The node queues what it receives here and takes ticks out.
//
// Lockstep: a frame (lockstep::Frame) is complete once its odometry, its depth frame when it
// has camera images, and - while a semantic mission runs - the query embedding and, when the
// mission's perception node (the CLIP server; for ftu the detector) takes part in lockstep,
// its Ack for the frame and the outputs the Ack counts (patches; detections) are in. A
// perception node that has been silent (no heartbeat) for clip_timeout is given up on for
// that frame (reported through TickInputs::clip_timed_out); a slow one is waited for, so that
// load never changes a mission.
// Real time: everything received is taken at once: the poses, then every depth frame up to
// the newest pose (newer ones wait for their pose), then the patches up to the explorer's
// time line.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "components/clip/encoder.h"
#include "components/common/image.h"
#include "components/common/odometry.h"
#include "components/common/time.h"
#include "components/detection/detection.h"
#include "components/lockstep/client.h"

namespace sage::explorer {

using PatchesPtr = std::shared_ptr<const clip::PatchEmbeddings>;
using DetectionsPtr = std::shared_ptr<const detection::DetectionFrame>;

struct TickInputs {
  common::Time stamp;
  // The tick's pose; nullopt when none (real time) or its message failed conversion
  // (lockstep: the tick is still processed, without a pose update).
  std::optional<common::Odometry> odometry;
  // Set when the tick has a depth frame; the inner value is nullopt when that frame failed
  // conversion (the tick still counts as delivered).
  std::optional<std::optional<common::Image>> depth;
  // Lockstep: the patches of the tick's stamp, when any arrived (nullptr = failed conversion).
  std::optional<PatchesPtr> patches;
  // Lockstep, ftu: the detections of the tick's stamp, likewise.
  std::optional<DetectionsPtr> detections;
  // Lockstep: the perception node was given up on for this tick (silent for clip_timeout).
  bool clip_timed_out = false;
};

// What the explorer's state says about a lockstep tick's semantic inputs.
struct SemanticGate {
  bool semantic_mission_running = false;  // a sage / sage-paper / semantics / ftu mission runs
  bool waiting_for_query = false;         // ... and its query embedding has not arrived
  bool detector = false;  // ftu: the perception node is the detector, not the CLIP server
};

struct RealtimeInputs {
  std::vector<common::Odometry> odometry;  // every valid pose received, in stamp order
  std::optional<common::Time> newest;      // the newest odometry stamp received (valid or not)
  // With a newest pose: one tick per depth frame up to it (stamp order), or one tick at the
  // newest pose when there is none.
  std::vector<TickInputs> ticks;
};

class InputSync {
 public:
  explicit InputSync(common::Duration clip_timeout = common::Duration::from_seconds(5.0));

  // Queued by stamp; a message that failed conversion is queued empty (nullopt / nullptr).
  void add_odometry(common::Time stamp, std::optional<common::Odometry> odometry);
  void add_depth(common::Time stamp, std::optional<common::Image> depth);
  void add_patches(common::Time stamp, PatchesPtr patches);
  void add_detections(common::Time stamp, DetectionsPtr detections);
  // A new mission starts: patches and detections of the previous one are dropped.
  void clear_patches() {
    clip_.outputs.clear();
    detector_.outputs.clear();
  }

  // The CLIP server was heard (any heartbeat) at wall time `wall_now`.
  void on_clip_heartbeat(common::Time wall_now) { clip_.heard = wall_now; }
  // The CLIP server registered for lockstep: semantic ticks now wait for its Acks. Returns
  // true the first time.
  bool on_clip_lockstep() { return clip_.register_lockstep(); }
  bool clip_lockstep() const { return clip_.lockstep; }
  // The CLIP server's Ack for the frame stamped `stamp`: how many patch messages it wrote.
  void on_clip_ack(common::Time stamp, uint32_t outputs) {
    clip_.acks[stamp.nanoseconds()] = outputs;
  }
  // The same for the detector (ftu missions).
  void on_detector_heartbeat(common::Time wall_now) { detector_.heard = wall_now; }
  bool on_detector_lockstep() { return detector_.register_lockstep(); }
  bool detector_lockstep() const { return detector_.lockstep; }
  void on_detector_ack(common::Time stamp, uint32_t outputs) {
    detector_.acks[stamp.nanoseconds()] = outputs;
  }

  // Lockstep: the inputs of `frame`, taken out of the queues (with everything older), once
  // complete; nullopt while the frame must wait.
  std::optional<TickInputs> take_lockstep(const lockstep::Frame& frame, const SemanticGate& gate,
                                          common::Time wall_now);

  // Real time: the poses and depth ticks received (see RealtimeInputs); depth frames newer
  // than the newest pose stay queued.
  RealtimeInputs take_realtime();
  // Real time: the patches stamped at or before `limit`, in stamp order, taken out.
  std::vector<std::pair<common::Time, PatchesPtr>> take_patches_until(common::Time limit);
  // Real time: the same for detections.
  std::vector<std::pair<common::Time, DetectionsPtr>> take_detections_until(common::Time limit);

  size_t queued_odometry() const { return odometry_.size(); }
  size_t queued_depth() const { return depth_.size(); }
  size_t queued_patches() const { return clip_.outputs.size(); }
  size_t queued_detections() const { return detector_.outputs.size(); }

 private:
  // One perception node's side of the lockstep: its outputs and Acks by stamp, whether it
  // takes part, and since when the current tick waits for it.
  template <class Ptr>
  struct Perception {
    std::map<int64_t, Ptr> outputs;
    std::map<int64_t, uint32_t> acks;  // lockstep: Ack_.outputs
    bool lockstep = false;
    std::optional<common::Time> wait_since;  // the current tick waits for it
    std::optional<common::Time> heard;       // its last heartbeat
    bool register_lockstep() {
      if (lockstep) return false;
      lockstep = true;
      return true;
    }
    // Whether tick `ns` may go (its Ack and counted outputs are in, or the node has been
    // silent for `timeout`: then timed_out); false while it must wait.
    bool ready(int64_t ns, common::Time wall_now, common::Duration timeout, bool& timed_out);
    void erase_through(int64_t ns) {
      acks.erase(acks.begin(), acks.upper_bound(ns));
      outputs.erase(outputs.begin(), outputs.upper_bound(ns));
    }
  };

  common::Duration clip_timeout_;
  std::map<int64_t, std::optional<common::Odometry>> odometry_;  // by stamp (ns)
  std::map<int64_t, std::optional<common::Image>> depth_;
  Perception<PatchesPtr> clip_;
  Perception<DetectionsPtr> detector_;
};

}  // namespace sage::explorer
