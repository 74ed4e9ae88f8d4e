#include "components/transport/clock_feed.h"

#include "components/transport/convert.h"

namespace sage::transport {

SimClockFeed::SimClockFeed(const Participant& p, common::SimClock& clock)
    : reader_(p, topics::kClock), clock_(clock), rejects_(common::logger("clock"), "rt/clock") {}

size_t SimClockFeed::pump() {
  size_t applied = 0;
  reader_.take([&](const rosgraph_msgs_msg_dds__Clock_& m, const dds_sample_info_t&) {
    const common::Time t = from_msg(m.clock);
    if (clock_.set(t)) {
      ++applied;
    } else {
      rejects_.reject("time went backwards",
                      "clock " + common::to_string(t) + " < " + common::to_string(clock_.now()));
    }
  }, 1024);
  return applied;
}

}  // namespace sage::transport
