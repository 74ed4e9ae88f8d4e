// Feeds a common::SimClock from rt/clock: the one place simulation time enters a
// process. Core code only sees the Clock interface (wall or simulated).
#pragma once

#include <memory>

#include "components/common/clock.h"
#include "components/common/log.h"
#include "components/transport/endpoint.h"

namespace sage::transport {

class SimClockFeed {
 public:
  SimClockFeed(const Participant& p, common::SimClock& clock);
  // Takes every pending rt/clock sample and advances the clock; a sample going
  // backwards is rejected (logged once, counted). Returns the samples applied.
  size_t pump();
  // The reader, to attach to a WaitSet.
  const RawReader& reader() const { return reader_.raw_const(); }
  uint64_t rejected() const { return rejects_.total(); }

 private:
  Reader<rosgraph_msgs_msg_dds__Clock_> reader_;
  common::SimClock& clock_;
  common::RejectCounter rejects_;
};

}  // namespace sage::transport
