#include "components/lockstep/client.h"

#include <cassert>

namespace sage::lockstep {

LockstepClient::LockstepClient(double heartbeat_period_s)
    : heartbeat_period_s_(heartbeat_period_s) {}

bool LockstepClient::on_heartbeat(std::string_view node, uint64_t sequence, common::Time stamp,
                                  bool has_camera, bool has_color) {
  if (node != kSimulatorNode) return false;
  simulator_seen_ = true;
  announced_[stamp.nanoseconds()] = Frame{sequence, stamp, has_camera, has_color};
  return true;
}

std::optional<uint64_t> LockstepClient::heartbeat_due(common::Time wall_now, bool inputs_matched) {
  if (left_ || !inputs_matched) return std::nullopt;
  if (last_heartbeat_ && (wall_now - *last_heartbeat_).seconds() <= heartbeat_period_s_) {
    return std::nullopt;
  }
  last_heartbeat_ = wall_now;
  return ++heartbeat_sequence_;
}

std::optional<Frame> LockstepClient::front() const {
  if (announced_.empty()) return std::nullopt;
  return announced_.begin()->second;
}

Ack LockstepClient::ack_front(uint32_t last_command_id, uint32_t outputs) {
  assert(!announced_.empty());
  const Frame f = announced_.begin()->second;
  announced_.erase(announced_.begin());
  return Ack{f.frame, f.stamp, last_command_id, outputs};
}

std::vector<Ack> LockstepClient::ack_processed(common::Time processed, uint32_t last_command_id) {
  std::vector<Ack> acks;
  while (!announced_.empty() && announced_.begin()->second.stamp <= processed) {
    acks.push_back(ack_front(last_command_id, 0));
  }
  return acks;
}

}  // namespace sage::lockstep
