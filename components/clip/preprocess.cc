#include "components/clip/preprocess.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace sage::clip {

using common::Error;
using common::Result;
using common::Status;

namespace {

constexpr double kCubicA = -0.5;

double cubic(double x) {
  x = std::abs(x);
  if (x < 1.0) return ((kCubicA + 2.0) * x - (kCubicA + 3.0)) * x * x + 1.0;
  if (x < 2.0) return (((x - 5.0) * x + 8.0) * x - 4.0) * kCubicA;
  return 0.0;
}

std::string fmt(float v) { return std::to_string(v); }

}  // namespace

Result<ResampleTable> make_resample_table(uint32_t in_size, float start, float length,
                                          uint32_t out_size) {
  if (in_size == 0 || out_size == 0) return Error{"resample: zero size"};
  if (!std::isfinite(start) || !std::isfinite(length) || !(length > 0.0f)) {
    return Error{"resample: invalid range start " + fmt(start) + " length " + fmt(length)};
  }
  constexpr double kSlack = 1e-3;  // px
  const double in = static_cast<double>(in_size);
  if (static_cast<double>(start) < -kSlack ||
      static_cast<double>(start) + static_cast<double>(length) > in + kSlack) {
    return Error{"resample: range [" + fmt(start) + ", " + fmt(start + length) + ") outside [0, " +
                 std::to_string(in_size) + ")"};
  }
  const double scale = static_cast<double>(length) / out_size;
  const double s = std::max(scale, 1.0);
  const double support = 2.0 * s;
  ResampleTable t;
  t.in_size = in_size;
  t.out_size = out_size;
  t.taps = static_cast<uint32_t>(std::ceil(support)) * 2 + 1;
  t.first.resize(out_size);
  t.count.resize(out_size);
  t.weight.assign(static_cast<size_t>(out_size) * t.taps, 0.0f);
  std::vector<double> w(t.taps);
  for (uint32_t i = 0; i < out_size; ++i) {
    const double c = static_cast<double>(start) + (i + 0.5) * scale;
    const auto lo = static_cast<int64_t>(std::max(0.0, std::floor(c - support + 0.5)));
    const auto hi = static_cast<int64_t>(std::min(in, std::floor(c + support + 0.5)));
    const int64_t n = hi - lo;
    if (n <= 0 || n > static_cast<int64_t>(t.taps)) {
      return Error{"resample: output " + std::to_string(i) + " has " + std::to_string(n) + " taps"};
    }
    double total = 0.0;
    for (int64_t k = 0; k < n; ++k) {
      w[static_cast<size_t>(k)] = cubic((static_cast<double>(lo + k) + 0.5 - c) / s);
      total += w[static_cast<size_t>(k)];
    }
    if (!(total > 0.0)) return Error{"resample: output " + std::to_string(i) + " has no weight"};
    t.first[i] = static_cast<int32_t>(lo);
    t.count[i] = static_cast<int32_t>(n);
    for (int64_t k = 0; k < n; ++k) {
      t.weight[static_cast<size_t>(i) * t.taps + static_cast<size_t>(k)] =
          static_cast<float>(w[static_cast<size_t>(k)] / total);
    }
  }
  return t;
}

Result<ImagePreprocessor> ImagePreprocessor::create(uint32_t resolution) {
  if (resolution < 1 || resolution > 4096) {
    return Error{"preprocess: resolution must be 1..4096, got " + std::to_string(resolution)};
  }
  return ImagePreprocessor(resolution);
}

Status ImagePreprocessor::prepare(uint32_t width, uint32_t height, const CropRect& crop) {
  if (width == width_ && height == height_ && crop.x == crop_.x && crop.y == crop_.y &&
      crop.width == crop_.width && crop.height == crop_.height && !tx_.first.empty()) {
    return common::ok_status();
  }
  auto tx = make_resample_table(width, crop.x, crop.width, resolution_);
  if (!tx.ok()) return Error{"preprocess: crop x: " + tx.error().message};
  auto ty = make_resample_table(height, crop.y, crop.height, resolution_);
  if (!ty.ok()) return Error{"preprocess: crop y: " + ty.error().message};
  tx_ = std::move(tx).value();
  ty_ = std::move(ty).value();
  row_begin_ = ty_.first.front();
  row_end_ = ty_.first.back() + ty_.count.back();
  for (uint32_t o = 0; o < resolution_; ++o) {
    row_begin_ = std::min(row_begin_, ty_.first[o]);
    row_end_ = std::max(row_end_, ty_.first[o] + ty_.count[o]);
  }
  tmp_.assign(static_cast<size_t>(row_end_ - row_begin_) * resolution_ * 3, 0.0f);
  width_ = width;
  height_ = height;
  crop_ = crop;
  return common::ok_status();
}

Status ImagePreprocessor::run(const common::Image& frame, const CropRect& crop,
                              std::span<float> out) {
  if (frame.encoding != common::Encoding::kRgb8 && frame.encoding != common::Encoding::kBgr8) {
    return Error{"preprocess: encoding must be rgb8 or bgr8, got " +
                 std::string(common::to_string(frame.encoding))};
  }
  if (auto s = frame.validate(); !s.ok()) return Error{"preprocess: " + s.error().message};
  if (out.size() != output_size()) {
    return Error{"preprocess: output has " + std::to_string(out.size()) + " floats, need " +
                 std::to_string(output_size())};
  }
  if (auto s = prepare(frame.width, frame.height, crop); !s.ok()) return s;

  const uint32_t R = resolution_;
  const bool bgr = frame.encoding == common::Encoding::kBgr8;
  // Horizontal pass: rows [row_begin_, row_end_) -> tmp_ (row, R, 3), RGB order.
  for (int32_t y = row_begin_; y < row_end_; ++y) {
    const uint8_t* src = frame.row_bytes(static_cast<uint32_t>(y)).data();
    float* dst = tmp_.data() + static_cast<size_t>(y - row_begin_) * R * 3;
    for (uint32_t i = 0; i < R; ++i) {
      const float* w = tx_.weight.data() + static_cast<size_t>(i) * tx_.taps;
      const uint8_t* p = src + static_cast<size_t>(tx_.first[i]) * 3;
      float a0 = 0.0f, a1 = 0.0f, a2 = 0.0f;
      for (int32_t k = 0; k < tx_.count[i]; ++k, p += 3) {
        a0 += w[k] * static_cast<float>(p[0]);
        a1 += w[k] * static_cast<float>(p[1]);
        a2 += w[k] * static_cast<float>(p[2]);
      }
      dst[3 * i + 0] = bgr ? a2 : a0;
      dst[3 * i + 1] = a1;
      dst[3 * i + 2] = bgr ? a0 : a2;
    }
  }
  // Vertical pass + normalisation -> CHW.
  std::vector<float>& acc = acc_;
  acc.resize(static_cast<size_t>(R) * 3);
  float scale[3], offset[3];
  for (int c = 0; c < 3; ++c) {
    scale[c] = 1.0f / (255.0f * kClipStd[c]);
    offset[c] = -kClipMean[c] / kClipStd[c];
  }
  const size_t plane = static_cast<size_t>(R) * R;
  for (uint32_t o = 0; o < R; ++o) {
    std::fill(acc.begin(), acc.end(), 0.0f);
    const float* w = ty_.weight.data() + static_cast<size_t>(o) * ty_.taps;
    for (int32_t k = 0; k < ty_.count[o]; ++k) {
      const float* row = tmp_.data() + static_cast<size_t>(ty_.first[o] + k - row_begin_) * R * 3;
      const float wk = w[k];
      for (size_t j = 0; j < acc.size(); ++j) acc[j] += wk * row[j];
    }
    for (int c = 0; c < 3; ++c) {
      float* dst = out.data() + static_cast<size_t>(c) * plane + static_cast<size_t>(o) * R;
      for (uint32_t i = 0; i < R; ++i)
        dst[i] = acc[3 * i + static_cast<uint32_t>(c)] * scale[c] + offset[c];
    }
  }
  return common::ok_status();
}

Result<CropRect> ImagePreprocessor::run(const common::Image& frame, CropMode mode,
                                        std::span<float> out) {
  const CropRect crop = grid_crop(frame.width, frame.height, mode);
  if (auto s = run(frame, crop, out); !s.ok()) return s.error();
  return crop;
}

}  // namespace sage::clip
