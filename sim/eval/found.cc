#include "sim/eval/found.h"

#include <algorithm>
#include <cstdio>
#include <set>

namespace sage::sim::eval {

namespace {

// Axis-aligned hull of an oriented box.
void hull(const OrientedBox& b, Eigen::Vector3d& lo, Eigen::Vector3d& hi) {
  const Eigen::Vector3d e = b.R_world_box.cwiseAbs() * b.half_extents;
  lo = b.center - e;
  hi = b.center + e;
}

}  // namespace

FoundReport match_found(const Scene& scene, std::span<const TargetObject> targets,
                        std::span<const FoundObject> found, double min_normalized,
                        double min_overlap_fraction) {
  FoundReport r;
  r.targets = static_cast<int>(targets.size());
  std::set<int32_t> target_ids, found_targets;
  for (const auto& t : targets) target_ids.insert(t.instance_id);
  for (const FoundObject& f : found) {
    FoundMatch m;
    const Eigen::Vector3d size = (f.box_max_m - f.box_min_m).cwiseMax(0.0);
    const double vol = size.prod();
    for (const SceneObject& o : scene.objects) {
      Eigen::Vector3d lo, hi;
      hull(o.bounds, lo, hi);
      const Eigen::Vector3d inter =
          (f.box_max_m.cwiseMin(hi) - f.box_min_m.cwiseMax(lo)).cwiseMax(0.0);
      // Degenerate (flat) found boxes: compare footprints instead of volumes.
      const double frac =
          vol > 0.0 ? inter.prod() / vol
                    : (size.head<2>().prod() > 0.0 ? inter.head<2>().prod() / size.head<2>().prod()
                                                   : 0.0);
      if (frac > m.overlap_fraction) {
        m.overlap_fraction = frac;
        m.instance_id = o.instance_id;
        m.category = o.category;
      }
    }
    if (m.overlap_fraction < min_overlap_fraction) m = FoundMatch{};
    m.target = m.instance_id != 0 && target_ids.count(m.instance_id) != 0;
    const bool strong = f.normalized_similarity >= min_normalized;
    r.strong += strong;
    if (strong && m.target) {
      ++r.strong_on_targets;
      found_targets.insert(m.instance_id);
    }
    r.matches.push_back(m);
  }
  r.targets_found = static_cast<int>(found_targets.size());
  return r;
}

std::string found_table(std::span<const FoundObject> found, const FoundReport& report,
                        double min_normalized) {
  std::vector<size_t> idx;
  for (size_t i = 0; i < found.size(); ++i) {
    if (found[i].normalized_similarity >= min_normalized) idx.push_back(i);
  }
  std::stable_sort(idx.begin(), idx.end(), [&](size_t a, size_t b) {
    return found[a].normalized_similarity > found[b].normalized_similarity;
  });
  std::string s =
      "| Id | Sim. | Norm. | Voxels | Centre (m) | Size (m) | Within 1 m | Within 1.5 m | "
      "Ground truth (overlap) |\n|---:|---:|---:|---:|---|---|---|---|---|\n";
  char buf[512];
  for (size_t i : idx) {
    const FoundObject& f = found[i];
    const FoundMatch& m = report.matches[i];
    const Eigen::Vector3d c = 0.5 * (f.box_min_m + f.box_max_m);
    const Eigen::Vector3d z = f.box_max_m - f.box_min_m;
    std::string gt = m.instance_id == 0 ? std::string("none")
                                        : m.category + " #" + std::to_string(m.instance_id) +
                                              (m.target ? " (target)" : "");
    std::snprintf(buf, sizeof(buf),
                  "| %u | %.3f | %.2f | %u | (%.2f, %.2f, %.2f) | %.2f x %.2f x %.2f | %s | %s | "
                  "%s, %.0f %% |\n",
                  f.id, f.similarity, f.normalized_similarity, f.voxel_count, c.x(), c.y(), c.z(),
                  z.x(), z.y(), z.z(), f.reached_1m ? "yes" : "no", f.reached_1_5m ? "yes" : "no",
                  gt.c_str(), 100.0 * m.overlap_fraction);
    s += buf;
  }
  std::snprintf(buf, sizeof(buf),
                "\n%d instances, %d at >= %.2f of the running max, %d of them on a target; "
                "%d of %d targets found.\n",
                static_cast<int>(found.size()), report.strong, min_normalized,
                report.strong_on_targets, report.targets_found, report.targets);
  s += buf;
  return s;
}

}  // namespace sage::sim::eval
