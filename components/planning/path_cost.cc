#include "components/planning/path_cost.h"

#include <algorithm>
#include <cmath>

#include "components/common/config.h"
#include "components/common/geometry.h"

namespace sage::planning {

using common::Error;
using common::Result;
using Eigen::Vector3d;

void declare_config(PathCostConfig& c, common::ConfigDeclarer& d) {
  d.name("PathCostConfig");
  d.field("v_max_m_s", c.v_max_m_s, "m/s").in_range(0.01, 100.0);
  d.field("a_max_m_s2", c.a_max_m_s2, "m/s^2").in_range(0.01, 100.0);
  d.field("yaw_rate_max_deg_s", c.yaw_rate_max_deg_s, "deg/s").in_range(1.0, 3600.0);
  d.field("yaw_acc_max_deg_s2", c.yaw_acc_max_deg_s2, "deg/s^2").in_range(1.0, 36000.0);
  d.field("climb_rate_m_s", c.climb_rate_m_s, "m/s").in_range(0.01, 100.0);
}

Result<PathCostModel> PathCostModel::create(const PathCostConfig& config) {
  if (common::Status s = common::validate(config); !s.ok()) {
    return Error{"PathCostConfig: " + s.error().message};
  }
  return PathCostModel(config);
}

double PathCostModel::corner_time_s(double v_c) const {
  const double v = config_.v_max_m_s;
  const double a = config_.a_max_m_s2;
  const double m = std::min(std::abs(v_c), v);
  double t = (v - m) * (v - m) / (2.0 * v * a);
  if (v_c < 0.0) t += 2.0 * m / a;
  return t;
}

double PathCostModel::yaw_time_s(double from_rad, double to_rad) const {
  const double dist = std::abs(common::wrap_angle(to_rad - from_rad));
  const double w = config_.yaw_rate_max_deg_s * common::kPi / 180.0;
  const double al = config_.yaw_acc_max_deg_s2 * common::kPi / 180.0;
  if (dist >= w * w / al) return dist / w + w / al;
  return 2.0 * std::sqrt(dist / al);
}

Result<PathCost> PathCostModel::evaluate(const std::vector<Vector3d>& path,
                                         const PathCostOptions& opt) const {
  for (const Vector3d& p : path) {
    if (!p.allFinite()) return Error{"path cost: non-finite path point"};
  }
  if (opt.start_velocity_m_s && !opt.start_velocity_m_s->allFinite()) {
    return Error{"path cost: non-finite start velocity"};
  }
  if ((opt.start_yaw_rad && !std::isfinite(*opt.start_yaw_rad)) ||
      (opt.end_yaw_rad && !std::isfinite(*opt.end_yaw_rad))) {
    return Error{"path cost: non-finite yaw"};
  }
  const double v = config_.v_max_m_s;
  const double a = config_.a_max_m_s2;
  PathCost c;
  constexpr double kStraight = 1e-9;  // 1 - cos below this: no corner
  std::optional<Vector3d> d_prev;
  for (size_t i = 1; i < path.size(); ++i) {
    const Vector3d seg = path[i] - path[i - 1];
    const double len = seg.norm();
    c.climb_s += std::abs(seg.z()) / config_.climb_rate_m_s;
    if (len <= 1e-12) continue;
    c.length_m += len;
    const Vector3d d = seg / len;
    std::optional<double> v_c;
    if (d_prev) {
      const double cosine = std::clamp(d_prev->dot(d), -1.0, 1.0);
      if (cosine < 1.0 - kStraight) v_c = v * cosine;
    } else if (opt.start_velocity_m_s) {
      Vector3d v0 = *opt.start_velocity_m_s;
      if (v0.norm() > v) v0 *= v / v0.norm();
      v_c = v0.dot(d);
      if (*v_c >= v * (1.0 - kStraight)) v_c.reset();
    }
    if (v_c) {
      const double m = std::abs(*v_c);
      c.corner_s += (v - m) * (v - m) / (2.0 * v * a);
      ++c.corners;
      if (*v_c < 0.0) {
        c.reversal_s += 2.0 * m / a;
        ++c.reversals;
      }
    }
    d_prev = d;
  }
  c.cruise_s = c.length_m / v;
  c.position_s = c.cruise_s + c.corner_s + c.reversal_s + c.climb_s;
  if (opt.start_yaw_rad && opt.end_yaw_rad)
    c.yaw_s = yaw_time_s(*opt.start_yaw_rad, *opt.end_yaw_rad);
  c.total_s = std::max(c.position_s, c.yaw_s);
  return c;
}

}  // namespace sage::planning
