#include "components/explorer/input_sync.h"

#include <algorithm>

namespace sage::explorer {

InputSync::InputSync(common::Duration clip_timeout) : clip_timeout_(clip_timeout) {}

void InputSync::add_odometry(common::Time stamp, std::optional<common::Odometry> odometry) {
  odometry_[stamp.nanoseconds()] = std::move(odometry);
}

void InputSync::add_depth(common::Time stamp, std::optional<common::Image> depth) {
  depth_[stamp.nanoseconds()] = std::move(depth);
}

void InputSync::add_patches(common::Time stamp, PatchesPtr patches) {
  clip_.outputs[stamp.nanoseconds()] = std::move(patches);
}

void InputSync::add_detections(common::Time stamp, DetectionsPtr detections) {
  detector_.outputs[stamp.nanoseconds()] = std::move(detections);
}

template <class Ptr>
bool InputSync::Perception<Ptr>::ready(int64_t ns, common::Time wall_now, common::Duration timeout,
                                       bool& timed_out) {
  if (!lockstep) return true;
  auto ack = acks.find(ns);
  const bool have_ack = ack != acks.end();
  const bool complete = have_ack && (ack->second == 0 || outputs.count(ns) > 0);
  if (!complete) {
    // Wait as long as the node is alive (it heartbeats): a loaded machine slows the
    // mission down but must not change it. Go on without it once it has been silent
    // for the timeout.
    if (!wait_since) wait_since = wall_now;
    const common::Time h = heard ? std::max(*wait_since, *heard) : *wait_since;
    if (wall_now - h < timeout) return false;
    timed_out = true;
  }
  wait_since.reset();
  return true;
}

std::optional<TickInputs> InputSync::take_lockstep(const lockstep::Frame& frame,
                                                   const SemanticGate& gate,
                                                   common::Time wall_now) {
  const int64_t ns = frame.stamp.nanoseconds();
  auto od = odometry_.find(ns);
  if (od == odometry_.end()) return std::nullopt;
  auto dp = depth_.find(ns);
  if (frame.has_camera && dp == depth_.end()) return std::nullopt;
  TickInputs tick;
  tick.stamp = frame.stamp;
  // sage / semantics: no tick before the query embedding (the simulator waits, so the
  // mission does not depend on how fast the CLIP server answers), and each tick after the
  // CLIP server's Ack for it and, when it wrote patches for it, those patches.
  if (gate.semantic_mission_running) {
    if (gate.waiting_for_query) return std::nullopt;
    if (gate.detector) {
      if (!detector_.ready(ns, wall_now, clip_timeout_, tick.clip_timed_out)) return std::nullopt;
      if (auto d = detector_.outputs.find(ns); d != detector_.outputs.end()) {
        tick.detections = d->second;
      }
    } else {
      if (!clip_.ready(ns, wall_now, clip_timeout_, tick.clip_timed_out)) return std::nullopt;
      if (auto pq = clip_.outputs.find(ns); pq != clip_.outputs.end()) tick.patches = pq->second;
    }
  }
  clip_.erase_through(ns);
  detector_.erase_through(ns);
  if (dp != depth_.end()) tick.depth = std::move(dp->second);
  tick.odometry = std::move(od->second);
  odometry_.erase(odometry_.begin(), std::next(od));
  depth_.erase(depth_.begin(), depth_.upper_bound(ns));
  return tick;
}

RealtimeInputs InputSync::take_realtime() {
  RealtimeInputs in;
  for (auto& [ns, od] : odometry_) {
    if (od) in.odometry.push_back(std::move(*od));
    in.newest = common::Time::from_nanoseconds(ns);
  }
  odometry_.clear();
  if (!in.newest) return in;
  const int64_t newest_ns = in.newest->nanoseconds();
  for (auto it = depth_.begin(); it != depth_.end() && it->first <= newest_ns;) {
    TickInputs t;
    t.stamp = common::Time::from_nanoseconds(it->first);
    t.depth = std::move(it->second);
    in.ticks.push_back(std::move(t));
    it = depth_.erase(it);
  }
  if (in.ticks.empty()) {
    TickInputs t;
    t.stamp = *in.newest;
    in.ticks.push_back(std::move(t));
  }
  return in;
}

namespace {
template <class Ptr>
std::vector<std::pair<common::Time, Ptr>> take_until(std::map<int64_t, Ptr>& queue,
                                                     common::Time limit) {
  std::vector<std::pair<common::Time, Ptr>> out;
  for (auto it = queue.begin(); it != queue.end() && it->first <= limit.nanoseconds();) {
    out.emplace_back(common::Time::from_nanoseconds(it->first), std::move(it->second));
    it = queue.erase(it);
  }
  return out;
}
}  // namespace

std::vector<std::pair<common::Time, PatchesPtr>> InputSync::take_patches_until(common::Time limit) {
  return take_until(clip_.outputs, limit);
}

std::vector<std::pair<common::Time, DetectionsPtr>> InputSync::take_detections_until(
    common::Time limit) {
  return take_until(detector_.outputs, limit);
}

}  // namespace sage::explorer
