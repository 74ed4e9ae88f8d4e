// Versioned binary files of the project's own state (mission snapshots, docs/missions.md
// "Save and resume"): little-endian values, length-prefixed strings and arrays, and a file
// frame of magic + version + payload length + FNV-1a 64 checksum, so that a truncated,
// corrupt or foreign file is refused with a clear error and never half-read.
//
//   ByteWriter w;  w.u32(3);  w.floats(v);  std::string file = frame_file("SAGEMAP", 1, w.data());
//   auto payload = unframe_file(file, "SAGEMAP", 1);   // error: foreign / truncated / corrupt
//   ByteReader r(*payload);  uint32_t n = r.u32();  ...;  if (!r.ok()) -> r.error()
//
// Core, no DDS. The host must be little-endian (checked at compile time).
#pragma once

#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "components/common/result.h"

namespace sage::common {

static_assert(std::endian::native == std::endian::little, "snapshots are little-endian");

uint64_t fnv1a64(std::string_view bytes);

class ByteWriter {
 public:
  template <class T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const char*>(&v);
    data_.append(p, sizeof(T));
  }
  void u8(uint8_t v) { pod(v); }
  void u32(uint32_t v) { pod(v); }
  void u64(uint64_t v) { pod(v); }
  void i64(int64_t v) { pod(v); }
  void f32(float v) { pod(v); }
  void f64(double v) { pod(v); }
  void str(std::string_view s) {
    u64(s.size());
    data_.append(s);
  }
  template <class T>
  void array(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    u64(v.size());
    data_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  const std::string& data() const { return data_; }

 private:
  std::string data_;
};

// Reads what ByteWriter wrote. A read past the end (or an array larger than what is left)
// sets the error and returns zeros from then on; check ok() / error() at the end.
class ByteReader {
 public:
  explicit ByteReader(std::string_view data) : data_(data) {}
  template <class T>
  T pod() {
    static_assert(std::is_trivially_copyable_v<T>);
    T v{};
    if (!take(sizeof(T))) return v;
    std::memcpy(&v, data_.data() + pos_ - sizeof(T), sizeof(T));
    return v;
  }
  uint8_t u8() { return pod<uint8_t>(); }
  uint32_t u32() { return pod<uint32_t>(); }
  uint64_t u64() { return pod<uint64_t>(); }
  int64_t i64() { return pod<int64_t>(); }
  float f32() { return pod<float>(); }
  double f64() { return pod<double>(); }
  std::string str() {
    const uint64_t n = u64();
    if (!take_n(n, 1)) return {};
    return std::string(data_.substr(pos_ - n, n));
  }
  template <class T>
  std::vector<T> array() {
    const uint64_t n = u64();
    if (!take_n(n, sizeof(T))) return {};
    std::vector<T> v(n);
    std::memcpy(v.data(), data_.data() + pos_ - n * sizeof(T), n * sizeof(T));
    return v;
  }
  bool ok() const { return ok_; }
  bool at_end() const { return pos_ == data_.size(); }
  // "truncated at byte N" when a read went past the end.
  Status status() const;

 private:
  bool take(size_t n);
  bool take_n(uint64_t count, size_t size);
  std::string_view data_;
  size_t pos_ = 0;
  bool ok_ = true;
};

// magic (8 bytes, padded) + version u32 + payload length u64 + FNV-1a 64 of the payload +
// payload.
std::string frame_file(std::string_view magic, uint32_t version, std::string_view payload);
// The payload of a framed file. Errors: another magic ("not a ... file"), another version,
// a length that does not match the file (truncated), a checksum mismatch (corrupt).
Result<std::string> unframe_file(std::string_view file, std::string_view magic, uint32_t version);

// Writes bytes to path through path.tmp and a rename (a reader never sees half a file).
Status write_file_atomically(const std::string& path, std::string_view bytes);
// The whole file; an error names the path.
Result<std::string> read_file(const std::string& path);

}  // namespace sage::common
