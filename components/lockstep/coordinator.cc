#include "components/lockstep/coordinator.h"

#include "components/common/config.h"

#include <algorithm>
#include <stdexcept>

namespace sage::lockstep {

void declare_config(LockstepConfig& c, common::ConfigDeclarer& d) {
  d.name("LockstepConfig");
  d.field("required_consumers", c.required_consumers);
  d.field("registration_timeout_s", c.registration_timeout_s, "s").greater_than(0.0);
  d.field("ack_timeout_s", c.ack_timeout_s, "s").greater_than(0.0);
}

LockstepCoordinator::LockstepCoordinator(LockstepConfig config) : config_(std::move(config)) {}

void LockstepCoordinator::on_heartbeat(const std::string& node, common::Time wall_now) {
  if (!started_registration_) {
    started_registration_ = true;
    first_seen_ = wall_now;
  }
  last_heard_[node] = wall_now;
  last_heard_[node] = wall_now;
  if (consumers_.count(node) ||
      std::find(dropped_.begin(), dropped_.end(), node) != dropped_.end()) {
    return;
  }
  if (frame_) {
    pending_registrations_.insert(node);  // joins at the next frame
  } else {
    consumers_.insert(node);
  }
}

void LockstepCoordinator::on_ack(const std::string& node, uint64_t frame) {
  auto& last = last_ack_[node];
  last = std::max(last, frame);
}

bool LockstepCoordinator::consumers_ready(common::Time wall_now) {
  if (!started_registration_) {
    started_registration_ = true;
    first_seen_ = wall_now;
  }
  std::vector<std::string> missing;
  for (const auto& r : config_.required_consumers) {
    if (!consumers_.count(r)) missing.push_back(r);
  }
  if (missing.empty()) return true;
  if ((wall_now - first_seen_).seconds() > config_.registration_timeout_s) {
    std::string names;
    for (const auto& m : missing) names += (names.empty() ? "" : ", ") + m;
    throw std::runtime_error("lockstep: required consumer(s) did not register within " +
                             std::to_string(config_.registration_timeout_s) + " s: " + names);
  }
  return false;
}

void LockstepCoordinator::begin_frame(uint64_t frame, common::Time wall_now) {
  for (const auto& n : pending_registrations_) consumers_.insert(n);
  pending_registrations_.clear();
  frame_ = frame;
  frame_started_ = wall_now;
}

std::vector<std::string> LockstepCoordinator::waiting_for() const {
  std::vector<std::string> w;
  if (!frame_) return w;
  for (const auto& c : consumers_) {
    auto it = last_ack_.find(c);
    if (it == last_ack_.end() || it->second < *frame_) w.push_back(c);
  }
  return w;
}

bool LockstepCoordinator::may_advance(common::Time wall_now) {
  if (!frame_) return true;
  auto waiting = waiting_for();
  if (waiting.empty()) return true;
  bool all_silent = true;
  for (const auto& w : waiting) {
    common::Time heard = frame_started_;
    if (auto it = last_heard_.find(w); it != last_heard_.end() && it->second > heard) {
      heard = it->second;
    }
    if ((wall_now - heard).seconds() > config_.ack_timeout_s) {
      consumers_.erase(w);
      dropped_.push_back(w);
    } else {
      all_silent = false;
    }
  }
  return all_silent;
}

}  // namespace sage::lockstep
