#include "components/ftu/planner.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "components/common/config.h"

namespace sage::ftu {

namespace {
constexpr double kMinMove_m = 0.3;  // a sampled goal nearer than this to the robot is none
}  // namespace

void declare_config(FtuConfig& c, common::ConfigDeclarer& d) {
  d.name("FtuConfig");
  d.nested("gains", c.gains);
  d.nested("sampler", c.sampler);
  d.nested("objects", c.objects);
  d.nested("astar", c.astar);
  d.field("path_clearance_m", c.path_clearance_m, "m").in_range(0.0, 2.0);
  d.field("min_path_clearance_m", c.min_path_clearance_m, "m").in_range(0.0, 2.0);
  d.check(c.min_path_clearance_m <= c.path_clearance_m,
          "min_path_clearance_m must be <= path_clearance_m");
  d.field("rejected_goal_radius_m", c.rejected_goal_radius_m, "m").in_range(0.0, 10.0);
  d.field("rejected_goal_iterations", c.rejected_goal_iterations).in_range(0, 100000);
  d.field("partial_step_m", c.partial_step_m, "m").in_range(0.05, 2.0);
  d.field("pose_history_cell_m", c.pose_history_cell_m, "m").in_range(0.05, 10.0);
  d.field("goal_tolerance_xy_m", c.goal_tolerance_xy_m, "m").in_range(0.01, 5.0);
  d.field("goal_tolerance_z_m", c.goal_tolerance_z_m, "m").in_range(0.01, 5.0);
  d.field("goal_tolerance_yaw_deg", c.goal_tolerance_yaw_deg, "deg").in_range(0.1, 180.0);
  d.field("settle_timeout_s", c.settle_timeout_s, "s").in_range(0.0, 60.0);
  d.field("classes", c.classes).non_empty();
  d.field("min_confidence", c.min_confidence).in_range(0.0, 1.0);
  d.field("min_mask_fraction", c.min_mask_fraction).in_range(0.0, 1.0);
  d.field("seed", c.seed);
}

common::Status check_query(const FtuConfig& c, const std::string& query) {
  if (std::find(c.classes.begin(), c.classes.end(), query) != c.classes.end()) return {};
  std::string list;
  for (const auto& k : c.classes) list += (list.empty() ? "" : ", ") + k;
  return common::Error{"ftu is closed-set: '" + query + "' is not one of its detector's classes (" +
                       list + ")"};
}

common::Result<FtuPlanner> FtuPlanner::create(const FtuConfig& config, const common::Clock& clock) {
  if (auto s = common::validate(config); !s.ok()) return s.error();
  auto a = planning::VoxelAstar::create(config.astar, &clock);
  if (!a.ok()) return a.error();
  return FtuPlanner(config, std::move(*a));
}

void FtuPlanner::reject_goal(const Eigen::Vector3d& goal_m) {
  if (config_.rejected_goal_iterations <= 0) return;
  // iteration_ counts the plans made so far; the next plan() is iteration_ + 1.
  rejected_.push_back({goal_m, iteration_ + 1 + config_.rejected_goal_iterations});
}

bool FtuPlanner::is_rejected(const Eigen::Vector3d& goal_m) const {
  return std::any_of(rejected_.begin(), rejected_.end(), [&](const Rejected& r) {
    return (r.goal_m - goal_m).norm() <= config_.rejected_goal_radius_m;
  });
}

common::Result<FtuIteration> FtuPlanner::plan(
    const mapping::VoxelMap& map, const std::vector<const planning::Frontier*>& frontiers,
    const ObjectMap& objects, const PoseHistory& history, const Eigen::Vector3d& robot_m,
    double robot_yaw_rad, double hfov_rad, double vfov_rad) {
  FtuIteration out;
  ++iteration_;
  std::erase_if(rejected_, [&](const Rejected& r) { return iteration_ >= r.until_iteration; });
  std::vector<Candidate> fpool, opool;
  int frontiers_left = 0;  // with or without a viewpoint (a dormant one may get one)
  for (const planning::Frontier* f : frontiers) {
    if (f->tiny) continue;
    ++frontiers_left;
    if (f->dormant || f->viewpoints.empty()) continue;
    fpool.push_back(
        {CandidateKind::kFrontier, static_cast<uint64_t>(f->id), f->viewpoints.front().position_m});
  }
  for (const ObjectInstance* o : objects.unfinished()) {
    opool.push_back({CandidateKind::kObject, o->id, o->centroid_m});
  }
  out.frontier_samples = static_cast<int>(fpool.size());
  out.unfinished_objects = static_cast<int>(opool.size());
  out.frontiers_left = frontiers_left;
  if (frontiers_left == 0 && opool.empty()) {
    out.finished = true;
    out.message = "no frontier left and every object finished";
    return out;
  }
  const double half = 0.5 * map.resolution_m();
  const Eigen::Vector3d lo = map.origin_m().array() + half;
  const Eigen::Vector3d hi =
      (map.origin_m() + map.dims().cast<double>() * map.resolution_m()).array() - half;
  const auto candidates = sample_candidates(
      robot_m, std::move(fpool), std::move(opool), lo, hi,
      [&](const Eigen::Vector3d& p) { return history.masked_share(p); }, config_.sampler, rng_);
  out.candidates = static_cast<int>(candidates.size());
  auto free_with_clearance = [&](const Eigen::Vector3d& p) {
    if (map.state_at(p) != mapping::VoxelState::kFree) return false;
    const auto d = map.distance(p);
    return d && *d >= config_.min_path_clearance_m;
  };
  auto search = [&](const Eigen::Vector3d& goal) -> common::Result<planning::AstarResult> {
    planning::AstarRequest rq;
    rq.start_m = robot_m;
    rq.goal_m = goal;
    rq.mode = planning::Traversable::kFree;
    common::Result<planning::AstarResult> r = common::Error{"unset"};
    for (double clearance : {config_.path_clearance_m, config_.min_path_clearance_m}) {
      rq.min_clearance_m.reset();
      if (clearance > 0) rq.min_clearance_m = clearance;
      r = astar_.search(map, rq);
      if (!r.ok()) return r.error();
      if (r->found()) {
        r->path = planning::shorten_path(map, r->path, rq);
        return r;
      }
      if (config_.min_path_clearance_m == config_.path_clearance_m) break;
    }
    return r;
  };
  for (const Candidate& c : candidates) {
    FtuChoice ch;
    ch.candidate = c;
    if (c.kind == CandidateKind::kCurrent) {
      ch.goal_m = robot_m;
      ch.path = {robot_m, robot_m};
    } else {
      // The candidate, or (partial path) the nearest point towards the robot that is free
      // with clearance and reachable.
      const Eigen::Vector3d back = robot_m - c.position_m;
      const double dist = back.norm();
      bool found = false;
      for (double s = 0.0; s <= dist && !found; s += config_.partial_step_m) {
        const Eigen::Vector3d goal =
            dist > 0 ? Eigen::Vector3d(c.position_m + back * (s / dist)) : c.position_m;
        // A goal at the robot is no move (candidate 0 is the turn in place).
        if ((goal - robot_m).norm() < kMinMove_m) break;
        if (!free_with_clearance(goal)) continue;
        if (is_rejected(goal)) break;  // not flyable a moment ago (reject_goal)
        auto r = search(goal);
        if (!r.ok()) return r.error();
        if (!r->found()) break;  // the line back is free space: a nearer point will not do better
        ch.path = std::move(r->path);
        ch.goal_m = goal;
        ch.partial = s > 0.0;
        found = true;
      }
      if (!found) continue;
    }
    ++out.reachable;
    ch.path_length_m = planning::polyline_length_m(ch.path);
    const auto img = cast_ray_image(map, objects, ch.goal_m, vfov_rad, history.mask_at(ch.goal_m),
                                    config_.gains);
    const auto yaw = best_yaw(img, hfov_rad);
    ch.yaw_rad = yaw.yaw_rad;
    ch.gain = yaw.gain;
    const double dyaw = std::remainder(yaw.yaw_rad - robot_yaw_rad, 2.0 * std::numbers::pi);
    if (c.kind == CandidateKind::kCurrent &&
        std::abs(dyaw) * 180.0 / std::numbers::pi <= config_.goal_tolerance_yaw_deg) {
      continue;  // neither moves nor turns
    }
    ch.time_s = travel_time_s(ch.path_length_m, dyaw, config_.gains);
    ch.utility = utility(ch.gain, ch.path_length_m, dyaw, config_.gains);
    if (!out.choice || ch.utility > out.choice->utility) out.choice = std::move(ch);
  }
  if (!out.choice || !(out.choice->gain > 0.0)) {
    out.choice.reset();
    out.message = "no candidate with a gain (" + std::to_string(out.reachable) + " of " +
                  std::to_string(out.candidates) + " reachable)";
  }
  return out;
}

}  // namespace sage::ftu
