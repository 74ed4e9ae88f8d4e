// Found-object reports (issue [W2 4/7], docs/missions.md "Found objects"): what a search team
// wants the moment it happens. For every query of the mission and every object instance of the
// semantic memory:
//   - SIGHTED: the first time the instance matches the query: its normalised similarity to
//     that query >= min_normalized and its raw cosine >= min_similarity (the search mode's
//     match rule, ExplorerConfig search_min_*: the absolute floor keeps the running max's
//     "the first thing seen is a perfect match" out);
//   - REACHED_1_5M, then REACHED_1M: the first time the vehicle comes within 1.5 m / 1 m of
//     the box of an instance sighted for that query (the paper's reach thresholds).
// Each event carries the query, the instance's box, centroid, similarities and the stamp of
// the colour frame it was last fused from; the explorer attaches a JPEG crop of that frame
// around the box (box_in_image, crop_jpeg). Events are emitted once per (instance, query,
// kind), in update order; an instance that stops matching keeps its events. Core, no DDS.
#pragma once

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <tuple>
#include <vector>

#include <Eigen/Geometry>

#include "components/common/frames.h"
#include "components/common/geometry.h"
#include "components/common/image.h"
#include "components/common/result.h"
#include "components/common/time.h"
#include "components/semantics/semantic_memory.h"

namespace sage::explorer {

enum class FoundKind : uint8_t { kSighted = 0, kReached1_5m = 1, kReached1m = 2 };  // = IDL
std::string_view to_string(FoundKind k);  // "sighted" | "reached 1.5 m" | "reached 1 m"

struct FoundEvent {
  FoundKind kind = FoundKind::kSighted;
  uint64_t instance_id = 0;
  std::string query;
  double elapsed_s = 0.0;  // mission time of the event
  Eigen::Vector3d centroid_m = Eigen::Vector3d::Zero();
  common::AxisAlignedBox box_m;
  float similarity = 0.0f;                   // raw cosine to the query
  float normalized_similarity = 0.0f;        // ... / the query's running max
  common::Time seen;                         // the colour frame the instance was last fused from
  std::vector<uint8_t> crop_jpeg;            // that frame around the box; empty when not available
  uint32_t crop_width = 0, crop_height = 0;  // px
  std::string no_crop;                       // why there is no crop (empty when there is one)
};

// Distance from p to the box (0 inside, infinite for an empty box): reach, search, reports.
double distance_to_box(const common::AxisAlignedBox& b, const Eigen::Vector3d& p);

class FoundObjectTracker {
 public:
  void reset() {
    sighted_.clear();
    reached_.clear();
  }
  // The new events for the memory's state and the vehicle at `vehicle_m` (see the header).
  std::vector<FoundEvent> update(const semantics::SemanticMemory& memory,
                                 const Eigen::Vector3d& vehicle_m, double elapsed_s,
                                 double min_normalized, double min_similarity);
  size_t sighted_count() const { return sighted_.size(); }

 private:
  std::set<std::pair<uint64_t, std::string>> sighted_;
  std::set<std::tuple<uint64_t, std::string, FoundKind>> reached_;
};

// A pixel rectangle [x, x + width) x [y, y + height).
struct PixelRect {
  uint32_t x = 0, y = 0, width = 0, height = 0;
};
// The rectangle around the projections of the box's 8 corners in a camera (optical frame
// T_world_camera, intrinsics K), grown by pad_fraction of its size on every side and clipped
// to the image; nullopt when a corner is behind the camera (z <= 0.05 m), the box is empty or
// not finite, or the clipped rectangle is smaller than min_px on a side.
std::optional<PixelRect> box_in_image(const common::AxisAlignedBox& box,
                                      const Eigen::Isometry3d& T_world_camera,
                                      const common::PinholeIntrinsics& K, double pad_fraction,
                                      uint32_t min_px);
// The rectangle of an rgb8 / bgr8 / mono8 image as a tightly packed image of the same encoding.
common::Result<common::Image> crop(const common::Image& image, const PixelRect& r);

}  // namespace sage::explorer
