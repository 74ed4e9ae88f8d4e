// Type-aware printers for every message of the SAGE message set, built on the generated
// reflection (sage_msgs/reflection.h). Include as "sage_msgs/printers.h".
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "sage_msgs/reflection.h"
#include "sage_msgs/traits.h"

namespace sage::msgs {

struct PrintOptions {
  // A primitive array or sequence with more elements than this prints as a summary
  // (type, length, bytes, first elements) instead of its contents.
  size_t max_array_elements = 16;
};

// One-line JSON object. Strings are JSON-escaped (invalid UTF-8 bytes become U+FFFD),
// NaN and +-Inf print as null, 64-bit integers as plain numbers. A long primitive array is
// {"_summary": "sequence<uint8>", "length": N, "bytes": B, "first": [..up to 4..]}
// ("double[36]" for fixed arrays; for strings "bytes" counts the characters).
std::string to_json(const TypeInfo& type, const void* sample, const PrintOptions& options = {});

// YAML-like text as printed by `ros2 topic echo` (no trailing "---"): nested structs indent
// by two spaces, struct sequences are "- " lists, short primitive arrays print inline as
// [a, b, c], long ones as "data: <sequence<uint8>, 614400 elements, 614400 bytes>".
// NaN prints as nan, infinities as inf / -inf.
std::string to_text(const TypeInfo& type, const void* sample, const PrintOptions& options = {});

// TypeInfo of a generated C message type (never null for a DdsMessage).
template <DdsMessage T>
const TypeInfo& type_info() {
  static const TypeInfo* const info = find_type(MsgTraits<T>::kTypeName);
  return *info;
}

template <DdsMessage T>
std::string to_json(const T& msg, const PrintOptions& options = {}) {
  return to_json(type_info<T>(), &msg, options);
}

template <DdsMessage T>
std::string to_text(const T& msg, const PrintOptions& options = {}) {
  return to_text(type_info<T>(), &msg, options);
}

}  // namespace sage::msgs
