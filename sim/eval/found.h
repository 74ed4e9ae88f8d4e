// The object instances an explorer reported (rt/sage/semantics/objects) matched against the
// scene's ground truth: which real object each strong instance lies on, and how many of the
// query's targets the semantic memory found. What `./sage demo` prints for SAGE missions.
//
// Match of an instance: the scene object whose bounding box (its axis-aligned hull) holds the
// largest share of the instance's box volume; none when that share is below
// min_overlap_fraction. A target counts as found when some instance with normalised
// similarity >= min_normalized matches it.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "sim/eval/metrics.h"
#include "sim/scene/scene.h"

namespace sage::sim::eval {

// An object instance as the explorer reported it, world ENU.
struct FoundObject {
  Eigen::Vector3d box_min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d box_max_m = Eigen::Vector3d::Zero();
  double normalized_similarity = 0.0;  // similarity / running max
  uint32_t id = 0;
  double similarity = 0.0;  // raw cosine
  uint32_t voxel_count = 0;
  bool reached_1m = false;
  bool reached_1_5m = false;
};

struct FoundMatch {
  int32_t instance_id = 0;        // scene object, 0 = none
  std::string category;           // of that object ("" = none)
  double overlap_fraction = 0.0;  // of the found box's volume inside the object's hull
  bool target = false;            // the object is one of `targets`
};

struct FoundReport {
  std::vector<FoundMatch> matches;  // one per FoundObject, same order
  int strong = 0;                   // instances with normalised similarity >= min_normalized
  int strong_on_targets = 0;        // ... of them matching a target
  int targets_found = 0;            // targets matched by a strong instance
  int targets = 0;
};

FoundReport match_found(const Scene& scene, std::span<const TargetObject> targets,
                        std::span<const FoundObject> found, double min_normalized = 0.5,
                        double min_overlap_fraction = 0.25);

// Markdown table of the strong instances (most similar first) and a summary line.
std::string found_table(std::span<const FoundObject> found, const FoundReport& report,
                        double min_normalized = 0.5);

}  // namespace sage::sim::eval
