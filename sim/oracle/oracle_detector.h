// The simulation ORACLE detector. THIS IS SIMULATED PERCEPTION: it does not look at the
// RGB pixels. From the simulator's instance-id image and ground-truth labels it gives the
// detections a closed-set instance detector (Mask R-CNN trained on COCO, as FTU ran on its
// real robot) would give, so that FTU's planner can be flown against the same simulator as
// the other planners. A real model serves the same detection::Detector interface.
//
// Model (docs/ftu.md, "The detector"):
// - Closed set: `classes` are query words of the category table (COCO's indoor classes with
//   COCO's "couch" named "sofa"); an object is of class c when its category is one of
//   relevant_categories(c). Objects of no class are never reported.
// - Mask: the object's visible pixels (instance id == object id); box: their bounding box.
// - Confidence of a visible object (a detector is less sure of what is small, far or cut
//   by the image border):
//     size    s = clamp(area_fraction / full_area_fraction, 0, 1)
//     c = max_confidence * (small_factor + (1 - small_factor) s)
//           * (1 at distance <= near_m, linearly down to far_factor at far_m and beyond)
//           * (truncated_factor if the box touches the image border)
//           + noise_sigma * N(0, 1),   clamped to [0, 1]
//   distance: camera centre to the object's box (no distance factor without a camera
//   position).
// - Misses: each (frame, object) is dropped with miss_probability.
// Noise and misses are seeded by hash(seed, frame stamp, instance id): the same frame gives
// the same detections (lockstep missions repeat); every planner sees the same detector.
// FTU's filters (confidence >= 0.75, mask >= 2 % of the image) are the consumer's
// (detection::apply_filters), not the detector's.
#pragma once

#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "components/common/config_fwd.h"
#include "components/common/result.h"
#include "components/detection/detection.h"
#include "sim/oracle/oracle_encoder.h"
#include "sim/scene/categories.h"

namespace sage::sim::oracle {

struct OracleDetectorConfig {
  // The closed set (detection::coco_indoor_classes()).
  std::vector<std::string> classes = detection::coco_indoor_classes();
  double max_confidence = 0.98;      // a large, near, whole object
  double full_area_fraction = 0.05;  // mask / image at which the size factor reaches 1
  double small_factor = 0.6;         // the size factor of a vanishing mask
  double near_m = 2.5;               // m, no distance penalty up to here
  double far_m = 8.0;                // m, far_factor from here on
  double far_factor = 0.7;
  double truncated_factor = 0.85;  // the box touches the image border
  double noise_sigma = 0.03;       // confidence noise, per (frame, object)
  double miss_probability = 0.05;  // per (frame, object)
  uint64_t seed = 0;
  std::string model_id = "oracle-detector-v1";
};
void declare_config(OracleDetectorConfig& c, common::ConfigDeclarer& d);

class OracleDetector final : public detection::Detector {
 public:
  // Errors: invalid config, a class the category table does not resolve to a category.
  static common::Result<std::unique_ptr<OracleDetector>> create(const OracleDetectorConfig& config,
                                                                const CategoryTable& table);

  // Replaces the ground truth (as OracleEncoder::set_ground_truth). Errors (the previous
  // ground truth is kept): id <= 0, duplicate id, non-finite box, negative size.
  common::Status set_ground_truth(std::vector<OracleObject> objects);
  size_t object_count() const { return objects_.size(); }

  const std::string& model_id() const override { return config_.model_id; }
  std::string_view backend() const override { return "oracle"; }
  const std::vector<std::string>& classes() const override { return config_.classes; }
  bool needs_simulated_perception() const override { return true; }
  // Needs sim->instance: 32SC1, same size as `rgb` (content unused). The stamp keys the
  // noise: rgb.stamp. Errors for missing or mismatched side information.
  common::Result<detection::DetectionFrame> detect(const common::Image& rgb,
                                                   const common::SimulatedPerception* sim) override;

  // The class an object category belongs to ("" = none), for tests.
  std::string class_of(const std::string& category) const;
  // The confidence model without noise (tests, docs).
  double confidence(double area_fraction, std::optional<double> distance_m, bool truncated) const;

 private:
  OracleDetector() = default;
  OracleDetectorConfig config_;
  std::unordered_map<std::string, std::string> class_of_category_;
  struct Object {
    std::string label;  // "" = not of the closed set
    Eigen::Vector3d min_m, max_m;
  };
  std::unordered_map<int32_t, Object> objects_;
};

}  // namespace sage::sim::oracle
