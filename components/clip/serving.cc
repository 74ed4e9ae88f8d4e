#include "components/clip/serving.h"

#include "components/common/config.h"

namespace sage::clip {

void declare_config(FrameSelectionConfig& c, common::ConfigDeclarer& d) {
  d.name("FrameSelectionConfig");
  d.field("every_n_frames", c.every_n_frames, "frames").in_range(1u, 1000u);
  d.field("rate_hz", c.rate_hz, "Hz").in_range(0.0, 1000.0);
  d.field("queue_depth", c.queue_depth, "frames").in_range(1u, 64u);
}

bool FrameSelector::offer(common::Time stamp) {
  const uint64_t index = offered_++;
  if (last_taken_ && stamp <= *last_taken_) return false;
  if (index % config_.every_n_frames != 0) return false;
  if (config_.rate_hz > 0.0) {
    const double period_s = 1.0 / config_.rate_hz;
    // Stamps are integral nanoseconds: compare with a 1 us tolerance.
    if (due_ && (stamp - *due_).seconds() < -1e-6) return false;
    if (!due_ || (stamp - *due_).seconds() > period_s) {
      due_ = stamp + common::Duration::from_seconds(period_s);
    } else {
      due_ = *due_ + common::Duration::from_seconds(period_s);
    }
  }
  last_taken_ = stamp;
  ++taken_;
  return true;
}

void ThroughputMeter::record(common::Time done, double latency_ms) {
  items_.emplace_back(done, latency_ms);
  ++total_;
  expire(done);
}

void ThroughputMeter::expire(common::Time now) {
  while (!items_.empty() && (now - items_.front().first).seconds() > window_s_) items_.pop_front();
}

double ThroughputMeter::rate_hz(common::Time now) {
  expire(now);
  if (items_.size() < 2) return 0.0;
  const double span_s = (items_.back().first - items_.front().first).seconds();
  return span_s > 0.0 ? static_cast<double>(items_.size() - 1) / span_s : 0.0;
}

double ThroughputMeter::mean_latency_ms(common::Time now) {
  expire(now);
  if (items_.empty()) return 0.0;
  double s = 0;
  for (const auto& [t, ms] : items_) s += ms;
  return s / static_cast<double>(items_.size());
}

}  // namespace sage::clip
