#include "components/record/replay.h"

#include <algorithm>
#include <cmath>

namespace sage::record {

common::Status validate(const ReplayOptions& o) {
  if (!std::isfinite(o.rate) || !(o.rate > 0.0)) {
    return common::Error{"replay: rate must be a finite number > 0"};
  }
  if (!std::isfinite(o.start_offset_s) || o.start_offset_s < 0.0) {
    return common::Error{"replay: start offset must be >= 0 s"};
  }
  return common::ok_status();
}

ReplayTimeline::ReplayTimeline(const ReplayOptions& o, uint64_t first_ns, uint64_t last_ns)
    : rate_(o.rate),
      start_ns_(first_ns + static_cast<uint64_t>(std::llround(o.start_offset_s * 1e9))),
      last_ns_(last_ns) {
  const uint64_t span = last_ns_ > start_ns_ ? last_ns_ - start_ns_ : 0;
  // The next pass starts one average inter-message gap after the last message (at least 1 ms).
  period_ns_ = span + std::max<uint64_t>(span / 1000, 1000000);
}

common::Time ReplayTimeline::due(uint64_t log_ns, common::Time wall_start, uint64_t pass) const {
  const double since = static_cast<double>(log_ns - std::min(log_ns, start_ns_)) +
                       static_cast<double>(pass) * static_cast<double>(period_ns_);
  return wall_start + common::Duration::from_nanoseconds(std::llround(since / rate_));
}

common::Duration ReplayTimeline::pass_duration() const {
  return common::Duration::from_nanoseconds(std::llround(static_cast<double>(period_ns_) / rate_));
}

}  // namespace sage::record
