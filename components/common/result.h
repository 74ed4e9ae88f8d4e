// Result<T> / Status: the return type for runtime failures (bad input, timeouts, missing
// data). A small stand-in for std::expected<T, Error>, which g++ 12 does not ship.
//
//   Result<Quat> q = checked_quaternion(x, y, z, w);
//   if (!q.ok()) return Error{"odometry: " + q.error().message};
//   use(q.value());
//
//   Status s = validate_image(...);        // Status == Result<void>
//   if (!s.ok()) counter.reject("bad image", s.error().message);
//
// Programmer errors (calling value() on an error, error() on a value) are assertions.
#pragma once

#include <cassert>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>

namespace sage::common {

// A runtime failure: a message that is meant for a human (log line, CLI output). Prefix
// context as the error travels up: `Error{"loading mapping: " + e.message}`.
struct Error {
  std::string message;
};

// Either a value of type T or an Error.
template <typename T>
class [[nodiscard]] Result {
  static_assert(!std::is_same_v<std::decay_t<T>, Error>, "Result<Error> is meaningless");
  static_assert(!std::is_reference_v<T>, "Result<T&> is not supported");

 public:
  using value_type = T;

  // Implicit on purpose, so functions can `return value;` or `return Error{...};`.
  Result(const T& value) : value_(value) {}          // NOLINT
  Result(T&& value) : value_(std::move(value)) {}    // NOLINT
  Result(Error error) : error_(std::move(error)) {}  // NOLINT

  bool ok() const { return value_.has_value(); }
  explicit operator bool() const { return ok(); }

  // Asserts ok().
  const T& value() const& {
    assert(ok() && "Result::value() called on an error");
    return *value_;
  }
  T& value() & {
    assert(ok() && "Result::value() called on an error");
    return *value_;
  }
  T&& value() && {
    assert(ok() && "Result::value() called on an error");
    return std::move(*value_);
  }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

  // Asserts !ok().
  const Error& error() const {
    assert(!ok() && "Result::error() called on a value");
    return error_;
  }

  template <typename U>
  T value_or(U&& fallback) const& {
    return ok() ? value() : static_cast<T>(std::forward<U>(fallback));
  }
  template <typename U>
  T value_or(U&& fallback) && {
    return ok() ? std::move(*value_) : static_cast<T>(std::forward<U>(fallback));
  }

 private:
  std::optional<T> value_;
  Error error_;  // meaningful only when !value_
};

// Success or an Error. Default-constructed Status is ok.
template <>
class [[nodiscard]] Result<void> {
 public:
  using value_type = void;

  Result() = default;
  Result(Error error) : error_(std::move(error)), ok_(false) {}  // NOLINT

  bool ok() const { return ok_; }
  explicit operator bool() const { return ok_; }
  void value() const { assert(ok_ && "Status::value() called on an error"); }

  // Asserts !ok().
  const Error& error() const {
    assert(!ok_ && "Status::error() called on success");
    return error_;
  }

 private:
  Error error_;
  bool ok_ = true;
};

using Status = Result<void>;

// The ok Status, for readability: `return ok_status();`.
inline Status ok_status() { return Status{}; }

}  // namespace sage::common
