// Clocks. Time is always injected: core code takes a `const Clock&` (or a Time argument)
// and never reads std::chrono clocks itself.
//
//   WallClock    real time (system_clock) for stamps; hardware and live demos.
//   SimClock     simulation time, set from outside (the DDS adapter reading rt/clock);
//                refuses to go backwards.
//   ManualClock  for tests: set/advance freely.
//
// `Stopwatch` measures real elapsed time (steady, monotonic) for per-cycle timing metrics;
// it is never a source of stamps.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>

#include "components/common/time.h"

namespace sage::common {

class Clock {
 public:
  virtual ~Clock() = default;

  // The current time on this clock's time line.
  virtual Time now() const = 0;
  // True when time is driven from outside (simulation, replay, tests), i.e. does not
  // follow the wall clock.
  virtual bool is_simulated() const { return false; }
  // Blocks until now() >= t, at most `timeout` of *real* time, or until interrupt().
  // Returns true iff now() >= t on return.
  virtual bool wait_until(Time t, Duration timeout) const = 0;
  // Wakes every wait_until() (they return false unless the time was reached) and makes
  // later waits return immediately. For shutdown.
  virtual void interrupt() = 0;
};

class WallClock final : public Clock {
 public:
  // system_clock since the Unix epoch (what ROS stamps use).
  Time now() const override;
  // steady_clock: monotonic, arbitrary epoch; for measuring durations only.
  static Time steady_now();
  bool wait_until(Time t, Duration timeout) const override;
  void interrupt() override;

 private:
  mutable std::mutex mu_;
  mutable std::condition_variable cv_;
  bool interrupted_ = false;
};

// Shared implementation of externally-driven clocks.
class SettableClock : public Clock {
 public:
  explicit SettableClock(Time start) : now_(start) {}
  Time now() const override;
  bool is_simulated() const override { return true; }
  bool wait_until(Time t, Duration timeout) const override;
  void interrupt() override;

 protected:
  void store_and_notify(Time t);  // caller holds no lock
  mutable std::mutex mu_;
  mutable std::condition_variable cv_;
  Time now_;
  bool interrupted_ = false;
};

// Simulation time. Starts at `start` (default zero = no clock message received yet).
class SimClock final : public SettableClock {
 public:
  explicit SimClock(Time start = Time{}) : SettableClock(start) {}

  // Sets the time. Returns false (and counts a rejection) if `t` is earlier than now();
  // equal times are accepted (duplicate clock messages).
  bool set(Time t);
  // set(now() + d); d must be >= 0.
  bool advance(Duration d);
  // Number of set()/advance() calls rejected for going backwards.
  uint64_t rejected_count() const { return rejected_.load(); }
  // True once set() has accepted a time.
  bool has_time() const;

 private:
  std::atomic<uint64_t> rejected_{0};
  bool has_time_ = false;
};

// Test clock: any time can be set, backwards included.
class ManualClock final : public SettableClock {
 public:
  explicit ManualClock(Time start = Time{}) : SettableClock(start) {}
  void set(Time t) { store_and_notify(t); }
  void advance(Duration d);
};

// Measures elapsed real time with steady_clock (monotonic). For timing metrics only.
class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  void restart() { start_ = std::chrono::steady_clock::now(); }
  Duration elapsed() const {
    return Duration::from_chrono(std::chrono::steady_clock::now() - start_);
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace sage::common
