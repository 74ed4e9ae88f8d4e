#include "components/common/clock.h"

#include <algorithm>

namespace sage::common {
namespace {

using SteadyPoint = std::chrono::steady_clock::time_point;

SteadyPoint steady_deadline(Duration timeout) {
  const auto now = std::chrono::steady_clock::now();
  // Saturate so Duration::max() means "no timeout" without overflowing the time_point.
  const auto room = SteadyPoint::max() - now;
  if (timeout.to_chrono() >= room) return SteadyPoint::max();
  return now + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                   std::max(timeout, Duration::zero()).to_chrono());
}

}  // namespace

// ---------------------------------------------------------------- WallClock

Time WallClock::now() const { return Time::from_chrono(std::chrono::system_clock::now()); }

Time WallClock::steady_now() { return Time::from_chrono(std::chrono::steady_clock::now()); }

bool WallClock::wait_until(Time t, Duration timeout) const {
  const SteadyPoint deadline = steady_deadline(timeout);
  std::unique_lock<std::mutex> lock(mu_);
  while (true) {
    const Duration remaining = t - now();
    if (remaining <= Duration::zero()) return true;
    if (interrupted_) return false;
    const SteadyPoint steady_now = std::chrono::steady_clock::now();
    if (steady_now >= deadline) return false;
    // Re-check the wall clock at least every 100 ms in case it is stepped.
    const auto step = std::min<std::chrono::nanoseconds>(
        {remaining.to_chrono(), std::chrono::nanoseconds(100'000'000),
         std::chrono::duration_cast<std::chrono::nanoseconds>(deadline - steady_now)});
    cv_.wait_for(lock, step);
  }
}

void WallClock::interrupt() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    interrupted_ = true;
  }
  cv_.notify_all();
}

// ---------------------------------------------------------------- SettableClock

Time SettableClock::now() const {
  std::lock_guard<std::mutex> lock(mu_);
  return now_;
}

bool SettableClock::wait_until(Time t, Duration timeout) const {
  const SteadyPoint deadline = steady_deadline(timeout);
  std::unique_lock<std::mutex> lock(mu_);
  const auto reached = [&] { return now_ >= t || interrupted_; };
  if (deadline == SteadyPoint::max()) {
    cv_.wait(lock, reached);
  } else {
    cv_.wait_until(lock, deadline, reached);
  }
  return now_ >= t;
}

void SettableClock::interrupt() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    interrupted_ = true;
  }
  cv_.notify_all();
}

void SettableClock::store_and_notify(Time t) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    now_ = t;
  }
  cv_.notify_all();
}

// ---------------------------------------------------------------- SimClock

bool SimClock::set(Time t) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (t < now_) {
      rejected_.fetch_add(1);
      return false;
    }
    now_ = t;
    has_time_ = true;
  }
  cv_.notify_all();
  return true;
}

bool SimClock::advance(Duration d) {
  if (d < Duration::zero()) {
    rejected_.fetch_add(1);
    return false;
  }
  {
    std::lock_guard<std::mutex> lock(mu_);
    now_ += d;
    has_time_ = true;
  }
  cv_.notify_all();
  return true;
}

bool SimClock::has_time() const {
  std::lock_guard<std::mutex> lock(mu_);
  return has_time_;
}

// ---------------------------------------------------------------- ManualClock

void ManualClock::advance(Duration d) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    now_ += d;
  }
  cv_.notify_all();
}

}  // namespace sage::common
