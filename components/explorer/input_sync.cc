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
  patches_[stamp.nanoseconds()] = std::move(patches);
}

bool InputSync::on_clip_lockstep() {
  if (clip_lockstep_) return false;
  clip_lockstep_ = true;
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
    auto pq = patches_.find(ns);
    if (clip_lockstep_) {
      auto ack = clip_acks_.find(ns);
      const bool have_ack = ack != clip_acks_.end();
      const bool complete = have_ack && (ack->second == 0 || pq != patches_.end());
      if (!complete) {
        // Wait as long as the server is alive (it heartbeats): a loaded machine slows the
        // mission down but must not change it. Go on without it once it has been silent
        // for clip_timeout.
        if (!clip_wait_since_) clip_wait_since_ = wall_now;
        const common::Time heard =
            clip_heard_ ? std::max(*clip_wait_since_, *clip_heard_) : *clip_wait_since_;
        if (wall_now - heard < clip_timeout_) return std::nullopt;
        tick.clip_timed_out = true;
      }
      clip_wait_since_.reset();
    }
    if (pq != patches_.end()) tick.patches = pq->second;
  }
  clip_acks_.erase(clip_acks_.begin(), clip_acks_.upper_bound(ns));
  patches_.erase(patches_.begin(), patches_.upper_bound(ns));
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

std::vector<std::pair<common::Time, PatchesPtr>> InputSync::take_patches_until(common::Time limit) {
  std::vector<std::pair<common::Time, PatchesPtr>> out;
  for (auto it = patches_.begin(); it != patches_.end() && it->first <= limit.nanoseconds();) {
    out.emplace_back(common::Time::from_nanoseconds(it->first), std::move(it->second));
    it = patches_.erase(it);
  }
  return out;
}

}  // namespace sage::explorer
