#include "components/trajectory/yaw_optimizer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include <ceres/ceres.h>

#include "components/common/config.h"
#include "components/common/geometry.h"
#include "components/trajectory/bspline_cost_terms.h"

namespace sage::trajectory {

using common::Error;
using common::Result;
using Vec1 = Eigen::Matrix<double, 1, 1>;

void declare_config(YawOptimizerConfig& c, common::ConfigDeclarer& d) {
  d.name("YawOptimizerConfig");
  d.field("num_intervals", c.num_intervals, "intervals").in_range(4, 100);
  d.field("smoothness_weight", c.smoothness_weight).at_least(0.0);
  d.field("waypoint_weight", c.waypoint_weight).greater_than(0.0);
  d.field("rate_weight", c.rate_weight).at_least(0.0);
  d.field("max_num_iterations", c.max_num_iterations, "iterations").in_range(0, 10000);
  d.field("max_solve_time_s", c.max_solve_time_s, "s").greater_than(0.0);
}

double unwrap_near(double yaw_rad, double reference_rad) {
  return reference_rad + common::wrap_angle(yaw_rad - reference_rad);
}

Result<YawOptimizer> YawOptimizer::create(const YawOptimizerConfig& config,
                                          const DynamicLimits& limits) {
  if (common::Status s = common::validate(config); !s.ok()) {
    return Error{"YawOptimizerConfig: " + s.error().message};
  }
  if (common::Status s = common::validate(limits); !s.ok()) {
    return Error{"DynamicLimits: " + s.error().message};
  }
  return YawOptimizer(config, limits);
}

double YawOptimizer::min_duration_s(double delta_yaw_rad) const {
  return 1.5 * std::abs(delta_yaw_rad) / limits_.max_yaw_rate_rad_s();
}

Result<YawPlan> YawOptimizer::optimize(double start_yaw_rad, double start_rate_rad_s,
                                       double goal_yaw_rad, double duration_s,
                                       const std::vector<YawWaypoint>& waypoints) const {
  if (!std::isfinite(start_yaw_rad) || !std::isfinite(start_rate_rad_s) ||
      !std::isfinite(goal_yaw_rad)) {
    return Error{"yaw: start or goal yaw is not finite"};
  }
  if (!std::isfinite(duration_s) || duration_s <= 0.0) {
    return Error{"yaw: duration must be finite and > 0"};
  }
  std::vector<YawWaypoint> wps;
  for (const YawWaypoint& w : waypoints) {
    if (!std::isfinite(w.time_s) || !std::isfinite(w.yaw_rad)) {
      return Error{"yaw: waypoint is not finite"};
    }
    if (w.time_s > 0.0 && w.time_s < duration_s) wps.push_back(w);
  }
  std::stable_sort(wps.begin(), wps.end(),
                   [](const YawWaypoint& a, const YawWaypoint& b) { return a.time_s < b.time_s; });
  double ref = start_yaw_rad;
  for (YawWaypoint& w : wps) {
    w.yaw_rad = unwrap_near(w.yaw_rad, ref);
    ref = w.yaw_rad;
  }
  const double goal = unwrap_near(goal_yaw_rad, ref);

  const int n = config_.num_intervals;
  const int N = n + 3;
  double dt = duration_s / n;
  // Initial guess: piecewise-linear through start, waypoints and goal.
  std::vector<double> x(static_cast<size_t>(N));
  auto guess = [&](double t) {
    double t0 = 0.0, y0 = start_yaw_rad;
    for (const YawWaypoint& w : wps) {
      if (t <= w.time_s) return y0 + (w.yaw_rad - y0) * (t - t0) / (w.time_s - t0);
      t0 = w.time_s;
      y0 = w.yaw_rad;
    }
    return y0 + (goal - y0) * std::clamp((t - t0) / (duration_s - t0), 0.0, 1.0);
  };
  for (int i = 0; i < N; ++i)
    x[static_cast<size_t>(i)] = guess(std::clamp((i - 1) * dt, 0.0, duration_s));

  internal::BoundaryModel<1> model;
  model.start_p = Vec1(start_yaw_rad);
  model.start_v = Vec1(start_rate_rad_s);
  model.start_a = Vec1::Zero();
  model.end_v = Vec1::Zero();
  model.end_a = Vec1::Zero();
  model.num_points = N;
  double E = x.back();
  ceres::Problem problem;
  auto add = [&](ceres::CostFunction* inner, std::vector<int> points, bool uses_dt) {
    auto* cost =
        new internal::MappedCost<1>(inner, std::move(points), uses_dt, &model, x.data(), &E, &dt);
    problem.AddResidualBlock(cost, nullptr, cost->parameter_blocks());
  };
  for (int i = 0; i + 3 < N; ++i) {
    add(new internal::SmoothnessCost<1>(config_.smoothness_weight), {i, i + 1, i + 2, i + 3},
        false);
  }
  for (const YawWaypoint& w : wps) {
    const double s = std::min(w.time_s / dt, static_cast<double>(n));
    const int i = std::min(static_cast<int>(std::floor(s)), n - 1);
    add(new internal::SplinePointCost(internal::cubic_bspline_basis(s - i), w.yaw_rad,
                                      config_.waypoint_weight),
        {i, i + 1, i + 2, i + 3}, false);
  }
  problem.AddResidualBlock(new internal::PointTargetCost<1>(Vec1(goal), config_.waypoint_weight),
                           nullptr, &E);
  if (config_.rate_weight > 0.0) {
    for (int i = 2; i + 1 < N; ++i) {
      add(new internal::VelocityLimitCost<1>(limits_.max_yaw_rate_rad_s(), config_.rate_weight),
          {i, i + 1}, true);
    }
  }
  problem.SetParameterBlockConstant(&dt);

  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.num_threads = 1;
  options.max_num_iterations = config_.max_num_iterations;
  options.max_solver_time_in_seconds = config_.max_solve_time_s.value_or(1e9);
  options.logging_type = ceres::SILENT;
  const Vec1 zero = Vec1::Zero();
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (!summary.IsSolutionUsable()) return Error{"yaw: Ceres failed: " + summary.message};

  if (!std::isfinite(E)) return Error{"yaw: non-finite solution"};
  const std::array<Vec1, 3> head =
      boundary_control_points(Vec1(start_yaw_rad), Vec1(start_rate_rad_s), zero, dt);
  std::vector<Vec1> points(static_cast<size_t>(N));
  for (int i = 0; i < N; ++i) {
    points[static_cast<size_t>(i)] =
        i < 3 ? head[static_cast<size_t>(i)] : Vec1(i >= N - 3 ? E : x[static_cast<size_t>(i)]);
  }
  Result<UniformBspline1d> spline = UniformBspline1d::create(std::move(points), dt);
  if (!spline.ok()) return Error{"yaw: " + spline.error().message};
  return YawPlan{std::move(spline).value(), goal,
                 std::max(0, static_cast<int>(summary.iterations.size()) - 1)};
}

}  // namespace sage::trajectory
