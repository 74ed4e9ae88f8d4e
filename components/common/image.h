// The core image type (no middleware types). The transport adapter validates incoming
// sensor_msgs/Image fields with validate_image() and copies them into an Image.
#pragma once

#include <cassert>
#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "components/common/result.h"
#include "components/common/time.h"

namespace sage::common {

enum class Encoding {
  kMono8,          // "mono8"  uint8
  kMono16,         // "mono16" uint16
  kRgb8,           // "rgb8"   Rgb8
  kBgr8,           // "bgr8"   Bgr8
  kDepth16UC1,     // "16UC1"  uint16 depth in millimetres, 0 = no return
  kDepth32FC1,     // "32FC1"  float depth in metres, NaN / 0 = no return
  kInstance32SC1,  // "32SC1"  int32 instance id
};

// ROS encoding string -> Encoding; nullopt for anything else (case-sensitive, as in ROS).
std::optional<Encoding> parse_encoding(std::string_view ros_encoding);
// The ROS encoding string.
std::string_view to_string(Encoding e);
uint32_t bytes_per_pixel(Encoding e);
uint32_t channels(Encoding e);

struct Rgb8 {
  uint8_t r, g, b;
};
struct Bgr8 {
  uint8_t b, g, r;
};
static_assert(sizeof(Rgb8) == 3 && sizeof(Bgr8) == 3);

// Whether `Pixel` is the element type of encoding `e` (uint8_t for mono8, uint16_t for
// mono16 / 16UC1, Rgb8, Bgr8, float for 32FC1, int32_t for 32SC1).
template <typename Pixel>
constexpr bool pixel_type_matches(Encoding e) {
  switch (e) {
    case Encoding::kMono8:
      return std::is_same_v<Pixel, uint8_t>;
    case Encoding::kMono16:
    case Encoding::kDepth16UC1:
      return std::is_same_v<Pixel, uint16_t>;
    case Encoding::kRgb8:
      return std::is_same_v<Pixel, Rgb8>;
    case Encoding::kBgr8:
      return std::is_same_v<Pixel, Bgr8>;
    case Encoding::kDepth32FC1:
      return std::is_same_v<Pixel, float>;
    case Encoding::kInstance32SC1:
      return std::is_same_v<Pixel, int32_t>;
  }
  return false;
}

// Checks sensor_msgs/Image-style fields: non-zero size, known encoding,
// step >= width * bytes_per_pixel, data_size == height * step. Errors are precise:
// "data length 614399 != height*step 614400", "unknown encoding 'foo'",
// "step 100 < width*bpp 1280", "zero-sized image 0x480".
Status validate_image(uint32_t width, uint32_t height, uint32_t step, std::string_view encoding,
                      size_t data_size);

// Row-major image, `step` bytes per row (>= width * bytes_per_pixel), little-endian
// pixels as on every SAGE platform.
struct Image {
  Time stamp;
  std::string frame_id;
  uint32_t width = 0;   // px
  uint32_t height = 0;  // px
  uint32_t step = 0;    // bytes per row
  Encoding encoding = Encoding::kMono8;
  std::vector<uint8_t> data;  // height * step bytes

  // A zero-filled, tightly packed image.
  static Image create(uint32_t width, uint32_t height, Encoding encoding, Time stamp = {},
                      std::string frame_id = {});

  Status validate() const;
  bool empty() const { return width == 0 || height == 0; }
  size_t pixel_count() const { return static_cast<size_t>(width) * height; }

  // Raw bytes of row y (width * bytes_per_pixel, without row padding).
  std::span<const uint8_t> row_bytes(uint32_t y) const {
    assert(y < height);
    return {data.data() + static_cast<size_t>(y) * step,
            static_cast<size_t>(width) * bytes_per_pixel(encoding)};
  }
  std::span<uint8_t> row_bytes(uint32_t y) {
    assert(y < height);
    return {data.data() + static_cast<size_t>(y) * step,
            static_cast<size_t>(width) * bytes_per_pixel(encoding)};
  }

  // Typed row y. Asserts the pixel type matches the encoding and the row is aligned for
  // Pixel (true for images from create() and for even steps of 16-bit images).
  template <typename Pixel>
  std::span<const Pixel> row(uint32_t y) const {
    assert(pixel_type_matches<Pixel>(encoding));
    const uint8_t* p = row_bytes(y).data();
    assert(reinterpret_cast<uintptr_t>(p) % alignof(Pixel) == 0);
    return {reinterpret_cast<const Pixel*>(p), width};
  }
  template <typename Pixel>
  std::span<Pixel> row(uint32_t y) {
    assert(pixel_type_matches<Pixel>(encoding));
    uint8_t* p = row_bytes(y).data();
    assert(reinterpret_cast<uintptr_t>(p) % alignof(Pixel) == 0);
    return {reinterpret_cast<Pixel*>(p), width};
  }

  // Pixel (x, y) by copy; no alignment requirement.
  template <typename Pixel>
  Pixel at(uint32_t x, uint32_t y) const {
    assert(pixel_type_matches<Pixel>(encoding));
    assert(x < width);
    Pixel v;
    std::memcpy(&v, row_bytes(y).data() + static_cast<size_t>(x) * sizeof(Pixel), sizeof(Pixel));
    return v;
  }
  template <typename Pixel>
  void set(uint32_t x, uint32_t y, const Pixel& v) {
    assert(pixel_type_matches<Pixel>(encoding));
    assert(x < width);
    std::memcpy(row_bytes(y).data() + static_cast<size_t>(x) * sizeof(Pixel), &v, sizeof(Pixel));
  }
};

}  // namespace sage::common
