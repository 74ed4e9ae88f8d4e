// Lockstep, the consumer's side (no DDS): what every lockstep participant (the explorer,
// the CLIP server, the scripted planner, a detector) does with the protocol of
// components/lockstep/coordinator.h, written once:
//   - registration: a Heartbeat{node, lockstep=true} every heartbeat_period_s of wall time
//     once the node's inputs are matched (a volatile frame published before matching would
//     be lost and never acknowledged), and not after it has left;
//   - the simulator's frame announcements (its heartbeats: sequence = frame, stamp, whether
//     the frame has camera images), queued by stamp;
//   - one Ack per announced frame, oldest first, once the node has consumed that frame's
//     inputs (which inputs a frame needs is the node's own rule: it looks at front()).
// A node's adapter translates messages into these calls; the rules are unit-tested here.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "components/common/time.h"

namespace sage::lockstep {

// The simulator's node name in heartbeats.
inline constexpr std::string_view kSimulatorNode = "sage-sim";

struct Frame {
  uint64_t frame = 0;       // the simulator's frame number (Heartbeat_.sequence)
  common::Time stamp;       // its simulated time (Heartbeat_.header.stamp)
  bool has_camera = false;  // the frame carries depth images (Heartbeat_.has_camera)
  bool has_color = false;   // the frame carries colour images (Heartbeat_.has_color)
};

// What goes into the Ack of a frame.
struct Ack {
  uint64_t frame = 0;
  common::Time stamp;
  uint32_t last_command_id = 0;  // the newest trajectory / command id the node published
  uint32_t outputs = 0;          // messages the node published for the frame (e.g. patches)
};

class LockstepClient {
 public:
  explicit LockstepClient(double heartbeat_period_s = 0.5);

  // A heartbeat from `node` (any node: only the simulator's announce frames). Returns
  // true when it was the simulator's.
  bool on_heartbeat(std::string_view node, uint64_t sequence, common::Time stamp, bool has_camera,
                    bool has_color);

  // Registration: the sequence number of the heartbeat to send now, or nullopt when none is
  // due (inputs not matched yet, the last one less than a period ago, or the node left).
  std::optional<uint64_t> heartbeat_due(common::Time wall_now, bool inputs_matched);
  // The node stops taking part (its mission ended): no more registration heartbeats. It
  // still acks announced frames, so that a simulator finishing its last frames is not held.
  void leave() { left_ = true; }
  // It takes part again (a new mission).
  void rejoin() { left_ = false; }
  bool left() const { return left_; }

  // The oldest announced frame not acknowledged yet.
  std::optional<Frame> front() const;
  size_t pending() const { return announced_.size(); }
  bool simulator_seen() const { return simulator_seen_; }
  // Acknowledges the front frame (it must exist): returns its Ack, and the frame is gone.
  Ack ack_front(uint32_t last_command_id, uint32_t outputs);
  // Acknowledges every announced frame stamped at or before `processed` (for a node whose
  // inputs are all on one stream, e.g. odometry): their Acks, oldest first.
  std::vector<Ack> ack_processed(common::Time processed, uint32_t last_command_id);

 private:
  double heartbeat_period_s_;
  std::map<int64_t, Frame> announced_;  // by stamp (ns)
  std::optional<common::Time> last_heartbeat_;
  uint64_t heartbeat_sequence_ = 0;
  bool simulator_seen_ = false;
  bool left_ = false;
};

}  // namespace sage::lockstep
