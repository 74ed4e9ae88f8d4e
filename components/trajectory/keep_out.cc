#include "components/trajectory/keep_out.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace sage::trajectory {

std::string KeepOutEntry::describe() const {
  char buf[160];
  std::snprintf(buf, sizeof(buf), "crosses keep-out box %zu at t = %.2f s, (%.2f, %.2f, %.2f)",
                zone + 1, t_s, position_m.x(), position_m.y(), position_m.z());
  return buf;
}

std::optional<KeepOutEntry> first_keep_out_entry(const PolyTrajectory& trajectory,
                                                 const std::vector<Eigen::AlignedBox3d>& zones,
                                                 double step_s) {
  if (zones.empty()) return std::nullopt;
  const double T = trajectory.duration_s();
  const int n = std::max(1, static_cast<int>(std::ceil(T / step_s)));
  for (int i = 0; i <= n; ++i) {
    const double t = std::min(T, i * step_s);
    const Eigen::Vector3d p = trajectory.sample_at(t).position;
    for (size_t k = 0; k < zones.size(); ++k) {
      if (!p.allFinite() || zones[k].contains(p)) return KeepOutEntry{k, t, p};
    }
  }
  return std::nullopt;
}

}  // namespace sage::trajectory
