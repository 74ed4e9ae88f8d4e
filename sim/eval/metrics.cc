#include "sim/eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "components/common/config.h"
#include "sim/scene/geometry.h"

namespace sage::sim::eval {

std::vector<TargetObject> relevant_targets(const Scene& scene,
                                           const std::set<std::string>& categories) {
  std::vector<TargetObject> out;
  for (const SceneObject& o : scene.objects) {
    if (categories.count(o.category) != 0) out.push_back({o.instance_id, o.category, o.bounds});
  }
  return out;
}

double distance_to_box(const OrientedBox& box, const Eigen::Vector3d& p) {
  return sage::sim::distance(box, p);
}

double path_length_m(std::span<const TrajectorySample> trajectory) {
  double sum = 0.0;
  for (size_t i = 1; i < trajectory.size(); ++i) {
    sum += (trajectory[i].position_m - trajectory[i - 1].position_m).norm();
  }
  return sum;
}

std::optional<ReachEvent> first_reach(std::span<const TrajectorySample> trajectory,
                                      const OrientedBox& box, double threshold_m) {
  if (trajectory.empty()) return std::nullopt;
  if (distance_to_box(box, trajectory[0].position_m) <= threshold_m) {
    return ReachEvent{trajectory[0].stamp, trajectory[0].position_m};
  }
  for (size_t i = 1; i < trajectory.size(); ++i) {
    const Eigen::Vector3d a = trajectory[i - 1].position_m, b = trajectory[i].position_m;
    auto f = [&](double s) { return distance_to_box(box, a + s * (b - a)) - threshold_m; };
    // f is convex in s (distance to a convex set along a line) and f(0) > 0. Find its
    // minimum by golden-section search, then the first root on [0, s_min] by bisection.
    double s_min = 1.0;
    if (f(1.0) > 0.0) {
      // Quick reject: the segment stays farther than the threshold from the box's bounding
      // sphere.
      const double seg_len = (b - a).norm();
      const double r = box.half_extents.norm();
      const double da = (a - box.center).norm();
      if (da - seg_len > r + threshold_m) continue;
      constexpr double kPhi = 0.6180339887498949;
      double lo = 0.0, hi = 1.0;
      double x1 = hi - kPhi * (hi - lo), x2 = lo + kPhi * (hi - lo);
      double f1 = f(x1), f2 = f(x2);
      for (int it = 0; it < 80 && hi - lo > 1e-12; ++it) {
        if (f1 < f2) {
          hi = x2;
          x2 = x1;
          f2 = f1;
          x1 = hi - kPhi * (hi - lo);
          f1 = f(x1);
        } else {
          lo = x1;
          x1 = x2;
          f1 = f2;
          x2 = lo + kPhi * (hi - lo);
          f2 = f(x2);
        }
      }
      s_min = 0.5 * (lo + hi);
      if (f(s_min) > 0.0) continue;
    }
    double lo = 0.0, hi = s_min;  // f(lo) > 0 >= f(hi)
    for (int it = 0; it < 80 && hi - lo > 1e-13; ++it) {
      const double mid = 0.5 * (lo + hi);
      (f(mid) > 0.0 ? lo : hi) = mid;
    }
    const common::Duration dt = trajectory[i].stamp - trajectory[i - 1].stamp;
    return ReachEvent{trajectory[i - 1].stamp + dt.scaled(hi), a + hi * (b - a)};
  }
  return std::nullopt;
}

ThresholdMetrics threshold_metrics(std::span<const TrajectorySample> trajectory,
                                   std::span<const TargetObject> targets, double threshold_m,
                                   common::Time mission_start) {
  ThresholdMetrics m;
  m.threshold_m = threshold_m;
  m.total = static_cast<int32_t>(targets.size());
  std::optional<ReachEvent> first;
  for (const TargetObject& t : targets) {
    const std::optional<ReachEvent> e = first_reach(trajectory, t.bounds, threshold_m);
    if (!e) {
      m.target_reach_s.push_back(std::nullopt);
      continue;
    }
    ++m.reached;
    m.target_reach_s.push_back((e->stamp - mission_start).seconds());
    if (!first || e->stamp < first->stamp) {
      first = e;
      m.first_instance_id = t.instance_id;
    }
  }
  if (first) {
    m.within_at_start = first->stamp <= mission_start;
    m.t_first_s = m.within_at_start ? 0.0 : (first->stamp - mission_start).seconds();
    m.first_reach_position_m = first->position_m;
  }
  return m;
}

SampleStats sample_stats(std::span<const double> values) {
  SampleStats s;
  if (values.empty()) return s;
  std::vector<double> x(values.begin(), values.end());
  std::sort(x.begin(), x.end());
  double sum = 0.0;
  for (double v : x) sum += v;
  s.mean = sum / static_cast<double>(x.size());
  s.max = x.back();
  const double h = 0.95 * static_cast<double>(x.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(h));
  const double frac = h - static_cast<double>(i);
  s.p95 = i + 1 < x.size() ? x[i] + frac * (x[i + 1] - x[i]) : x[i];
  return s;
}

void declare_config(MetricsConfig& c, common::ConfigDeclarer& d) {
  d.name("MetricsConfig");
  d.field("thresholds_m", c.thresholds_m, "m").non_empty().greater_than(0.0);
  bool increasing = true;
  for (size_t i = 1; i < c.thresholds_m.size(); ++i) {
    increasing = increasing && c.thresholds_m[i] > c.thresholds_m[i - 1];
  }
  d.check(increasing, "thresholds_m must be strictly increasing");
}

common::Result<MissionMetrics> compute_mission_metrics(const MissionInputs& in,
                                                       const MetricsConfig& config) {
  if (common::Status s = common::validate(config); !s.ok()) {
    return common::Error{"mission metrics: " + s.error().message};
  }
  if (in.trajectory.empty()) return common::Error{"mission metrics: empty trajectory"};
  for (size_t i = 0; i < in.trajectory.size(); ++i) {
    if (!in.trajectory[i].position_m.allFinite()) {
      return common::Error{"mission metrics: non-finite position at sample " + std::to_string(i)};
    }
    if (i > 0 && in.trajectory[i].stamp < in.trajectory[i - 1].stamp) {
      return common::Error{"mission metrics: trajectory not time-ordered at sample " +
                           std::to_string(i)};
    }
  }
  const common::Time start = in.trajectory.front().stamp;
  const common::Time end = in.end.value_or(in.trajectory.back().stamp);
  if (end < start) return common::Error{"mission metrics: end before the mission start"};
  MissionMetrics m;
  m.duration_s = (end - start).seconds();
  m.path_m = path_length_m(in.trajectory);
  m.collisions = in.collisions;
  m.completed = in.completed;
  m.wall_s = in.wall_s;
  m.explored_m3 = in.explored_m3;
  m.explored_gt_m3 = in.explored_gt_m3;
  m.reachable_m3 = in.reachable_m3;
  m.reachable_covered = in.reachable_covered;
  m.total = static_cast<int32_t>(in.targets.size());
  for (double thr : config.thresholds_m) {
    m.thresholds.push_back(threshold_metrics(in.trajectory, in.targets, thr, start));
  }
  m.replan_ms = sample_stats(in.replan_ms);
  m.patches_fused = in.patches_fused;
  m.patches_rejected = in.patches_rejected;
  return m;
}

}  // namespace sage::sim::eval
