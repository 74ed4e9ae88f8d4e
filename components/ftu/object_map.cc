#include "components/ftu/object_map.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <unordered_set>

#include "components/common/config.h"

namespace sage::ftu {

namespace {
// A 3-D cell key (21 bits per axis, offset so that negative cells work).
int64_t pack(int64_t x, int64_t y, int64_t z) {
  constexpr int64_t kOff = 1 << 20, kMask = (1 << 21) - 1;
  return ((x + kOff) & kMask) << 42 | ((y + kOff) & kMask) << 21 | ((z + kOff) & kMask);
}
}  // namespace

void declare_config(ObjectMapConfig& c, common::ConfigDeclarer& d) {
  d.name("FtuObjectMapConfig");
  d.field("iou_threshold", c.iou_threshold).in_range(0.0, 1.0);
  d.field("finished_fraction", c.finished_fraction).in_range(0.0, 1.0);
  d.field("object_distance_m", c.object_distance_m, "m").in_range(0.0, 100.0);
  d.field("background_block_m", c.background_block_m, "m").in_range(0.05, 10.0);
  d.field("pixel_stride", c.pixel_stride, "px").in_range(1, 64);
  d.field("min_object_samples", c.min_object_samples).in_range(1u, 100000u);
  d.field("max_stalled_visits", c.max_stalled_visits).in_range(1, 1000);
  d.field("min_visit_progress", c.min_visit_progress).in_range(0.0, 1.0);
}

common::Result<ObjectMap> ObjectMap::create(const ObjectMapConfig& config) {
  if (auto s = common::validate(config); !s.ok()) return s.error();
  return ObjectMap(config);
}

int64_t ObjectMap::block_key(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d c = p / config_.background_block_m;
  return pack(static_cast<int64_t>(std::floor(c.x())), static_cast<int64_t>(std::floor(c.y())),
              static_cast<int64_t>(std::floor(c.z())));
}

void ObjectMap::refresh(ObjectInstance& o, const mapping::VoxelMap& map) const {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  size_t close = 0;
  for (const auto& [index, d] : o.d_min) {
    const Eigen::Vector3d c = map.center_of(map.voxel_of_index(index));
    sum += c;
    lo = lo.cwiseMin(c);
    hi = hi.cwiseMax(c);
    if (static_cast<double>(d) <= config_.object_distance_m) ++close;
  }
  const double n = static_cast<double>(o.d_min.size());
  if (n == 0) return;
  const double half = 0.5 * map.resolution_m();
  o.centroid_m = sum / n;
  o.box_min_m = lo.array() - half;
  o.box_max_m = hi.array() + half;
  o.observed_fraction = static_cast<double>(close) / n;
  o.finished = o.observed_fraction > config_.finished_fraction;
}

common::Result<IntegrateReport> ObjectMap::integrate(const semantics::DepthFrame& frame,
                                                     const detection::DetectionFrame& dets,
                                                     const mapping::VoxelMap& map) {
  if (auto s = frame.validate(); !s.ok()) return s.error();
  if (dets.image_width != static_cast<uint32_t>(frame.color_K.width) ||
      dets.image_height != static_cast<uint32_t>(frame.color_K.height)) {
    return common::Error{"detections of a " + std::to_string(dets.image_width) + "x" +
                         std::to_string(dets.image_height) + " image for a " +
                         std::to_string(frame.color_K.width) + "x" +
                         std::to_string(frame.color_K.height) + " colour camera"};
  }
  if (map_ != nullptr && map_->dims() != map.dims()) {
    return common::Error{"the object map was built on a map of other dimensions"};
  }
  map_ = &map;
  // Masks, decoded once.
  std::vector<std::vector<uint8_t>> masks;
  for (const auto& d : dets.detections) {
    auto m = detection::decode_mask(d.mask_rle, d.box.area());
    if (!m.ok()) return common::Error{"detection '" + d.label + "': " + m.error().message};
    masks.push_back(std::move(*m));
  }
  // 1. Depth samples: voxel, distance, and the detections whose mask they fall in.
  struct Sample {
    size_t voxel;
    float distance;
    int detection;  // -1: none (the first detection whose mask holds the colour pixel)
  };
  std::vector<Sample> samples;
  const Eigen::Vector3d origin = frame.origin_world();  // d_min: from the depth camera
  for (uint32_t v = 0; v < frame.depth.height; v += config_.pixel_stride) {
    for (uint32_t u = 0; u < frame.depth.width; u += config_.pixel_stride) {
      const auto z = frame.depth_at(u, v);
      if (!z) continue;
      const Eigen::Vector3d p_depth = frame.point_depth(u, v, *z);
      const Eigen::Vector3d p = frame.T_world_depth * p_depth;
      const Eigen::Vector3i vox = map.voxel_of(p);
      if (!map.is_in_box(vox)) continue;
      int det = -1;
      if (!dets.detections.empty()) {
        if (auto uv = frame.color_K.project(frame.T_color_depth * p_depth)) {
          const auto cu = static_cast<int64_t>(std::lround(uv->x()));
          const auto cv = static_cast<int64_t>(std::lround(uv->y()));
          for (size_t k = 0; k < dets.detections.size() && det < 0; ++k) {
            const auto& b = dets.detections[k].box;
            if (cu < b.x || cv < b.y || cu >= int64_t{b.x} + b.width ||
                cv >= int64_t{b.y} + b.height) {
              continue;
            }
            if (masks[k][static_cast<size_t>(cv - b.y) * b.width + (cu - b.x)]) {
              det = static_cast<int>(k);
            }
          }
        }
      }
      samples.push_back({map.linear_index(vox), static_cast<float>((p - origin).norm()), det});
    }
  }
  IntegrateReport report;
  report.samples = samples.size();
  // 2. Sample sets of detections and of existing objects (their rendering in this frame).
  std::vector<std::vector<uint32_t>> det_samples(dets.detections.size());
  std::unordered_map<uint32_t, std::vector<uint32_t>> obj_samples;
  for (uint32_t i = 0; i < samples.size(); ++i) {
    if (samples[i].detection >= 0) det_samples[samples[i].detection].push_back(i);
    if (auto it = owner_.find(samples[i].voxel); it != owner_.end()) {
      obj_samples[it->second].push_back(i);
    }
  }
  // 3. + 4. Association and growth.
  std::vector<bool> touched(objects_.size(), false);
  for (size_t k = 0; k < dets.detections.size(); ++k) {
    const auto& ds = det_samples[k];
    if (ds.size() < config_.min_object_samples) {
      ++report.ignored;
      continue;
    }
    const std::unordered_set<uint32_t> dset(ds.begin(), ds.end());
    double best_iou = 0.0;
    int best = -1;
    for (const auto& [obj, os] : obj_samples) {
      if (objects_[obj].label != dets.detections[k].label) continue;
      size_t inter = 0;
      for (uint32_t s : os) inter += dset.count(s);
      const double iou =
          static_cast<double>(inter) / static_cast<double>(ds.size() + os.size() - inter);
      if (iou > best_iou) {
        best_iou = iou;
        best = static_cast<int>(obj);
      }
    }
    uint32_t target;
    if (best >= 0 && best_iou > config_.iou_threshold) {
      target = static_cast<uint32_t>(best);
      ++report.joined;
    } else {
      ObjectInstance o;
      o.id = next_id_++;
      o.label = dets.detections[k].label;
      objects_.push_back(std::move(o));
      touched.push_back(false);
      target = static_cast<uint32_t>(objects_.size() - 1);
      ++report.founded;
    }
    ++objects_[target].detections;
    touched[target] = true;
    for (uint32_t s : ds) {
      const auto [it, inserted] = owner_.emplace(samples[s].voxel, target);
      if (inserted) objects_[target].d_min.emplace(samples[s].voxel, samples[s].distance);
    }
  }
  // d_min of every observed voxel: an object's, else its background block's.
  for (const Sample& s : samples) {
    if (auto it = owner_.find(s.voxel); it != owner_.end()) {
      float& d = objects_[it->second].d_min[s.voxel];
      d = std::min(d, s.distance);
      touched[it->second] = true;
    } else {
      const int64_t key = block_key(map.center_of(map.voxel_of_index(s.voxel)));
      auto [bt, inserted] = background_.emplace(key, s.distance);
      if (!inserted) bt->second = std::min(bt->second, s.distance);
    }
  }
  for (size_t i = 0; i < objects_.size(); ++i) {
    if (touched[i]) refresh(objects_[i], map);
  }
  return report;
}

std::vector<const ObjectInstance*> ObjectMap::unfinished() const {
  std::vector<const ObjectInstance*> out;
  for (const auto& o : objects_)
    if (!o.finished && !o.abandoned) out.push_back(&o);
  return out;
}

void ObjectMap::record_visit(uint64_t id) {
  for (auto& o : objects_) {
    if (o.id != id) continue;
    if (o.observed_fraction - o.fraction_at_last_visit < config_.min_visit_progress) {
      if (++o.stalled_visits >= config_.max_stalled_visits) o.abandoned = true;
    } else {
      o.stalled_visits = 0;
    }
    o.fraction_at_last_visit = o.observed_fraction;
    return;
  }
}

std::optional<double> ObjectMap::object_min_distance(const Eigen::Vector3i& voxel) const {
  if (map_ == nullptr) return std::nullopt;
  static const Eigen::Vector3i kSteps[7] = {{0, 0, 0},  {1, 0, 0}, {-1, 0, 0}, {0, 1, 0},
                                            {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (const auto& s : kSteps) {
    const Eigen::Vector3i v = voxel + s;
    if (!map_->is_in_box(v)) continue;
    const size_t index = map_->linear_index(v);
    if (auto it = owner_.find(index); it != owner_.end()) {
      return static_cast<double>(objects_[it->second].d_min.at(index));
    }
  }
  return std::nullopt;
}

std::optional<double> ObjectMap::background_min_distance(const Eigen::Vector3i& voxel) const {
  if (map_ == nullptr) return std::nullopt;
  auto it = background_.find(block_key(map_->center_of(voxel)));
  if (it == background_.end()) return std::nullopt;
  return static_cast<double>(it->second);
}

// ---- PoseHistory ----

PoseHistory::PoseHistory(double cell_m, const GainConfig& g, double vertical_fov_rad,
                         int pixel_stride)
    : cell_m_(cell_m), rows_(g.elevation_rays), cols_(g.azimuth_rays), stride_(pixel_stride) {
  const double vfov =
      std::max(0.0, vertical_fov_rad - 2.0 * g.vertical_fov_margin_deg * std::numbers::pi / 180.0);
  for (int r = 0; r < rows_; ++r) elevations_.push_back(vfov / 2.0 - (r + 0.5) * vfov / rows_);
  half_row_rad_ = 0.5 * vfov / rows_;
}

int64_t PoseHistory::key(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d c = p / cell_m_;
  return pack(static_cast<int64_t>(std::floor(c.x())), static_cast<int64_t>(std::floor(c.y())),
              static_cast<int64_t>(std::floor(c.z())));
}

void PoseHistory::observe(const semantics::DepthFrame& frame) {
  RayMask& mask = cells_[key(frame.origin_world())];
  if (mask.empty()) mask.assign(static_cast<size_t>(rows_) * cols_, false);
  const double az_step = 2.0 * std::numbers::pi / cols_;
  for (uint32_t v = 0; v < frame.depth.height; v += stride_) {
    for (uint32_t u = 0; u < frame.depth.width; u += stride_) {
      if (frame.depth_at(u, v)) continue;
      const Eigen::Vector3d d = frame.T_world_depth.linear() * frame.depth_K.ray(u, v);
      const double el = std::asin(std::clamp(d.z(), -1.0, 1.0));
      int row = -1;
      for (int r = 0; r < rows_; ++r) {
        if (std::abs(el - elevations_[r]) <= half_row_rad_) row = r;
      }
      if (row < 0) continue;
      double az = std::atan2(d.y(), d.x());
      if (az < 0) az += 2.0 * std::numbers::pi;
      const int col = static_cast<int>(std::lround(az / az_step)) % cols_;
      mask[static_cast<size_t>(row) * cols_ + col] = true;
    }
  }
}

RayMask PoseHistory::mask_at(const Eigen::Vector3d& p) const {
  auto it = cells_.find(key(p));
  return it == cells_.end() ? RayMask{} : it->second;
}

double PoseHistory::masked_share(const Eigen::Vector3d& p) const {
  auto it = cells_.find(key(p));
  if (it == cells_.end() || it->second.empty()) return 0.0;
  return static_cast<double>(std::count(it->second.begin(), it->second.end(), true)) /
         static_cast<double>(it->second.size());
}

}  // namespace sage::ftu
