#include "components/clip/frame_sync.h"

#include <algorithm>

namespace sage::clip {

FrameSync::FrameSync(const FrameSelectionConfig& selection, bool oracle, bool lockstep,
                     common::Duration pairing_horizon)
    : selector_(selection),
      oracle_(oracle),
      lockstep_(lockstep),
      horizon_ns_(pairing_horizon.nanoseconds()) {}

bool FrameSync::select_lockstep(int64_t ns) {
  if (auto it = selected_.find(ns); it != selected_.end()) return it->second;
  // Camera frames arrive in stamp order (the simulator sends a frame only after every Ack of
  // the previous one), so this is the order the selector must see.
  if (ns < newest_decided_ns_) ++out_of_order_;
  newest_decided_ns_ = std::max(newest_decided_ns_, ns);
  return selected_[ns] = selector_.offer(common::Time::from_nanoseconds(ns));
}

std::optional<CameraFrame> FrameSync::on_colour(
    common::Time stamp, const std::function<std::optional<CameraFrame>()>& make) {
  const int64_t ns = stamp.nanoseconds();
  if (lockstep_) {
    colour_[ns] = select_lockstep(ns) ? make() : std::nullopt;
    return std::nullopt;
  }
  if (!selector_.offer(stamp)) return std::nullopt;
  std::optional<CameraFrame> f = make();
  if (!f) return std::nullopt;
  if (oracle_) {
    pending_[ns] = std::move(*f);
    return std::nullopt;
  }
  return f;
}

void FrameSync::on_instance(common::Time stamp,
                            const std::function<std::optional<common::Image>()>& convert) {
  const int64_t ns = stamp.nanoseconds();
  if (lockstep_ && !select_lockstep(ns)) {
    instances_[ns] = std::nullopt;  // not encoded: no copy
    return;
  }
  instances_[ns] = convert();
}

void FrameSync::on_odometry(common::Time stamp) {
  newest_odom_ns_ = std::max(newest_odom_ns_, stamp.nanoseconds());
}

std::optional<LockstepFrame> FrameSync::take_lockstep(common::Time stamp, bool has_color) {
  LockstepFrame out;
  if (!has_color) return out;
  const int64_t ns = stamp.nanoseconds();
  auto c = colour_.find(ns);
  if (c == colour_.end()) return std::nullopt;
  if (oracle_ && (instances_.find(ns) == instances_.end() || newest_odom_ns_ < ns)) {
    return std::nullopt;
  }
  std::optional<CameraFrame> f = std::move(c->second);
  if (f && select_lockstep(ns)) {
    bool ok = true;
    if (oracle_) {
      auto& in = instances_[ns];
      ok = in.has_value();
      if (ok) f->instance = std::move(*in);
    }
    if (ok) {
      out.encode = std::move(f);
    } else {
      out.dropped = true;
    }
  }
  colour_.erase(colour_.begin(), std::next(colour_.find(ns)));
  instances_.erase(instances_.begin(), instances_.upper_bound(ns));
  selected_.erase(selected_.begin(), selected_.upper_bound(ns));
  return out;
}

void FrameSync::trim(size_t max_frames) {
  while (colour_.size() > max_frames) colour_.erase(colour_.begin());
  while (instances_.size() > max_frames) instances_.erase(instances_.begin());
}

std::vector<CameraFrame> FrameSync::take_paired(bool ground_truth_ready, uint64_t& dropped) {
  std::vector<CameraFrame> out;
  // Pair selected colour frames with their instance images (same stamp).
  for (auto it = pending_.begin(); it != pending_.end() && ground_truth_ready;) {
    auto in = instances_.find(it->first);
    if (in == instances_.end()) {
      ++it;
      continue;
    }
    CameraFrame f = std::move(it->second);
    it = pending_.erase(it);
    if (!in->second) {
      ++dropped;
      continue;
    }
    f.instance = std::move(*in->second);
    out.push_back(std::move(f));
  }
  // Bounded: frames whose partner did not come within the horizon are dropped.
  const int64_t newest = std::max(pending_.empty() ? 0 : pending_.rbegin()->first,
                                  instances_.empty() ? 0 : instances_.rbegin()->first);
  const int64_t horizon = newest - horizon_ns_;
  for (auto it = pending_.begin(); it != pending_.end() && it->first < horizon;) {
    it = pending_.erase(it);
    ++dropped;
  }
  instances_.erase(instances_.begin(), instances_.lower_bound(horizon));
  while (instances_.size() > 16) instances_.erase(instances_.begin());
  return out;
}

}  // namespace sage::clip
