// The serving policy of sage-clip-server, without DDS: which colour frames are encoded,
// the bounded work queue, and the health figures (core).
//
// Frame selection is a function of the frames' STAMPS (not of wall time), so a lockstep
// mission selects the same frames every run:
//   - every_n_frames: only every Nth offered frame is a candidate (1 = all);
//   - rate_hz > 0: a candidate is taken when its stamp reaches the next due time; the due
//     time then advances by 1 / rate_hz (re-anchored at the frame when the stream fell
//     more than a period behind, e.g. after a gap), so a 15 Hz camera at rate_hz 2 gives
//     frames 0, 8, 15, 23, 30, ... (2.0 Hz on average, the paper's flights).
//   - a stamp older than the newest taken one is refused (reordered or replayed frame).
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <utility>

#include "components/common/config_fwd.h"
#include "components/common/time.h"

namespace sage::clip {

struct FrameSelectionConfig {
  uint32_t every_n_frames = 1;  // frames, 1 = every frame is a candidate
  double rate_hz = 2.0;         // Hz, target encode rate; 0 = every candidate
  uint32_t queue_depth = 2;     // frames waiting for the encoder; the oldest is dropped
};
void declare_config(FrameSelectionConfig& c, common::ConfigDeclarer& d);

class FrameSelector {
 public:
  explicit FrameSelector(const FrameSelectionConfig& c) : config_(c) {}
  // Whether the frame with this stamp is to be encoded (and updates the state).
  bool offer(common::Time stamp);
  uint64_t offered() const { return offered_; }
  uint64_t taken() const { return taken_; }

 private:
  FrameSelectionConfig config_;
  uint64_t offered_ = 0;
  uint64_t taken_ = 0;
  std::optional<common::Time> due_;
  std::optional<common::Time> last_taken_;
};

// A FIFO of at most `capacity` items; push() beyond it drops (and returns) the OLDEST
// item: a late frame is worth less than a fresh one.
template <typename T>
class DropOldestQueue {
 public:
  explicit DropOldestQueue(size_t capacity) : capacity_(capacity < 1 ? 1 : capacity) {}
  std::optional<T> push(T item) {
    std::optional<T> dropped;
    if (items_.size() >= capacity_) {
      dropped = std::move(items_.front());
      items_.pop_front();
    }
    items_.push_back(std::move(item));
    return dropped;
  }
  std::optional<T> pop() {
    if (items_.empty()) return std::nullopt;
    T t = std::move(items_.front());
    items_.pop_front();
    return t;
  }
  size_t size() const { return items_.size(); }
  bool empty() const { return items_.empty(); }
  size_t capacity() const { return capacity_; }

 private:
  size_t capacity_;
  std::deque<T> items_;
};

// Output rate and latency over a sliding window of wall-clock time (health reporting only;
// never used for decisions that affect results).
class ThroughputMeter {
 public:
  explicit ThroughputMeter(double window_s = 5.0) : window_s_(window_s) {}
  // One item finished at wall time `done` after `latency_ms` (input received -> output).
  void record(common::Time done, double latency_ms);
  // Items per second over the window ending at `now` (0 with fewer than two items).
  double rate_hz(common::Time now);
  // Mean latency over the window (0 when empty).
  double mean_latency_ms(common::Time now);
  uint64_t total() const { return total_; }

 private:
  void expire(common::Time now);
  double window_s_;
  std::deque<std::pair<common::Time, double>> items_;
  uint64_t total_ = 0;
};

}  // namespace sage::clip
