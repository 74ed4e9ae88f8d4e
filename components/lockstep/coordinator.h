// Lockstep simulation protocol, the simulator's side (no DDS; the consumers' side is
// components/lockstep/client.h): the simulator owns time and advances only
// after every registered consumer acknowledged the current frame, so a mission is
// deterministic for a seed and runs as fast as the slowest consumer allows.
//
// Wire protocol (topics in components/transport/topics.h):
//   consumers -> rt/sage/lockstep/heartbeat  Heartbeat{node, lockstep=true}   (register, 2 Hz)
//   sim       -> rt/sage/lockstep/heartbeat  Heartbeat{node="sage-sim", sequence=N,
//                                            stamp=t_N, has_camera}  after frame N's
//                                            messages (odometry, and images iff has_camera)
//   consumers -> rt/sage/lockstep/ack        Ack{node, frame=N}  once frame N's inputs are
//                                            consumed and their outputs published
// A consumer that stays silent (neither heartbeat nor ack) longer than the ack timeout is
// dropped (reported once) and the mission goes on; the run then records that it was not
// fully lockstep. A consumer that heartbeats is alive and waited for however long a frame
// takes it (a loaded machine slows a mission down, it never changes it).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "components/common/config_fwd.h"
#include "components/common/time.h"

namespace sage::lockstep {

struct LockstepConfig {
  // Consumers that must register before the first frame (e.g. "sage-explorer").
  std::vector<std::string> required_consumers;
  // Wall time to wait for the required consumers before giving up.
  double registration_timeout_s = 30.0;
  // Wall time a registered consumer may stay silent (no heartbeat, no ack for the current
  // frame) before it is dropped.
  double ack_timeout_s = 30.0;
};
void declare_config(LockstepConfig& c, common::ConfigDeclarer& d);

class LockstepCoordinator {
 public:
  explicit LockstepCoordinator(LockstepConfig config);

  // A node announced itself as a lockstep consumer. Registrations after the first
  // frame take part from the next frame on.
  void on_heartbeat(const std::string& node, common::Time wall_now);
  // A consumer acknowledged a frame (older or unknown frames are ignored).
  void on_ack(const std::string& node, uint64_t frame);

  // True once every required consumer has registered. Throws std::runtime_error
  // when the registration timeout passed (names the missing consumers).
  bool consumers_ready(common::Time wall_now);
  // The simulator published frame `frame`; acks are now awaited from all consumers.
  void begin_frame(uint64_t frame, common::Time wall_now);
  // True when every active consumer acknowledged the current frame. Consumers past
  // the ack timeout are dropped here (see dropped()).
  bool may_advance(common::Time wall_now);

  const std::set<std::string>& consumers() const { return consumers_; }
  const std::vector<std::string>& dropped() const { return dropped_; }
  std::optional<uint64_t> current_frame() const { return frame_; }
  // Names of consumers that have not acknowledged the current frame yet.
  std::vector<std::string> waiting_for() const;

 private:
  LockstepConfig config_;
  std::set<std::string> consumers_;
  std::set<std::string> pending_registrations_;
  std::map<std::string, uint64_t> last_ack_;
  std::map<std::string, common::Time> last_heard_;  // wall time of its last heartbeat
  std::vector<std::string> dropped_;
  std::optional<uint64_t> frame_;
  common::Time first_seen_{};
  bool started_registration_ = false;
  common::Time frame_started_{};
};

}  // namespace sage::lockstep
