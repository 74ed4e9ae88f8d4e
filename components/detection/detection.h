// Closed-set instance detections of one colour frame (core, no DDS): what a Mask R-CNN-like
// detector gives and what FTU's object-centric planner consumes (docs/ftu.md).
//
//   detection::DetectionFrame f = detector->detect(rgb, &sim).value();
//   f.detections = detection::apply_filters(f, filters);   // FTU: conf >= 0.75, mask >= 2 %
//   for (const auto& d : f.detections) { auto mask = detection::decode_mask(d.box, d.mask_rle); }
//
// A mask covers its box, row-major, as run lengths: alternating runs of outside (0) and
// inside (1) pixels, starting with an outside run (0 when the first pixel is inside), that
// sum to box.width * box.height. The wire layout (sage_msgs::msg::Detections) is the same.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "components/common/config_fwd.h"
#include "components/common/image.h"
#include "components/common/result.h"
#include "components/common/simulated_perception.h"
#include "components/common/time.h"

namespace sage::detection {

struct Box2d {
  uint32_t x = 0, y = 0;           // px, top-left corner in the image
  uint32_t width = 0, height = 0;  // px
  uint64_t area() const { return static_cast<uint64_t>(width) * height; }
};

struct Detection {
  std::string label;               // class name of the detector's closed set, e.g. "chair"
  float confidence = 0;            // [0, 1]
  Box2d box;                       // px
  std::vector<uint32_t> mask_rle;  // the instance mask over `box` (header comment)
};

struct DetectionFrame {
  common::Time stamp;        // of the SOURCE colour frame
  std::string frame_id;      // its camera optical frame
  uint32_t image_width = 0;  // px, of the source frame
  uint32_t image_height = 0;
  std::string detector_id;  // e.g. "oracle-detector-v1", "maskrcnn_R50_coco"
  std::vector<Detection> detections;
};

// Run-length codec of a box mask (`mask` row-major, box.width * box.height bytes, 0 / != 0).
std::vector<uint32_t> encode_mask(const std::vector<uint8_t>& mask);
// Errors: runs that do not sum to `pixels`.
common::Result<std::vector<uint8_t>> decode_mask(const std::vector<uint32_t>& rle, uint64_t pixels);
// Inside pixels of a mask (the odd runs); all pixels the runs cover.
uint64_t mask_area(const std::vector<uint32_t>& rle);
uint64_t mask_pixels(const std::vector<uint32_t>& rle);

// The closed class set of the project's detector (the simulation oracle's and ftu's
// default, one list): COCO's indoor classes that the category table knows (COCO's "clock"
// is not in it), with COCO's "couch" named "sofa" as users query it.
const std::vector<std::string>& coco_indoor_classes();

// Errors for a frame no consumer can use: zero image size, a box outside the image or
// empty, a confidence outside [0, 1] or NaN, an empty label, runs that do not sum to the
// box area.
common::Status validate(const DetectionFrame& f);

// FTU's detection filters (semanticeight-ros: confidence >= 0.75, mask >= 2 % of the image)
// and the closed class set.
struct DetectionFilterConfig {
  std::vector<std::string> classes = {"chair"};  // the closed set; others are dropped
  double min_confidence = 0.75;                  // [0, 1]
  double min_mask_fraction = 0.02;               // mask pixels / image pixels
};
void declare_config(DetectionFilterConfig& c, common::ConfigDeclarer& d);
// The detections of `f` that pass.
std::vector<Detection> apply_filters(const DetectionFrame& f, const DetectionFilterConfig& c);
bool in_class_set(const DetectionFilterConfig& c, std::string_view label);

// A detector backend. The simulation oracle (sim/oracle/oracle_detector.h, SIMULATED
// perception) and a real model serve the same interface.
class Detector {
 public:
  virtual ~Detector() = default;
  virtual const std::string& model_id() const = 0;
  virtual std::string_view backend() const = 0;  // "oracle", ...
  // The classes the model can report at all (a query outside them is refused).
  virtual const std::vector<std::string>& classes() const = 0;
  virtual bool needs_simulated_perception() const { return false; }
  // `rgb` is rgb8 or bgr8. Errors (wrong encoding, missing side information) are returned,
  // never thrown. Stamp and frame id of the result are the caller's to set.
  virtual common::Result<DetectionFrame> detect(const common::Image& rgb,
                                                const common::SimulatedPerception* sim) = 0;
};

}  // namespace sage::detection
