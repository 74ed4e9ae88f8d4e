// Minimal image container of the renderer, laid out like sensor_msgs/Image (row-major,
// `step` bytes per row, host byte order = little endian, is_bigendian = 0) so that it can be
// swapped for the project's common image type. Encodings used here:
//   "16UC1" depth in mm (uint16, 0 = no return)      "32FC1" depth in m (float, NaN = no return)
//   "rgb8"  colour (3 x uint8)                       "32SC1" instance ids (int32, -1 = no hit)
//   "16UC1" also for instance ids (see to_instance16)
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace sage::sim::render {

struct Image {
  int width = 0;   // px
  int height = 0;  // px
  int step = 0;    // bytes per row
  std::string encoding;
  std::vector<uint8_t> data;  // height * step bytes

  // Reads pixel (u, v) as T (T must match the encoding's channel type; rgb8 -> use rgb_at).
  template <typename T>
  T at(int u, int v) const {
    T value;
    std::memcpy(
        &value,
        data.data() + static_cast<std::size_t>(v) * step + static_cast<std::size_t>(u) * sizeof(T),
        sizeof(T));
    return value;
  }
  template <typename T>
  void set(int u, int v, T value) {
    std::memcpy(
        data.data() + static_cast<std::size_t>(v) * step + static_cast<std::size_t>(u) * sizeof(T),
        &value, sizeof(T));
  }
  const uint8_t* rgb_at(int u, int v) const {
    return data.data() + static_cast<std::size_t>(v) * step + static_cast<std::size_t>(u) * 3;
  }
};

// Bytes per pixel of a supported encoding ("16UC1", "32FC1", "rgb8", "32SC1"); 0 otherwise.
int bytes_per_pixel(const std::string& encoding);

// Allocates width x height (zero-filled, tightly packed). Throws std::invalid_argument on an
// unsupported encoding or non-positive size.
Image make_image(int width, int height, const std::string& encoding);

// (Re)shapes `img` to width x height / encoding, reusing its storage; contents unspecified.
void reshape_image(Image* img, int width, int height, const std::string& encoding);

// 32SC1 instance ids -> 16UC1: -1 (no hit) -> 65535, ids in [0, 65534] unchanged.
// Throws std::out_of_range if an id does not fit.
Image to_instance16(const Image& instance32);

inline constexpr int32_t kNoHitInstance = -1;
inline constexpr uint16_t kNoHitInstance16 = 65535;

}  // namespace sage::sim::render
