#include "components/common/time.h"

#include <cinttypes>
#include <cstdio>

namespace sage::common {
namespace {

std::string format_ns(int64_t ns) {
  // Work in unsigned magnitude so INT64_MIN does not overflow.
  const bool negative = ns < 0;
  const uint64_t mag = negative ? static_cast<uint64_t>(-(ns + 1)) + 1 : static_cast<uint64_t>(ns);
  char buf[48];
  std::snprintf(buf, sizeof(buf), "%s%" PRIu64 ".%09" PRIu64, negative ? "-" : "",
                mag / 1000000000u, mag % 1000000000u);
  return buf;
}

}  // namespace

std::string to_string(Time t) { return format_ns(t.nanoseconds()); }
std::string to_string(Duration d) { return format_ns(d.nanoseconds()) + "s"; }
std::ostream& operator<<(std::ostream& os, Time t) { return os << to_string(t); }
std::ostream& operator<<(std::ostream& os, Duration d) { return os << to_string(d); }

}  // namespace sage::common
