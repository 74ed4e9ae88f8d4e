// Time-based path cost (FALCON's cost model, docs/falcon-reference.md §6): the estimated
// flight time of a polyline for a vehicle limited to v_max / a_max / yaw rate / yaw acc.
//
//   cost = max(position time, yaw time)
//   position time = L / v_max                                   (cruise at v_max)
//                 + sum over corners (v_max - |v_c|)^2 / (2 v_max a_max)
//                 + sum over reversing corners 2 |v_c| / a_max
//                 + sum |dz| / climb_rate                          (every segment)
//   yaw time      = trapezoidal profile over |wrap(yaw_end - yaw_start)|:
//                   D >= w^2/al: D/w + w/al, else 2 sqrt(D/al)  (w = rate, al = acc limit)
//
// Corner velocity v_c (the definition used here): the vehicle enters every segment at v_max
// along it. At an interior vertex with unit directions d_in (previous segment) and d_out
// (next segment), v_c = v_max (d_in . d_out): the signed part of the incoming velocity that
// is preserved along the new direction. The first term is the time lost re-accelerating from
// |v_c| to v_max compared with cruising ((v_max - v0)^2 / (2 v_max a) exactly, for a
// constant-acceleration ramp); a corner reverses when d_in . d_out < 0 (turn > 90 deg) and
// then also pays 2 |v_c| / a_max for braking the backward component to 0 and back to |v_c|.
// A straight vertex (v_c = v_max) costs 0; a 90 deg corner v_max / (2 a_max); a full
// reversal 2 v_max / a_max.
// Start: with start_velocity_m_s, the start is a corner with d_in . v_max replaced by the
// (v_max-capped) start velocity: v_c = v0 . d_out (v0 = 0: v_max / (2 a_max)). Without it
// the path is entered at cruise speed (no start term), which makes costs of consecutive
// sub-paths add up (graph edges). No term for stopping at the goal.
// Zero-length segments are skipped. Paths with < 2 distinct points cost 0 position time.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "components/common/config_fwd.h"
#include "components/common/result.h"

namespace sage::planning {

struct PathCostConfig {
  double v_max_m_s = 2.0;             // cruise speed (simulator limit)
  double a_max_m_s2 = 3.0;            // acceleration limit
  double yaw_rate_max_deg_s = 90.0;   // yaw-rate limit
  double yaw_acc_max_deg_s2 = 180.0;  // yaw-acceleration limit (SAGE choice: 90 deg/s in 0.5 s)
  double climb_rate_m_s = 1.0;        // vertical travel is also charged at this rate
};
void declare_config(PathCostConfig& c, common::ConfigDeclarer& d);

struct PathCostOptions {
  std::optional<Eigen::Vector3d> start_velocity_m_s;  // unset: path entered at cruise speed
  std::optional<double> start_yaw_rad;                // both set: yaw time is computed
  std::optional<double> end_yaw_rad;
};

struct PathCost {
  double length_m = 0.0;
  double cruise_s = 0.0;    // length / v_max
  double corner_s = 0.0;    // sum (v_max - |v_c|)^2 / (2 v_max a_max), start term included
  double reversal_s = 0.0;  // sum 2 |v_c| / a_max over reversing corners
  double climb_s = 0.0;     // sum |dz| / climb_rate
  double position_s = 0.0;  // cruise + corner + reversal + climb
  double yaw_s = 0.0;       // 0 unless both yaws are given
  double total_s = 0.0;     // max(position_s, yaw_s)
  int corners = 0;          // vertices (and the start) with v_c < v_max
  int reversals = 0;
};

class PathCostModel {
 public:
  static common::Result<PathCostModel> create(const PathCostConfig& config);

  // Errors: a non-finite point, start velocity or yaw.
  common::Result<PathCost> evaluate(const std::vector<Eigen::Vector3d>& path,
                                    const PathCostOptions& options = {}) const;
  // Trapezoidal yaw time between two headings (shortest way round); inputs must be finite.
  double yaw_time_s(double from_rad, double to_rad) const;
  // Time lost at a corner with preserved velocity v_c (m/s, signed; |v_c| <= v_max).
  double corner_time_s(double v_c_m_s) const;

  const PathCostConfig& config() const { return config_; }

 private:
  explicit PathCostModel(const PathCostConfig& config) : config_(config) {}
  PathCostConfig config_;
};

}  // namespace sage::planning
