#include "sim/oracle/oracle_detector.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <set>

#include "components/common/config.h"
#include "sim/oracle/oracle_random.h"

namespace sage::sim::oracle {

using common::Error;
using common::Result;
using common::Status;

void declare_config(OracleDetectorConfig& c, common::ConfigDeclarer& d) {
  d.name("OracleDetectorConfig");
  d.field("classes", c.classes).non_empty();
  d.field("max_confidence", c.max_confidence).in_range(0.0, 1.0);
  d.field("full_area_fraction", c.full_area_fraction).in_range(1e-6, 1.0);
  d.field("small_factor", c.small_factor).in_range(0.0, 1.0);
  d.field("near_m", c.near_m, "m").in_range(0.0, 100.0);
  d.field("far_m", c.far_m, "m").in_range(0.0, 100.0);
  d.field("far_factor", c.far_factor).in_range(0.0, 1.0);
  d.field("truncated_factor", c.truncated_factor).in_range(0.0, 1.0);
  d.field("noise_sigma", c.noise_sigma).in_range(0.0, 1.0);
  d.field("miss_probability", c.miss_probability).in_range(0.0, 1.0);
  d.field("seed", c.seed);
  d.field("model_id", c.model_id).non_empty();
  d.check(c.near_m < c.far_m, "near_m must be < far_m");
}

Result<std::unique_ptr<OracleDetector>> OracleDetector::create(const OracleDetectorConfig& config,
                                                               const CategoryTable& table) {
  if (Status s = common::validate(config); !s.ok()) return s.error();
  std::unique_ptr<OracleDetector> d(new OracleDetector());
  d->config_ = config;
  std::set<std::string> seen;
  for (const auto& c : config.classes) {
    if (!seen.insert(c).second) return Error{"detector class '" + c + "' is listed twice"};
    const auto cats = table.relevant_categories(c);
    if (cats.empty()) {
      return Error{"detector class '" + c + "' names no category of the category table"};
    }
    for (const auto& cat : cats) {
      auto [it, inserted] = d->class_of_category_.emplace(cat, c);
      if (!inserted) {
        return Error{"detector classes '" + it->second + "' and '" + c + "' share category " + cat};
      }
    }
  }
  return d;
}

std::string OracleDetector::class_of(const std::string& category) const {
  auto it = class_of_category_.find(category);
  return it == class_of_category_.end() ? std::string() : it->second;
}

Status OracleDetector::set_ground_truth(std::vector<OracleObject> objects) {
  std::unordered_map<int32_t, Object> next;
  for (const OracleObject& o : objects) {
    const std::string what = "ground truth object " + std::to_string(o.instance_id);
    if (o.instance_id <= 0) return Error{what + ": instance id must be > 0"};
    if (!o.box_center_m.allFinite() || !o.box_size_m.allFinite()) {
      return Error{what + ": non-finite box"};
    }
    if ((o.box_size_m.array() < 0.0).any()) return Error{what + ": negative box size"};
    Object obj{class_of(o.category), o.box_center_m - 0.5 * o.box_size_m,
               o.box_center_m + 0.5 * o.box_size_m};
    if (!next.emplace(o.instance_id, std::move(obj)).second) {
      return Error{what + ": duplicate instance id"};
    }
  }
  objects_ = std::move(next);
  return common::ok_status();
}

double OracleDetector::confidence(double area_fraction, std::optional<double> distance_m,
                                  bool truncated) const {
  const auto& c = config_;
  const double s = std::clamp(area_fraction / c.full_area_fraction, 0.0, 1.0);
  double conf = c.max_confidence * (c.small_factor + (1.0 - c.small_factor) * s);
  if (distance_m) {
    const double t = std::clamp((*distance_m - c.near_m) / (c.far_m - c.near_m), 0.0, 1.0);
    conf *= 1.0 - t * (1.0 - c.far_factor);
  }
  if (truncated) conf *= c.truncated_factor;
  return conf;
}

Result<detection::DetectionFrame> OracleDetector::detect(const common::Image& rgb,
                                                         const common::SimulatedPerception* sim) {
  if (rgb.encoding != common::Encoding::kRgb8 && rgb.encoding != common::Encoding::kBgr8) {
    return Error{"oracle detector: colour image must be rgb8 or bgr8"};
  }
  if (sim == nullptr || sim->instance == nullptr) {
    return Error{"oracle detector: needs the simulator's instance image (SIMULATED perception)"};
  }
  const common::Image& inst = *sim->instance;
  if (inst.encoding != common::Encoding::kInstance32SC1 || inst.width != rgb.width ||
      inst.height != rgb.height) {
    return Error{"oracle detector: instance image must be 32SC1 and the colour image's size"};
  }
  if (sim->camera_position_m && !sim->camera_position_m->allFinite()) {
    return Error{"oracle detector: non-finite camera position"};
  }
  // Visible pixels and box per instance of the closed set (ordered: a repeatable output).
  struct Seen {
    uint32_t x0 = UINT32_MAX, y0 = UINT32_MAX, x1 = 0, y1 = 0;
    uint64_t pixels = 0;
  };
  std::map<int32_t, Seen> seen;
  for (uint32_t y = 0; y < inst.height; ++y) {
    const auto row = inst.row_bytes(y);
    for (uint32_t x = 0; x < inst.width; ++x) {
      int32_t id;
      std::memcpy(&id, row.data() + 4 * static_cast<size_t>(x), 4);
      if (id <= 0) continue;
      auto it = objects_.find(id);
      if (it == objects_.end() || it->second.label.empty()) continue;
      Seen& s = seen[id];
      s.x0 = std::min(s.x0, x);
      s.y0 = std::min(s.y0, y);
      s.x1 = std::max(s.x1, x);
      s.y1 = std::max(s.y1, y);
      ++s.pixels;
    }
  }
  detection::DetectionFrame out;
  out.stamp = rgb.stamp;
  out.frame_id = rgb.frame_id;
  out.image_width = rgb.width;
  out.image_height = rgb.height;
  out.detector_id = config_.model_id;
  const double image_pixels = static_cast<double>(rgb.width) * rgb.height;
  const uint64_t frame_key = hash_u64(hash_u64(hash_bytes(0, config_.model_id), config_.seed),
                                      static_cast<uint64_t>(rgb.stamp.nanoseconds()));
  for (const auto& [id, s] : seen) {
    const Object& obj = objects_.at(id);
    const uint64_t key = hash_u64(frame_key, static_cast<uint64_t>(id));
    if (unit_interval(mix64(key ^ 0x4D155ull)) < config_.miss_probability) continue;
    std::optional<double> distance;
    if (sim->camera_position_m)
      distance = box_distance(obj.min_m, obj.max_m, *sim->camera_position_m);
    const bool truncated =
        s.x0 == 0 || s.y0 == 0 || s.x1 + 1 == rgb.width || s.y1 + 1 == rgb.height;
    Rng rng(key);
    const double conf =
        std::clamp(confidence(static_cast<double>(s.pixels) / image_pixels, distance, truncated) +
                       config_.noise_sigma * rng.gaussian(),
                   0.0, 1.0);
    detection::Detection d;
    d.label = obj.label;
    d.confidence = static_cast<float>(conf);
    d.box = {s.x0, s.y0, s.x1 - s.x0 + 1, s.y1 - s.y0 + 1};
    std::vector<uint8_t> mask(d.box.area(), 0);
    for (uint32_t y = 0; y < d.box.height; ++y) {
      const auto row = inst.row_bytes(d.box.y + y);
      for (uint32_t x = 0; x < d.box.width; ++x) {
        int32_t v;
        std::memcpy(&v, row.data() + 4 * static_cast<size_t>(d.box.x + x), 4);
        mask[static_cast<size_t>(y) * d.box.width + x] = v == id ? 1 : 0;
      }
    }
    d.mask_rle = detection::encode_mask(mask);
    out.detections.push_back(std::move(d));
  }
  return out;
}

}  // namespace sage::sim::oracle
