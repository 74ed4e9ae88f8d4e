#include "components/trajectory/bspline_optimizer.h"

#include <algorithm>
#include <array>
#include <string>
#include <vector>

#include <ceres/ceres.h>

#include "components/common/config.h"
#include "components/trajectory/bspline_cost_terms.h"

namespace sage::trajectory {

using common::Error;
using common::Result;
using common::Vec3;

void declare_config(BsplineOptimizerConfig& c, common::ConfigDeclarer& d) {
  d.name("BsplineOptimizerConfig");
  d.field("smoothness_weight", c.smoothness_weight).at_least(0.0);
  d.field("clearance_weight", c.clearance_weight).at_least(0.0);
  d.field("clearance_m", c.clearance_m, "m").in_range(0.0, 10.0);
  d.field("feasibility_weight", c.feasibility_weight).at_least(0.0);
  d.field("end_weight", c.end_weight).greater_than(0.0);
  d.field("min_time_weight", c.min_time_weight).at_least(0.0);
  d.field("min_knot_span_s", c.min_knot_span_s, "s").greater_than(0.0);
  d.field("max_knot_span_s", c.max_knot_span_s, "s").greater_than(0.0);
  d.field("max_num_iterations", c.max_num_iterations, "iterations").in_range(0, 10000);
  d.field("max_solve_time_s", c.max_solve_time_s, "s").greater_than(0.0);
  d.field("unknown_is_obstacle", c.unknown_is_obstacle);
  d.check(c.min_knot_span_s < c.max_knot_span_s, "min_knot_span_s must be < max_knot_span_s");
}

Result<BsplineOptimizer> BsplineOptimizer::create(const BsplineOptimizerConfig& config,
                                                  const DynamicLimits& limits) {
  if (common::Status s = common::validate(config); !s.ok()) {
    return Error{"BsplineOptimizerConfig: " + s.error().message};
  }
  if (common::Status s = common::validate(limits); !s.ok()) {
    return Error{"DynamicLimits: " + s.error().message};
  }
  return BsplineOptimizer(config, limits);
}

void project_boundaries(UniformBspline& spline, const BoundaryState& start,
                        const Vec3& end_velocity, const Vec3& end_acceleration) {
  const double dt = spline.knot_span_s();
  const int N = spline.num_control_points();
  const Vec3 end_p = spline.position(spline.duration_s());
  const std::array<Vec3, 3> head =
      boundary_control_points(start.position, start.velocity, start.acceleration, dt);
  const std::array<Vec3, 3> tail =
      boundary_control_points(end_p, end_velocity, end_acceleration, dt);
  for (int k = 0; k < 3; ++k) {
    spline.set_control_point(k, head[static_cast<size_t>(k)]);
    spline.set_control_point(N - 3 + k, tail[static_cast<size_t>(k)]);
  }
}

Result<OptimizedSpline> BsplineOptimizer::optimize(const UniformBspline& initial,
                                                   const BoundaryState& start,
                                                   const BoundaryState& end,
                                                   const mapping::VoxelMap& map) const {
  for (const Vec3* v : {&start.position, &start.velocity, &start.acceleration, &end.position,
                        &end.velocity, &end.acceleration}) {
    if (!common::is_finite(*v)) return Error{"optimiser: start or end state is not finite"};
  }
  const int N = initial.num_control_points();
  const int n = initial.num_intervals();
  if (n < 4) return Error{"optimiser: need >= 4 knot intervals, got " + std::to_string(n)};
  // Free variables: P_3..P_{N-4} (in place in x), the end point E and dt.
  std::vector<double> x(static_cast<size_t>(3 * N));
  for (int i = 0; i < N; ++i) {
    for (int d = 0; d < 3; ++d) {
      x[static_cast<size_t>(3 * i + d)] = initial.control_points()[static_cast<size_t>(i)][d];
    }
  }
  const Vec3 e0 = initial.position(initial.duration_s());
  double E[3] = {e0.x(), e0.y(), e0.z()};
  double dt = std::clamp(initial.knot_span_s(), config_.min_knot_span_s, config_.max_knot_span_s);
  internal::BoundaryModel<3> model;
  model.start_p = start.position;
  model.start_v = start.velocity;
  model.start_a = start.acceleration;
  model.end_v = end.velocity;
  model.end_a = end.acceleration;
  model.num_points = N;

  const internal::ClearanceField field(map, config_.unknown_is_obstacle);
  ceres::Problem problem;
  auto add = [&](ceres::CostFunction* inner, std::vector<int> points, bool uses_dt) {
    auto* cost =
        new internal::MappedCost<3>(inner, std::move(points), uses_dt, &model, x.data(), E, &dt);
    problem.AddResidualBlock(cost, nullptr, cost->parameter_blocks());
  };
  for (int i = 0; i + 3 < N; ++i) {
    add(new internal::SmoothnessCost<3>(config_.smoothness_weight), {i, i + 1, i + 2, i + 3},
        false);
  }
  if (config_.clearance_weight > 0.0) {
    for (int i = 3; i < N; ++i) {
      add(new internal::ClearanceCost(&field, config_.clearance_m, config_.clearance_weight), {i},
          false);
    }
  }
  if (config_.feasibility_weight > 0.0) {
    for (int i = 2; i + 1 < N; ++i) {
      add(new internal::VelocityLimitCost<3>(limits_.max_velocity_m_s, config_.feasibility_weight),
          {i, i + 1}, true);
    }
    for (int i = 1; i + 2 < N; ++i) {
      add(new internal::AccelerationLimitCost<3>(limits_.max_acceleration_m_s2,
                                                 config_.feasibility_weight),
          {i, i + 1, i + 2}, true);
    }
  }
  problem.AddResidualBlock(new internal::PointTargetCost<3>(end.position, config_.end_weight),
                           nullptr, E);
  if (config_.min_time_weight > 0.0) {
    problem.AddResidualBlock(new internal::TimeCost(n, config_.min_time_weight), nullptr, &dt);
    problem.SetParameterLowerBound(&dt, 0, config_.min_knot_span_s);
    problem.SetParameterUpperBound(&dt, 0, config_.max_knot_span_s);
  } else if (problem.HasParameterBlock(&dt)) {
    problem.SetParameterBlockConstant(&dt);
  }

  ceres::Solver::Options options;
  options.minimizer_type = ceres::TRUST_REGION;
  options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  options.linear_solver_type = ceres::DENSE_QR;
  options.num_threads = 1;
  options.max_num_iterations = config_.max_num_iterations;
  options.max_solver_time_in_seconds = config_.max_solve_time_s.value_or(1e9);
  options.logging_type = ceres::SILENT;
  options.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    return Error{"optimiser: Ceres failed: " + summary.message};
  }
  for (int i = 3; i < N - 3; ++i) {
    for (int d = 0; d < 3; ++d) {
      if (!std::isfinite(x[static_cast<size_t>(3 * i + d)])) {
        return Error{"optimiser: non-finite solution"};
      }
    }
  }
  if (!std::isfinite(dt) || !std::isfinite(E[0]) || !std::isfinite(E[1]) || !std::isfinite(E[2])) {
    return Error{"optimiser: non-finite solution"};
  }
  std::vector<Vec3> points(static_cast<size_t>(N), Vec3::Zero());
  for (int i = 3; i < N - 3; ++i)
    points[static_cast<size_t>(i)] =
        Vec3(x[static_cast<size_t>(3 * i)], x[static_cast<size_t>(3 * i + 1)],
             x[static_cast<size_t>(3 * i + 2)]);
  // The eliminated boundary points, from the model (exactly as the optimiser saw them).
  BoundaryState end_state;
  end_state.position = Vec3(E[0], E[1], E[2]);
  end_state.velocity = end.velocity;
  end_state.acceleration = end.acceleration;
  const std::array<Vec3, 3> head =
      boundary_control_points(start.position, start.velocity, start.acceleration, dt);
  const std::array<Vec3, 3> tail =
      boundary_control_points(end_state.position, end.velocity, end.acceleration, dt);
  for (int k = 0; k < 3; ++k) {
    points[static_cast<size_t>(k)] = head[static_cast<size_t>(k)];
    points[static_cast<size_t>(N - 3 + k)] = tail[static_cast<size_t>(k)];
  }
  Result<UniformBspline> spline = UniformBspline::create(std::move(points), dt);
  if (!spline.ok()) return Error{"optimiser: " + spline.error().message};

  OptimizerStats stats;
  // summary.iterations holds iteration 0 (the initial point) too.
  stats.iterations = std::max(0, static_cast<int>(summary.iterations.size()) - 1);
  stats.initial_cost = summary.initial_cost;
  stats.final_cost = summary.final_cost;
  stats.termination = std::string(ceres::TerminationTypeToString(summary.termination_type)) + ": " +
                      summary.message;
  stats.solve_time_s = summary.total_time_in_seconds;
  return OptimizedSpline{std::move(spline).value(), std::move(stats)};
}

}  // namespace sage::trajectory
