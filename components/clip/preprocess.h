// CLIP image preprocessing (core, no torch): an rgb8 / bgr8 frame -> the float CHW input
// [3, R, R] of a CLIP image tower.
//
// Algorithm (mirrored by tools/clip/preprocess_ref.py, which the tests compare against):
// the crop rectangle (clip::grid_crop, or any rectangle inside the frame) is resampled to
// R x R by separable antialiased bicubic filtering, PIL's "resize with box" (= torchvision
// Resize with antialias on tensors for a full-frame crop):
//   scale = crop.width / R, s = max(scale, 1), support = 2 s;
//   output column i has centre c = crop.x + (i + 0.5) * scale and taps
//   j in [max(0, floor(c - support + 0.5)), min(W, floor(c + support + 0.5))),
//   weight cubic((j + 0.5 - c) / s) (Keys, a = -0.5), normalised to sum 1;
//   rows likewise. Taps are clipped to the frame, not to the crop (as CLIP's own
//   resize-then-centre-crop, the border outputs see the pixels just outside the crop).
// Horizontal pass first (only the rows the vertical taps need), float throughout (no
// uint8 rounding between passes, unlike PIL on 8-bit images), then v / 255 normalised
// with CLIP's mean / std. Output channel order is RGB for both encodings.
// The filter tables are cached for the last geometry (frames of one camera reuse them).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "components/clip/encoder.h"
#include "components/common/image.h"
#include "components/common/result.h"

namespace sage::clip {

inline constexpr float kClipMean[3] = {0.48145466f, 0.4578275f, 0.40821073f};
inline constexpr float kClipStd[3] = {0.26862954f, 0.26130258f, 0.27577711f};

// Separable filter of one axis: output i takes in[first[i] + k] * weight[i * taps + k]
// for k < count[i] (weights of unused taps are 0).
struct ResampleTable {
  uint32_t in_size = 0, out_size = 0, taps = 0;
  std::vector<int32_t> first;
  std::vector<int32_t> count;
  std::vector<float> weight;  // out_size * taps
};

// The table resampling [start, start + length) of an axis of in_size pixels to out_size.
// Errors for non-finite or empty ranges, or ranges outside [0, in_size] (by > 1e-3 px).
common::Result<ResampleTable> make_resample_table(uint32_t in_size, float start, float length,
                                                  uint32_t out_size);

class ImagePreprocessor {
 public:
  // `resolution` = R (px), 1..4096.
  static common::Result<ImagePreprocessor> create(uint32_t resolution);

  uint32_t resolution() const { return resolution_; }
  size_t output_size() const { return 3 * static_cast<size_t>(resolution_) * resolution_; }

  // `out` must hold output_size() floats: CHW, RGB, CLIP-normalised. Errors: encoding not
  // rgb8/bgr8, an invalid image, a crop outside the frame, a wrong output size.
  common::Status run(const common::Image& frame, const CropRect& crop, std::span<float> out);
  // The same with the crop of grid_crop(frame.width, frame.height, mode); returns it.
  common::Result<CropRect> run(const common::Image& frame, CropMode mode, std::span<float> out);

 private:
  explicit ImagePreprocessor(uint32_t resolution) : resolution_(resolution) {}
  common::Status prepare(uint32_t width, uint32_t height, const CropRect& crop);

  uint32_t resolution_ = 0;
  // Cache key of the tables.
  uint32_t width_ = 0, height_ = 0;
  CropRect crop_{};
  ResampleTable tx_, ty_;
  int32_t row_begin_ = 0, row_end_ = 0;  // frame rows the vertical taps read
  std::vector<float> tmp_;               // (row_end - row_begin) x R x 3, horizontal pass
  std::vector<float> acc_;               // R x 3, one output row of the vertical pass
};

}  // namespace sage::clip
