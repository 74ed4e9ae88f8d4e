// Helpers for Cyclone's C sequences (_maximum/_length/_buffer/_release) and strings.
#pragma once

#include <cstddef>
#include <cstring>
#include <type_traits>
#include <span>
#include <string>

namespace sage::transport {

// Points a sequence at caller-owned memory for writing; dds_write serialises a
// copy, so `data` only needs to live until the write returns. Never freed by DDS.
template <class Seq, class E>
void borrow(Seq& seq, E* data, size_t n) {
  seq._buffer = const_cast<std::remove_const_t<E>*>(data);
  seq._length = static_cast<uint32_t>(n);
  seq._maximum = static_cast<uint32_t>(n);
  seq._release = false;
}

// Read-only view of a received sequence.
template <class Seq>
auto view(const Seq& seq) {
  using E = std::remove_pointer_t<decltype(seq._buffer)>;
  return std::span<const E>(seq._buffer, seq._buffer ? seq._length : 0);
}

// A string field for writing: points at the std::string's buffer (no copy).
inline char* borrow(const std::string& s) { return const_cast<char*>(s.c_str()); }

// A message (an idlc C struct) with every field zero and every pointer null: the state the
// C API expects before an adapter fills it. The one place messages are zeroed.
template <class T>
T zeroed() {
  static_assert(std::is_trivially_copyable_v<T>, "an idlc C message type");
  T m;
  std::memset(&m, 0, sizeof(m));
  return m;
}

// A received string field (nullptr-safe).
inline std::string_view view_string(const char* s) { return s ? std::string_view(s) : ""; }

}  // namespace sage::transport
