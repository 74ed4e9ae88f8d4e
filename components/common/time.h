// Time and Duration: int64 nanoseconds, value types, no clock access.
//
// `Time` is a point on some clock's time line (wall time since the Unix epoch, or
// simulation time since the simulator started, see clock.h); it never reads a clock itself.
// `Duration` is a signed difference of two Times. Both are exact (integer nanoseconds);
// conversions from floating-point seconds round to the nearest nanosecond.
#pragma once

#include <chrono>
#include <cmath>
#include <compare>
#include <cstdint>
#include <ostream>
#include <string>

namespace sage::common {

class Duration {
 public:
  constexpr Duration() = default;

  static constexpr Duration from_nanoseconds(int64_t ns) { return Duration(ns); }
  static constexpr Duration from_microseconds(int64_t us) { return Duration(us * 1000); }
  static constexpr Duration from_milliseconds(int64_t ms) { return Duration(ms * 1000000); }
  // Rounds to the nearest nanosecond. `s` must be finite.
  static Duration from_seconds(double s) { return Duration(std::llround(s * 1e9)); }
  template <typename Rep, typename Period>
  static constexpr Duration from_chrono(std::chrono::duration<Rep, Period> d) {
    return Duration(std::chrono::duration_cast<std::chrono::nanoseconds>(d).count());
  }
  static constexpr Duration zero() { return Duration(0); }
  static constexpr Duration max() { return Duration(INT64_MAX); }

  constexpr int64_t nanoseconds() const { return ns_; }
  constexpr double seconds() const { return static_cast<double>(ns_) * 1e-9; }
  constexpr double milliseconds() const { return static_cast<double>(ns_) * 1e-6; }
  constexpr std::chrono::nanoseconds to_chrono() const { return std::chrono::nanoseconds(ns_); }

  // Multiplies by a real factor, rounding to the nearest nanosecond.
  Duration scaled(double factor) const {
    return Duration(std::llround(static_cast<double>(ns_) * factor));
  }

  constexpr Duration operator-() const { return Duration(-ns_); }
  constexpr Duration operator+(Duration o) const { return Duration(ns_ + o.ns_); }
  constexpr Duration operator-(Duration o) const { return Duration(ns_ - o.ns_); }
  constexpr Duration operator*(int64_t k) const { return Duration(ns_ * k); }
  constexpr Duration operator/(int64_t k) const { return Duration(ns_ / k); }
  constexpr Duration& operator+=(Duration o) {
    ns_ += o.ns_;
    return *this;
  }
  constexpr Duration& operator-=(Duration o) {
    ns_ -= o.ns_;
    return *this;
  }
  constexpr auto operator<=>(const Duration&) const = default;

 private:
  constexpr explicit Duration(int64_t ns) : ns_(ns) {}
  int64_t ns_ = 0;
};

// ROS builtin_interfaces/Time layout: `sec` may be negative, 0 <= nanosec < 1e9.
struct SecNanosec {
  int32_t sec = 0;
  uint32_t nanosec = 0;
};

class Time {
 public:
  constexpr Time() = default;  // zero: "no time yet" for a SimClock, the epoch otherwise

  static constexpr Time from_nanoseconds(int64_t ns) { return Time(ns); }
  // Rounds to the nearest nanosecond. `s` must be finite.
  static Time from_seconds(double s) { return Time(std::llround(s * 1e9)); }
  // From a ROS-style (sec, nanosec) pair; nanosec >= 1e9 carries into seconds.
  static constexpr Time from_sec_nanosec(int32_t sec, uint32_t nanosec) {
    return Time(static_cast<int64_t>(sec) * 1000000000 + static_cast<int64_t>(nanosec));
  }
  template <typename Clock, typename Dur>
  static constexpr Time from_chrono(std::chrono::time_point<Clock, Dur> t) {
    return Time(std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count());
  }
  static constexpr Time max() { return Time(INT64_MAX); }

  constexpr int64_t nanoseconds() const { return ns_; }
  constexpr double seconds() const { return static_cast<double>(ns_) * 1e-9; }
  // Floor division, so negative times give 0 <= nanosec < 1e9 as ROS expects.
  // Times outside the int32 seconds range (year 2038+) are not representable there.
  constexpr SecNanosec to_sec_nanosec() const {
    int64_t sec = ns_ / 1000000000;
    int64_t rem = ns_ % 1000000000;
    if (rem < 0) {
      rem += 1000000000;
      sec -= 1;
    }
    return {static_cast<int32_t>(sec), static_cast<uint32_t>(rem)};
  }
  constexpr bool is_zero() const { return ns_ == 0; }
  constexpr Duration since_epoch() const { return Duration::from_nanoseconds(ns_); }

  constexpr Time operator+(Duration d) const { return Time(ns_ + d.nanoseconds()); }
  constexpr Time operator-(Duration d) const { return Time(ns_ - d.nanoseconds()); }
  constexpr Duration operator-(Time o) const { return Duration::from_nanoseconds(ns_ - o.ns_); }
  constexpr Time& operator+=(Duration d) {
    ns_ += d.nanoseconds();
    return *this;
  }
  constexpr Time& operator-=(Duration d) {
    ns_ -= d.nanoseconds();
    return *this;
  }
  constexpr auto operator<=>(const Time&) const = default;

 private:
  constexpr explicit Time(int64_t ns) : ns_(ns) {}
  int64_t ns_ = 0;
};

constexpr Time operator+(Duration d, Time t) { return t + d; }
constexpr Duration operator*(int64_t k, Duration d) { return d * k; }

// Seconds with nine decimals: "12.000000042", "-0.500000000".
std::string to_string(Time t);
// Seconds with nine decimals and an "s" suffix: "0.250000000s".
std::string to_string(Duration d);
std::ostream& operator<<(std::ostream& os, Time t);
std::ostream& operator<<(std::ostream& os, Duration d);

}  // namespace sage::common
