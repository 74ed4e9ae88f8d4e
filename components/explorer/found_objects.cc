#include "components/explorer/found_objects.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace sage::explorer {

std::string_view to_string(FoundKind k) {
  switch (k) {
    case FoundKind::kSighted:
      return "sighted";
    case FoundKind::kReached1_5m:
      return "reached 1.5 m";
    case FoundKind::kReached1m:
      return "reached 1 m";
  }
  return "?";
}

double distance_to_box(const common::AxisAlignedBox& b, const Eigen::Vector3d& p) {
  return (b.min - p).cwiseMax(p - b.max).cwiseMax(Eigen::Vector3d::Zero()).norm();
}

std::vector<FoundEvent> FoundObjectTracker::update(const semantics::SemanticMemory& memory,
                                                   const Eigen::Vector3d& vehicle_m,
                                                   double elapsed_s, double min_normalized,
                                                   double min_similarity) {
  std::vector<FoundEvent> out;
  const auto& queries = memory.queries();
  for (const auto& inst : memory.instances()) {
    for (size_t q = 0; q < queries.size() && q < inst.similarities.size() &&
                       q < inst.normalized_similarities.size();
         ++q) {
      const std::string& text = queries[q].text;
      auto event = [&](FoundKind kind) {
        FoundEvent e;
        e.kind = kind;
        e.instance_id = inst.id;
        e.query = text;
        e.elapsed_s = elapsed_s;
        e.centroid_m = inst.centroid_m;
        e.box_m = inst.box_m;
        e.similarity = inst.similarities[q];
        e.normalized_similarity = inst.normalized_similarities[q];
        e.seen = inst.last_seen;
        out.push_back(std::move(e));
      };
      const std::pair<uint64_t, std::string> key{inst.id, text};
      if (sighted_.count(key) == 0) {
        if (!(static_cast<double>(inst.normalized_similarities[q]) >= min_normalized &&
              static_cast<double>(inst.similarities[q]) >= min_similarity)) {
          continue;
        }
        sighted_.insert(key);
        event(FoundKind::kSighted);
      }
      const double d = distance_to_box(inst.box_m, vehicle_m);
      for (auto [kind, r] :
           {std::pair{FoundKind::kReached1_5m, 1.5}, std::pair{FoundKind::kReached1m, 1.0}}) {
        if (d <= r && reached_.insert({inst.id, text, kind}).second) event(kind);
      }
    }
  }
  return out;
}

std::optional<PixelRect> box_in_image(const common::AxisAlignedBox& box,
                                      const Eigen::Isometry3d& T_world_camera,
                                      const common::PinholeIntrinsics& K, double pad_fraction,
                                      uint32_t min_px) {
  if (box.is_empty() || !box.min.allFinite() || !box.max.allFinite() ||
      !T_world_camera.matrix().allFinite() || K.width == 0 || K.height == 0) {
    return std::nullopt;
  }
  const Eigen::Isometry3d T_camera_world = T_world_camera.inverse();
  double u0 = std::numeric_limits<double>::infinity(), v0 = u0, u1 = -u0, v1 = -u0;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d p((c & 1) ? box.max.x() : box.min.x(),
                            (c & 2) ? box.max.y() : box.min.y(),
                            (c & 4) ? box.max.z() : box.min.z());
    const Eigen::Vector3d q = T_camera_world * p;
    if (!(q.z() > 0.05)) return std::nullopt;
    const double u = K.fx * q.x() / q.z() + K.cx, v = K.fy * q.y() / q.z() + K.cy;
    u0 = std::min(u0, u);
    u1 = std::max(u1, u);
    v0 = std::min(v0, v);
    v1 = std::max(v1, v);
  }
  const double pu = pad_fraction * (u1 - u0), pv = pad_fraction * (v1 - v0);
  const double x0 = std::clamp(std::floor(u0 - pu), 0.0, static_cast<double>(K.width));
  const double x1 = std::clamp(std::ceil(u1 + pu), 0.0, static_cast<double>(K.width));
  const double y0 = std::clamp(std::floor(v0 - pv), 0.0, static_cast<double>(K.height));
  const double y1 = std::clamp(std::ceil(v1 + pv), 0.0, static_cast<double>(K.height));
  if (x1 - x0 < min_px || y1 - y0 < min_px) return std::nullopt;
  return PixelRect{static_cast<uint32_t>(x0), static_cast<uint32_t>(y0),
                   static_cast<uint32_t>(x1 - x0), static_cast<uint32_t>(y1 - y0)};
}

common::Result<common::Image> crop(const common::Image& image, const PixelRect& r) {
  if (auto s = image.validate(); !s.ok()) return s.error();
  const size_t bpp = common::bytes_per_pixel(image.encoding);
  if (image.encoding != common::Encoding::kRgb8 && image.encoding != common::Encoding::kBgr8 &&
      image.encoding != common::Encoding::kMono8) {
    return common::Error{"crop: a colour image (rgb8, bgr8, mono8) is needed"};
  }
  if (r.width == 0 || r.height == 0 || r.x + r.width > image.width ||
      r.y + r.height > image.height) {
    return common::Error{"crop: the rectangle is outside the image"};
  }
  common::Image out =
      common::Image::create(r.width, r.height, image.encoding, image.stamp, image.frame_id);
  for (uint32_t y = 0; y < r.height; ++y) {
    std::memcpy(out.row_bytes(y).data(), image.row_bytes(r.y + y).data() + r.x * bpp,
                r.width * bpp);
  }
  return out;
}

}  // namespace sage::explorer
