// Replay timing (docs/recording.md, "Replay"): when a recorded message is published again.
// Core, no DDS: the replayer (components/record_node) asks it for every message's due time.
//
// A message logged at log_ns is due at wall_start + (log_ns - first_ns - start_offset) / rate;
// messages logged before first_ns + start_offset are skipped; with loop the recording starts
// over (the next pass begins one inter-message gap after the last message of the previous).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "components/common/clock.h"
#include "components/common/result.h"

namespace sage::record {

struct ReplayOptions {
  double rate = 1.0;            // 2 = twice as fast as recorded
  double start_offset_s = 0.0;  // skip the first S seconds of the recording
  bool loop = false;
  std::string topics;  // comma-separated DDS / ROS names; empty = every recorded one
};
common::Status validate(const ReplayOptions& o);  // rate > 0 and finite, offset >= 0

class ReplayTimeline {
 public:
  // first_ns / last_ns: the recording's first and last log times.
  ReplayTimeline(const ReplayOptions& o, uint64_t first_ns, uint64_t last_ns);
  // Whether a message of this log time is replayed at all (not before the start offset).
  bool plays(uint64_t log_ns) const { return log_ns >= start_ns_; }
  // The wall time at which the message of this log time is due in pass `pass` (0, 1, ...).
  common::Time due(uint64_t log_ns, common::Time wall_start, uint64_t pass = 0) const;
  // The length of one pass in wall time.
  common::Duration pass_duration() const;

 private:
  double rate_;
  uint64_t start_ns_, last_ns_;
  uint64_t period_ns_;  // one pass in recording time (including the gap before the next)
};

}  // namespace sage::record
