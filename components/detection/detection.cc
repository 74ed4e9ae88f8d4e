#include "components/detection/detection.h"

#include <algorithm>
#include <cmath>

namespace sage::detection {

std::vector<uint32_t> encode_mask(const std::vector<uint8_t>& mask) {
  std::vector<uint32_t> rle;
  bool inside = false;  // the first run counts outside pixels
  uint32_t run = 0;
  for (uint8_t m : mask) {
    if ((m != 0) != inside) {
      rle.push_back(run);
      run = 0;
      inside = !inside;
    }
    ++run;
  }
  rle.push_back(run);
  return rle;
}

uint64_t mask_pixels(const std::vector<uint32_t>& rle) {
  uint64_t sum = 0;
  for (uint32_t r : rle) sum += r;
  return sum;
}

const std::vector<std::string>& coco_indoor_classes() {
  static const std::vector<std::string> kClasses = {
      "chair", "sofa",         "bed",       "toilet", "dining table",
      "tv",    "laptop",       "microwave", "oven",   "toaster",
      "sink",  "refrigerator", "book",      "vase",   "potted plant"};
  return kClasses;
}

common::Result<std::vector<uint8_t>> decode_mask(const std::vector<uint32_t>& rle,
                                                 uint64_t pixels) {
  const uint64_t sum = mask_pixels(rle);
  if (sum != pixels) {
    return common::Error{"mask runs sum to " + std::to_string(sum) + " pixels, box has " +
                         std::to_string(pixels)};
  }
  std::vector<uint8_t> mask;
  mask.reserve(pixels);
  for (size_t i = 0; i < rle.size(); ++i) mask.insert(mask.end(), rle[i], (i % 2) ? 1 : 0);
  return mask;
}

uint64_t mask_area(const std::vector<uint32_t>& rle) {
  uint64_t a = 0;
  for (size_t i = 1; i < rle.size(); i += 2) a += rle[i];
  return a;
}

common::Status validate(const DetectionFrame& f) {
  if (f.image_width == 0 || f.image_height == 0) return common::Error{"image size is zero"};
  for (size_t i = 0; i < f.detections.size(); ++i) {
    const auto& d = f.detections[i];
    const std::string at = "detection " + std::to_string(i) + ": ";
    if (d.label.empty()) return common::Error{at + "empty label"};
    if (!(d.confidence >= 0.0f && d.confidence <= 1.0f)) {
      return common::Error{at + "confidence " + std::to_string(d.confidence) + " outside [0, 1]"};
    }
    const auto& b = d.box;
    if (b.width == 0 || b.height == 0 || uint64_t{b.x} + b.width > f.image_width ||
        uint64_t{b.y} + b.height > f.image_height) {
      return common::Error{at + "box (" + std::to_string(b.x) + ", " + std::to_string(b.y) + ") " +
                           std::to_string(b.width) + "x" + std::to_string(b.height) +
                           " is empty or outside the " + std::to_string(f.image_width) + "x" +
                           std::to_string(f.image_height) + " image"};
    }
    const uint64_t sum = mask_pixels(d.mask_rle);
    if (sum != b.area()) {
      return common::Error{at + "mask runs sum to " + std::to_string(sum) + ", box area is " +
                           std::to_string(b.area())};
    }
  }
  return common::ok_status();
}

bool in_class_set(const DetectionFilterConfig& c, std::string_view label) {
  return std::find(c.classes.begin(), c.classes.end(), label) != c.classes.end();
}

std::vector<Detection> apply_filters(const DetectionFrame& f, const DetectionFilterConfig& c) {
  std::vector<Detection> out;
  const double pixels = static_cast<double>(f.image_width) * f.image_height;
  for (const auto& d : f.detections) {
    if (!in_class_set(c, d.label)) continue;
    if (static_cast<double>(d.confidence) < c.min_confidence) continue;
    if (pixels <= 0 || static_cast<double>(mask_area(d.mask_rle)) < c.min_mask_fraction * pixels)
      continue;
    out.push_back(d);
  }
  return out;
}

}  // namespace sage::detection
