// ESDF-based B-spline optimiser (FALCON §8, here with Ceres instead of NLopt L-BFGS).
//
// Boundary conditions are exact, by elimination (internal::BoundaryModel): P_0..P_2 follow
// from the start state and dt, P_{N-3}..P_{N-1} from a free end point E and the end
// velocity / acceleration. (FALCON's soft start term, weight 100, would let the commanded
// start drift from the vehicle's state at every replan; here the start cannot move.)
// Variables: P_3..P_{N-4}, E and (with min_time_weight > 0) dt in
// [min_knot_span_s, max_knot_span_s]. Cost (1/2 sum weight * term^2, bspline_cost_terms.h):
//   smoothness (3rd differences of all control points)      smoothness_weight   20
//   clearance hinge at clearance_m on P_3..P_{N-1}           clearance_weight    50
//     (ESDF trilinear + gradient; outside the grid a growing penalty pointing inside;
//     UNKNOWN voxels = distance 0 when unknown_is_obstacle; see ClearanceField)
//   velocity / acceleration limits on V_i / A_i              feasibility_weight   1
//     (except V_0, V_1, A_0, which the start state fixes)
//   end position |E - goal|                                  end_weight          50
//   duration n dt                                             min_time_weight      3
// Solver: Levenberg-Marquardt, dense QR, one thread. Budget: max_num_iterations (the
// deterministic cap) and max_solve_time_s (wall clock; unset = no wall-clock cap, which
// lockstep / deterministic runs must use: then the result depends only on the inputs and
// the iteration cap, bit for bit).
#pragma once

#include <optional>
#include <string>

#include "components/common/config_fwd.h"
#include "components/common/result.h"
#include "components/mapping/voxel_map.h"
#include "components/trajectory/dynamic_limits.h"
#include "components/trajectory/initial_spline.h"
#include "components/trajectory/uniform_bspline.h"

namespace sage::trajectory {

struct BsplineOptimizerConfig {
  double smoothness_weight = 20.0;
  double clearance_weight = 50.0;
  double clearance_m = 0.7;  // hinge distance of the ESDF term
  double feasibility_weight = 1.0;
  double end_weight = 50.0;
  double min_time_weight = 3.0;   // 0: dt stays as initialised
  double min_knot_span_s = 0.01;  // FALCON [0, 5]; dt = 0 is singular
  double max_knot_span_s = 5.0;
  int max_num_iterations = 50;                    // deterministic cap
  std::optional<double> max_solve_time_s = 0.01;  // wall-clock cap; unset = none
  bool unknown_is_obstacle = true;
};

void declare_config(BsplineOptimizerConfig& c, common::ConfigDeclarer& d);

struct OptimizerStats {
  int iterations = 0;  // Ceres iterations (successful + unsuccessful steps)
  double initial_cost = 0.0;
  double final_cost = 0.0;
  std::string termination;    // Ceres termination type and message
  double solve_time_s = 0.0;  // wall time of the solve (a metric only)
};

struct OptimizedSpline {
  UniformBspline spline;
  OptimizerStats stats;
};

class BsplineOptimizer {
 public:
  static common::Result<BsplineOptimizer> create(const BsplineOptimizerConfig& config,
                                                 const DynamicLimits& limits);

  // `initial` gives the starting control points and dt (dt is clamped into the bounds);
  // `start` / `end` the boundary states. Errors: non-finite input, a solver failure.
  common::Result<OptimizedSpline> optimize(const UniformBspline& initial,
                                           const BoundaryState& start, const BoundaryState& end,
                                           const mapping::VoxelMap& map) const;

  const BsplineOptimizerConfig& config() const { return config_; }

 private:
  BsplineOptimizer(const BsplineOptimizerConfig& c, const DynamicLimits& l)
      : config_(c), limits_(l) {}
  BsplineOptimizerConfig config_;
  DynamicLimits limits_;
};

// Sets the first three control points from `start` and the last three from the spline's
// current end position and end.velocity / end.acceleration, for the current dt (after
// re-timing: the boundary states stay exact).
void project_boundaries(UniformBspline& spline, const BoundaryState& start,
                        const common::Vec3& end_velocity, const common::Vec3& end_acceleration);

}  // namespace sage::trajectory
