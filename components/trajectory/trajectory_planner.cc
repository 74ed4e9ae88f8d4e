#include "components/trajectory/trajectory_planner.h"

#include "components/common/config.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

namespace sage::trajectory {

using common::Error;
using common::Result;
using common::Vec3;

void declare_config(TrajectoryPlannerConfig& c, common::ConfigDeclarer& d) {
  d.name("TrajectoryPlannerConfig");
  d.nested("limits", c.limits);
  d.nested("initial", c.initial);
  d.nested("optimizer", c.optimizer);
  d.nested("yaw", c.yaw);
  d.nested("collision", c.collision);
  d.field("optimize", c.optimize);
  d.field("feasibility_tolerance", c.feasibility_tolerance, "fraction").in_range(0.0, 1.0);
  d.field("max_retime_iterations", c.max_retime_iterations, "iterations").in_range(0, 20);
  d.field("stop_hold_s", c.stop_hold_s, "s").greater_than(0.0);
}

std::string_view to_string(PlanStatus s) {
  switch (s) {
    case PlanStatus::kOptimized:
      return "optimized";
    case PlanStatus::kInitial:
      return "initial";
    case PlanStatus::kStop:
      return "stop";
  }
  return "?";
}

PolyTrajectory make_stop_trajectory(const BoundaryState& start, double yaw_rad,
                                    double max_deceleration_m_s2, double hold_s, common::Time t0,
                                    uint32_t id) {
  PolyTrajectory traj;
  traj.t0 = t0;
  traj.id = id;
  const Vec3 p = start.position;
  const Vec3 v = start.velocity;
  const double speed = v.norm();
  Vec3 stop = p;
  if (speed >= 1e-6) {
    const double t_stop = speed / max_deceleration_m_s2;
    const Vec3 c2 = -0.5 * max_deceleration_m_s2 * v / speed;
    PolySegment brake;
    brake.duration_s = t_stop;
    brake.cx = {p.x(), v.x(), c2.x()};
    brake.cy = {p.y(), v.y(), c2.y()};
    brake.cz = {p.z(), v.z(), c2.z()};
    brake.cyaw = {yaw_rad};
    stop = p + v * t_stop + c2 * t_stop * t_stop;
    traj.segments.push_back(std::move(brake));
  }
  PolySegment hold;
  hold.duration_s = hold_s;
  hold.cx = {stop.x()};
  hold.cy = {stop.y()};
  hold.cz = {stop.z()};
  hold.cyaw = {yaw_rad};
  traj.segments.push_back(std::move(hold));
  return traj;
}

Result<TrajectoryPlanner> TrajectoryPlanner::create(const TrajectoryPlannerConfig& config) {
  if (common::Status s = common::validate(config); !s.ok()) {
    return Error{"TrajectoryPlannerConfig: " + s.error().message};
  }
  Result<InitialSplineBuilder> b = InitialSplineBuilder::create(config.initial, config.limits);
  if (!b.ok()) return b.error();
  Result<BsplineOptimizer> o = BsplineOptimizer::create(config.optimizer, config.limits);
  if (!o.ok()) return o.error();
  Result<YawOptimizer> y = YawOptimizer::create(config.yaw, config.limits);
  if (!y.ok()) return y.error();
  return TrajectoryPlanner(config, std::move(b).value(), std::move(o).value(),
                           std::move(y).value());
}

namespace {

// v with `precision` decimals.
std::string num(double v, int precision) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", precision, v);
  return buf;
}

// Total unwrapped turn start -> waypoints -> goal.
double total_turn(const PlanRequest& req) {
  double ref = req.start_yaw_rad;
  double total = 0.0;
  std::vector<YawWaypoint> wps = req.yaw_waypoints;
  std::stable_sort(wps.begin(), wps.end(),
                   [](const YawWaypoint& a, const YawWaypoint& b) { return a.time_s < b.time_s; });
  for (const YawWaypoint& w : wps) {
    const double y = unwrap_near(w.yaw_rad, ref);
    total += std::abs(y - ref);
    ref = y;
  }
  return total + std::abs(unwrap_near(req.goal_yaw_rad, ref) - ref);
}

}  // namespace

CandidateReport TrajectoryPlanner::finish(UniformBspline spline, const BoundaryState& end,
                                          const PlanRequest& req, const mapping::VoxelMap& map,
                                          std::optional<UniformBspline>& pos_out,
                                          std::optional<UniformBspline1d>& yaw_out,
                                          PolyTrajectory& traj_out) const {
  CandidateReport rep;
  rep.attempted = true;
  auto retime = [&](double s) {
    spline.set_knot_span_s(spline.knot_span_s() * s);
    project_boundaries(spline, req.start, end.velocity, end.acceleration);
    rep.time_scale *= s;
  };
  // The turn may need more time than the flight.
  const double t_yaw = yaw_.min_duration_s(total_turn(req));
  if (spline.duration_s() < t_yaw) retime(t_yaw / spline.duration_s());

  std::optional<UniformBspline1d> yaw;
  for (int it = 0;; ++it) {
    Result<YawPlan> yp = yaw_.optimize(req.start_yaw_rad, req.start_yaw_rate_rad_s,
                                       req.goal_yaw_rad, spline.duration_s(), req.yaw_waypoints);
    if (!yp.ok()) {
      rep.failure = yp.error().message;
      return rep;
    }
    yaw = std::move(yp->spline);
    // The start state is kept exactly and re-timing cannot change it: the limits checked are
    // never below what the start state already has (e.g. a replan during braking).
    DynamicLimits lim = config_.limits;
    lim.max_velocity_m_s = std::max(lim.max_velocity_m_s, req.start.velocity.norm());
    lim.max_acceleration_m_s2 = std::max(lim.max_acceleration_m_s2, req.start.acceleration.norm());
    lim.max_yaw_rate_deg_s =
        std::max(lim.max_yaw_rate_deg_s, std::abs(req.start_yaw_rate_rad_s) * 180.0 / common::kPi);
    rep.feasibility = check_feasibility(spline, &*yaw, lim, config_.feasibility_tolerance);
    if (rep.feasibility.feasible) break;
    if (it >= config_.max_retime_iterations) {
      rep.failure = "infeasible after re-timing x" + num(rep.time_scale, 3) + ": max |v| " +
                    num(rep.feasibility.max_velocity_m_s, 2) + " m/s, |a| " +
                    num(rep.feasibility.max_acceleration_m_s2, 2) + " m/s^2, yaw rate " +
                    num(rep.feasibility.max_yaw_rate_rad_s * 180.0 / common::kPi, 1) + " deg/s";
      return rep;
    }
    // Aim slightly inside the limits: the boundary projection moves the polygon a little.
    retime(rep.feasibility.time_scale * (1.0 + 0.5 * config_.feasibility_tolerance));
  }
  std::vector<PolyTrajectory> chunks = to_poly_trajectories(spline, *yaw, req.t0, req.id);
  PolyTrajectory traj = std::move(chunks.front());
  if (common::Status s = traj.validate(); !s.ok()) {
    rep.failure = "conversion: " + s.error().message;
    return rep;
  }
  rep.collision = check_collision(traj, map, config_.collision);
  if (rep.collision.collides) {
    rep.failure = "collision check: " + rep.collision.describe();
    return rep;
  }
  rep.accepted = true;
  pos_out = std::move(spline);
  yaw_out = std::move(yaw);
  traj_out = std::move(traj);
  return rep;
}

Result<PlanResult> TrajectoryPlanner::plan(const PlanRequest& req,
                                           const mapping::VoxelMap& map) const {
  if (!common::is_finite(req.start.position) || !common::is_finite(req.start.velocity) ||
      !common::is_finite(req.start.acceleration)) {
    return Error{"plan: start state is not finite"};
  }
  if (!std::isfinite(req.start_yaw_rad) || !std::isfinite(req.start_yaw_rate_rad_s)) {
    return Error{"plan: start yaw is not finite"};
  }
  if (!std::isfinite(req.goal_yaw_rad)) return Error{"plan: goal yaw is not finite"};
  if (req.path.empty()) return Error{"plan: empty path (no goal)"};
  if (!common::is_finite(req.path.back())) return Error{"plan: goal is not finite"};
  for (size_t i = 0; i < req.path.size(); ++i) {
    if (!common::is_finite(req.path[i])) {
      return Error{"plan: path waypoint " + std::to_string(i) + " is not finite"};
    }
  }
  if (!common::is_finite(req.end_velocity) || !common::is_finite(req.end_acceleration)) {
    return Error{"plan: end velocity / acceleration is not finite"};
  }
  for (const YawWaypoint& w : req.yaw_waypoints) {
    if (!std::isfinite(w.time_s) || !std::isfinite(w.yaw_rad)) {
      return Error{"plan: yaw waypoint is not finite"};
    }
  }

  PlanResult out;
  std::string why;
  Result<InitialSpline> init =
      builder_.build(req.start, req.path, req.end_velocity, req.end_acceleration);
  if (init.ok()) {
    out.path_length_m = init->path_length_m;
    out.truncated = init->truncated;
    if (config_.optimize) {
      Result<OptimizedSpline> opt = optimizer_.optimize(init->spline, req.start, init->end, map);
      out.optimized.attempted = true;
      if (!opt.ok()) {
        out.optimized.failure = opt.error().message;
      } else {
        out.optimizer = opt->stats;
        out.optimized = finish(std::move(opt->spline), init->end, req, map, out.position, out.yaw,
                               out.trajectory);
        if (out.optimized.accepted) {
          out.status = PlanStatus::kOptimized;
          out.reason = "optimised spline accepted";
          if (out.optimized.time_scale != 1.0) {
            out.reason += " (re-timed x" + num(out.optimized.time_scale, 3) + ")";
          }
          return out;
        }
      }
      why = "optimised spline rejected: " + out.optimized.failure + "; ";
    }
    out.initial = finish(init->spline, init->end, req, map, out.position, out.yaw, out.trajectory);
    if (out.initial.accepted) {
      out.status = PlanStatus::kInitial;
      out.reason = why + "initial spline accepted";
      if (out.initial.time_scale != 1.0)
        out.reason += " (re-timed x" + num(out.initial.time_scale, 3) + ")";
      return out;
    }
    why += "initial spline rejected: " + out.initial.failure + "; ";
  } else {
    why = "no initial spline: " + init.error().message + "; ";
  }
  out.status = PlanStatus::kStop;
  out.position.reset();
  out.yaw.reset();
  out.trajectory =
      make_stop_trajectory(req.start, req.start_yaw_rad, config_.limits.max_acceleration_m_s2,
                           config_.stop_hold_s, req.t0, req.id);
  out.stop_collision = check_collision(out.trajectory, map, config_.collision);
  out.reason = why + "braking to a stop";
  if (out.stop_collision.collides) {
    out.reason +=
        " (the stop trajectory also fails the check: " + out.stop_collision.describe() + ")";
  }
  return out;
}

}  // namespace sage::trajectory
