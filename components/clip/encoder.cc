#include "components/clip/encoder.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace sage::clip {

std::optional<CropMode> parse_crop_mode(std::string_view s) {
  if (s == "center") return CropMode::kCenter;
  if (s == "squash") return CropMode::kSquash;
  return std::nullopt;
}

std::string_view to_string(CropMode m) { return m == CropMode::kCenter ? "center" : "squash"; }

CropRect grid_crop(uint32_t width, uint32_t height, CropMode mode) {
  const auto w = static_cast<float>(width);
  const auto h = static_cast<float>(height);
  if (mode == CropMode::kSquash) return {0.0f, 0.0f, w, h};
  const float side = std::min(w, h);
  // Integer offsets, as torchvision's CenterCrop rounds them.
  const float x = std::round((w - side) / 2.0f);
  const float y = std::round((h - side) / 2.0f);
  return {x, y, side, side};
}

common::Status PatchEmbeddings::validate() const {
  using common::Error;
  if (rows == 0 || cols == 0 || dim == 0) {
    return Error{"empty grid " + std::to_string(rows) + "x" + std::to_string(cols) + "x" +
                 std::to_string(dim)};
  }
  const size_t want = static_cast<size_t>(rows) * cols * dim;
  if (patches.size() != want) {
    return Error{"patches has " + std::to_string(patches.size()) + " values, rows*cols*dim = " +
                 std::to_string(want)};
  }
  if (global.size() != dim) {
    return Error{"global embedding has " + std::to_string(global.size()) + " values, dim = " +
                 std::to_string(dim)};
  }
  if (!(crop.width > 0.0f && crop.height > 0.0f) || !std::isfinite(crop.x) ||
      !std::isfinite(crop.y) || !std::isfinite(crop.width) || !std::isfinite(crop.height)) {
    return Error{"invalid crop rectangle"};
  }
  auto unit = [&](std::span<const float> v, const std::string& what) -> common::Status {
    double n2 = 0;
    for (float x : v) {
      if (!std::isfinite(x)) return Error{what + " has a non-finite value"};
      n2 += static_cast<double>(x) * static_cast<double>(x);
    }
    if (std::abs(std::sqrt(n2) - 1.0) > 1e-3) {
      return Error{what + " is not L2-normalised (norm " + std::to_string(std::sqrt(n2)) + ")"};
    }
    return common::ok_status();
  };
  if (auto s = unit(global, "global embedding"); !s.ok()) return s;
  for (uint32_t r = 0; r < rows; ++r) {
    for (uint32_t c = 0; c < cols; ++c) {
      if (auto s = unit(patch(r, c),
                        "patch (" + std::to_string(r) + ", " + std::to_string(c) + ")");
          !s.ok()) {
        return s;
      }
    }
  }
  return common::ok_status();
}

bool l2_normalize(std::span<float> v) {
  double n2 = 0;
  for (float x : v) n2 += static_cast<double>(x) * static_cast<double>(x);
  const double n = std::sqrt(n2);
  if (!(n > 0.0) || !std::isfinite(n)) return false;
  const auto inv = static_cast<float>(1.0 / n);
  for (float& x : v) x *= inv;
  return true;
}

float dot(std::span<const float> a, std::span<const float> b) {
  double s = 0;
  const size_t n = std::min(a.size(), b.size());
  for (size_t i = 0; i < n; ++i) s += static_cast<double>(a[i]) * static_cast<double>(b[i]);
  return static_cast<float>(s);
}

}  // namespace sage::clip
