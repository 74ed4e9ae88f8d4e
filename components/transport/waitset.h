// A waitset over several readers plus a guard condition for shutdown, so a
// process's main loop blocks on data instead of polling.
#pragma once

#include <chrono>
#include <cstdint>
#include <vector>

#include "components/transport/endpoint.h"

namespace sage::transport {

class WaitSet {
 public:
  explicit WaitSet(const Participant& p);
  // Wakes the waitset when `reader` has data; wait() reports `id` for it.
  void attach(const RawReader& reader, int64_t id);
  // Makes every wait() return at once with `kWakeId` until cleared (thread-safe).
  void wake();
  void clear_wake();
  // Blocks until something triggers or the timeout passes; returns triggered ids.
  std::vector<int64_t> wait(std::chrono::nanoseconds timeout);

  static constexpr int64_t kWakeId = -1;

 private:
  Entity waitset_;
  Entity guard_;
  std::vector<Entity> conditions_;
};

}  // namespace sage::transport
