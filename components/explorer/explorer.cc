#include "components/explorer/explorer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "components/codec/image_codec.h"
#include "components/common/bytes.h"
#include "components/common/config.h"
#include "components/common/geometry.h"
#include "components/mapping/octomap_io.h"
#include "components/trajectory/keep_out.h"

namespace sage::explorer {

using common::Error;
using common::Result;
using common::Status;
using common::Time;

namespace {

double ms_since(Time t0) { return (common::WallClock::steady_now() - t0).milliseconds(); }
}  // namespace

std::optional<std::string> unknown_near_end(const trajectory::PolyTrajectory& t,
                                            const mapping::VoxelMap& map, double length_m,
                                            double radius_m) {
  const double dt = 0.01;
  const double T = t.duration_s();
  const int n = static_cast<int>(std::ceil(radius_m / map.resolution_m()));
  double along = 0.0;
  Eigen::Vector3d prev = t.sample(t.t0 + common::Duration::from_seconds(T)).position;
  for (double s = T; s >= 0.0 && along <= length_m; s -= dt) {
    const Eigen::Vector3d p = t.sample(t.t0 + common::Duration::from_seconds(s)).position;
    along += (p - prev).norm();
    prev = p;
    const Eigen::Vector3i c = map.voxel_of(p);
    for (int dz = -n; dz <= n; ++dz) {
      for (int dy = -n; dy <= n; ++dy) {
        for (int dx = -n; dx <= n; ++dx) {
          const Eigen::Vector3i v = c + Eigen::Vector3i(dx, dy, dz);
          if (!map.is_in_box(v)) continue;
          // Voxels whose box comes within the radius (centre within r + half a diagonal).
          if ((map.center_of(v) - p).norm() > radius_m + 0.87 * map.resolution_m()) continue;
          if (map.state(v) == mapping::VoxelState::kUnknown) {
            char buf[160];
            std::snprintf(buf, sizeof(buf),
                          "approach through unknown space near (%.2f, %.2f, %.2f), %.2f m before "
                          "the end",
                          p.x(), p.y(), p.z(), along);
            return std::string(buf);
          }
        }
      }
    }
  }
  return std::nullopt;
}

ExplorerConfig without_wall_clock_caps(ExplorerConfig c) {
  c.trajectory.optimizer.max_solve_time_s.reset();
  c.trajectory.yaw.max_solve_time_s.reset();
  return c;
}

std::string_view to_string(State s) {
  switch (s) {
    case State::kIdle:
      return "IDLE";
    case State::kInit:
      return "INIT";
    case State::kWaitTrigger:
      return "WAIT_TRIGGER";
    case State::kPlanTraj:
      return "PLAN_TRAJ";
    case State::kExecTraj:
      return "EXEC_TRAJ";
    case State::kFinished:
      return "FINISHED";
    case State::kStopped:
      return "STOPPED";
    case State::kFailed:
      return "FAILED";
  }
  return "?";
}

void declare_config(ExplorerConfig& c, common::ConfigDeclarer& d) {
  d.name("ExplorerConfig");
  d.nested("map", c.map);
  d.nested("integrator", c.integrator);
  d.nested("poses", c.poses);
  d.nested("exploration", c.exploration);
  d.nested("trajectory", c.trajectory);
  d.field("replan_period_s", c.replan_period_s, "s").greater_than(0.0);
  d.field("frontier_change_fraction", c.frontier_change_fraction).in_range(0.0, 1.0);
  d.field("min_replan_interval_s", c.min_replan_interval_s, "s").at_least(0.0);
  d.field("end_margin_s", c.end_margin_s, "s").at_least(0.0);
  d.field("future_offset_fast_s", c.future_offset_fast_s, "s").at_least(0.0);
  d.field("future_offset_mid_s", c.future_offset_mid_s, "s").at_least(0.0);
  d.field("future_offset_slow_s", c.future_offset_slow_s, "s").at_least(0.0);
  d.field("fast_plan_ms", c.fast_plan_ms, "ms").greater_than(0.0);
  d.field("slow_plan_ms", c.slow_plan_ms, "ms").greater_than(0.0);
  d.field("retry_interval_s", c.retry_interval_s, "s").greater_than(0.0);
  d.field("max_consecutive_failures", c.max_consecutive_failures).at_least(1);
  d.field("start_free_radius_m", c.start_free_radius_m, "m").at_least(0.0);
  d.field("look_around_turns", c.look_around_turns).in_range(0, 16);
  d.field("escape_safety_radius_m", c.escape_safety_radius_m, "m").greater_than(0.0);
  d.check(c.escape_safety_radius_m <= c.trajectory.collision.safety_radius_m,
          "escape_safety_radius_m must be <= trajectory.collision.safety_radius_m");
  d.field("max_tracking_error_m", c.max_tracking_error_m, "m").greater_than(0.0);
  d.field("mission_time_limit_s", c.mission_time_limit_s, "s").at_least(0.0);
  d.field("return_margin", c.return_margin).in_range(1.0, 10.0);
  d.field("return_reserve_s", c.return_reserve_s, "s").in_range(0.0, 3600.0);
  d.field("return_check_interval_s", c.return_check_interval_s, "s").in_range(0.05, 60.0);
  d.field("home_tolerance_m", c.home_tolerance_m, "m").in_range(0.05, 5.0);
  d.field("home_path_clearance_m", c.home_path_clearance_m, "m").in_range(0.0, 2.0);
  d.field("search_min_normalized", c.search_min_normalized).in_range(0.0, 1.0);
  d.field("search_min_similarity", c.search_min_similarity).in_range(-1.0, 1.0);
  d.field("search_reach_m", c.search_reach_m, "m").in_range(0.1, 10.0);
  d.nested("semantics", c.semantics);
  d.nested("sage_policy", c.sage_policy);
  d.nested("semantics_policy", c.semantics_policy);
  d.nested("ftu", c.ftu);
  d.field("object_approach_known_free_m", c.object_approach_known_free_m, "m").in_range(0.0, 10.0);
  d.field("object_approach_defer_cycles", c.object_approach_defer_cycles).in_range(0, 1000);
  d.field("commit_to_object_goals", c.commit_to_object_goals);
  d.field("patch_window_s", c.patch_window_s, "s").in_range(0.0, 10.0);
  d.field("patch_max_motion_m", c.patch_max_motion_m, "m").at_least(0.0);
  d.field("patch_max_rotation_deg", c.patch_max_rotation_deg, "deg").in_range(0.0, 180.0);
  d.field("depth_history_frames", c.depth_history_frames, "frames").in_range(1, 300);
  d.field("found_color_frames", c.found_color_frames, "frames").in_range(0, 300);
  d.field("found_crop_pad", c.found_crop_pad, "1").in_range(0.0, 2.0);
  d.field("found_crop_min_px", c.found_crop_min_px, "px").in_range(1, 4096);
  d.field("found_jpeg_quality", c.found_jpeg_quality, "1").in_range(1, 100);
  d.field("color_camera_same_as_depth", c.color_camera_same_as_depth);
  d.field("color_camera_position_body_m", c.color_camera_position_body_m, "m")
      .in_range(-10.0, 10.0);
  d.field("color_camera_pitch_down_deg", c.color_camera_pitch_down_deg, "deg")
      .in_range(-90.0, 90.0);
  d.check(c.fast_plan_ms <= c.slow_plan_ms, "fast_plan_ms must be <= slow_plan_ms");
  d.check(c.map.esdf_max_distance_m >= c.trajectory.optimizer.clearance_m &&
              c.map.esdf_max_distance_m >= c.exploration.decomposition.free_clearance_m &&
              c.map.esdf_max_distance_m >= c.exploration.goal_clearance_m &&
              c.map.esdf_max_distance_m >= c.ftu.path_clearance_m &&
              c.map.esdf_max_distance_m >= c.home_path_clearance_m,
          "map.esdf_max_distance_m must cover every clearance the planner asks for "
          "(trajectory.optimizer.clearance_m, exploration.decomposition.free_clearance_m, "
          "exploration.goal_clearance_m, ftu.path_clearance_m, home_path_clearance_m)");
}

Result<Explorer> Explorer::create(const ExplorerConfig& config, const common::Clock& clock) {
  if (Status s = common::validate(config); !s.ok()) {
    return Error{"explorer config: " + s.error().message};
  }
  auto poses = mapping::PoseBuffer::create(config.poses);
  if (!poses.ok()) return poses.error();
  Explorer e(config, clock, std::move(*poses));
  if (!config.color_camera_same_as_depth) {
    e.T_body_color_ = common::T_body_optical(config.color_camera_position_body_m,
                                             config.color_camera_pitch_down_deg * M_PI / 180.0);
  }
  return e;
}

bool Explorer::running() const {
  return status_.state == State::kInit || status_.state == State::kWaitTrigger ||
         status_.state == State::kPlanTraj || status_.state == State::kExecTraj;
}

Status Explorer::start(const mission::MissionRequest& request,
                       std::unique_ptr<planning::CostPolicy> policy) {
  if (running()) return Error{"a mission is running ('" + status_.mission_id + "'); stop it first"};
  if (request.command != mission::Command::kStart) return Error{"not a START request"};
  if (auto s = mission::validate(request); !s.ok()) return s;
  const mission::TaskBox box =
      request.box.value_or(mission::TaskBox{config_.map.box_min_m, config_.map.box_max_m});
  if (!box.min_m.allFinite() || !box.max_m.allFinite() || box.empty()) {
    return Error{"task box must be finite with min < max on every axis"};
  }
  std::shared_ptr<semantics::SemanticPipeline> pipeline;
  const mission::Planner planner = request.planner;
  const bool paper = planner == mission::Planner::kSagePaper;
  if (mission::is_semantic(planner)) {
    auto p = semantics::SemanticPipeline::create(
        paper ? semantics::paper_faithful(config_.semantics) : config_.semantics);
    if (!p.ok()) return Error{"semantics: " + p.error().message};
    pipeline = std::move(*p);
  }
  std::unique_ptr<ftu::FtuPlanner> ftu_planner;
  std::unique_ptr<ftu::ObjectMap> ftu_objects;
  if (planner == mission::Planner::kFtu) {
    for (const auto& q : request.queries) {
      if (auto s = ftu::check_query(config_.ftu, q.text); !s.ok()) return s;
    }
    auto fp = ftu::FtuPlanner::create(config_.ftu, *clock_);
    if (!fp.ok()) return Error{"ftu: " + fp.error().message};
    auto om = ftu::ObjectMap::create(config_.ftu.objects);
    if (!om.ok()) return Error{"ftu: " + om.error().message};
    ftu_planner = std::make_unique<ftu::FtuPlanner>(std::move(*fp));
    ftu_objects = std::make_unique<ftu::ObjectMap>(std::move(*om));
  }
  if (!policy) {
    auto made = semantics::make_cost_policy(planner, pipeline, config_.semantics_policy,
                                            config_.sage_policy);
    if (!made.ok()) return Error{"policy: " + made.error().message};
    policy = std::move(*made);
  }
  mapping::VoxelMapConfig mc = config_.map;
  mc.box_min_m = box.min_m;
  mc.box_max_m = box.max_m;
  auto map = mapping::VoxelMap::create(mc);
  if (!map.ok()) return Error{"map: " + map.error().message};
  std::vector<Eigen::AlignedBox3d> zones;
  for (const auto& b : request.keep_out) zones.emplace_back(b.min_m, b.max_m);
  if (auto locked = map->set_keep_out(zones); !locked.ok()) {
    return Error{"keep-out: " + locked.error().message};
  }
  auto integ = mapping::DepthIntegrator::create(config_.integrator);
  if (!integ.ok()) return Error{"integrator: " + integ.error().message};
  auto mgr = planning::ExplorationManager::create(config_.exploration, *map, *clock_);
  if (!mgr.ok()) return Error{"exploration: " + mgr.error().message};
  auto tp = trajectory::TrajectoryPlanner::create(config_.trajectory);
  if (!tp.ok()) return Error{"trajectory: " + tp.error().message};
  auto escape_cfg = config_.trajectory;
  escape_cfg.collision.safety_radius_m = config_.escape_safety_radius_m;
  auto etp = trajectory::TrajectoryPlanner::create(escape_cfg);
  if (!etp.ok()) return Error{"trajectory: " + etp.error().message};
  map_ = std::make_unique<mapping::VoxelMap>(std::move(*map));
  integrator_ = std::make_unique<mapping::DepthIntegrator>(std::move(*integ));
  manager_ = std::make_unique<planning::ExplorationManager>(std::move(*mgr));
  planner_ = std::make_unique<trajectory::TrajectoryPlanner>(std::move(*tp));
  escape_planner_ = std::make_unique<trajectory::TrajectoryPlanner>(std::move(*etp));
  last_failed_frontier_ = planning::kNoFrontier;
  last_failed_tag_.reset();
  policy_ = std::move(policy);
  semantics_ = std::move(pipeline);
  keep_out_ = std::move(zones);
  home_m_.reset();
  home_astar_.reset();
  search_reached_.clear();
  found_.reset();
  color_frames_.clear();
  next_home_check_ = Time();
  if (request.time_budget_s > 0.0) {
    planning::VoxelAstarConfig ac;
    ac.grid_step_m = 0.2;  // as the goal paths
    auto a = planning::VoxelAstar::create(ac, clock_);
    if (!a.ok()) return Error{"time budget: " + a.error().message};
    home_astar_ = std::make_unique<planning::VoxelAstar>(std::move(*a));
  }
  ftu_planner_ = std::move(ftu_planner);
  ftu_objects_ = std::move(ftu_objects);
  ftu_history_.reset();  // built at the first depth frame (it needs the camera)
  ftu_turn_.reset();
  ftu_goal_object_.reset();
  last_depth_.reset();
  paper_ = paper;
  depth_history_.clear();
  reach_.clear();
  map_dirty_ = false;
  bubble_done_ = false;
  have_plan_ = false;
  failures_ = 0;
  trajectory_.reset();
  last_cycle_.reset();
  goal_frontiers_.clear();
  goal_tag_.reset();
  // The mission clock starts at the first step(): a START may arrive (stamped on another time
  // line, e.g. the operator's wall clock) before the first sensor input of a simulation.
  time_started_ = false;
  look_arounds_ = 0;
  blacklist_retried_ = false;
  status_ = ExplorerStatus{};
  status_.mission_id = request.mission_id;
  status_.planner = std::string(mission::to_string(planner));
  queries_ = request.queries;
  request_ = request;
  resumed_elapsed_s_ = 0.0;
  stale_.clear();
  refresh_query_status();
  status_.keep_out_boxes = static_cast<uint32_t>(keep_out_.size());
  status_.keep_out_voxels = map_->locked_voxel_count();
  status_.time_budget_s = request.time_budget_s;
  status_.mode = request.mode;
  status_.search_count = request.search_count;
  status_.state = State::kInit;
  status_.message = semantics_ ? "waiting for odometry, camera info, depth and the query embedding"
                               : "waiting for odometry, camera info and depth";
  return {};
}

Status Explorer::on_query_embedding(const clip::TextEmbedding& query) {
  if (!semantics_) return {};
  const auto it = std::find_if(queries_.begin(), queries_.end(),
                               [&](const mission::Query& q) { return q.text == query.text; });
  if (it == queries_.end()) {
    return Error{"an embedding for '" + query.text + "', which is not a query of the mission (" +
                 mission::query_label(queries_) + ")"};
  }
  if (auto s = semantics_->add_query(query, it->weight); !s.ok()) return s;
  stale_.erase(query.text);
  // After a SET_QUERY / REMOVE_QUERY: the queries the mission no longer has go (they steered
  // until this embedding arrived).
  std::vector<std::string> gone;
  for (const auto& q : semantics_->memory().queries()) {
    const bool wanted = std::any_of(queries_.begin(), queries_.end(),
                                    [&](const mission::Query& w) { return w.text == q.text; });
    if (!wanted) gone.push_back(q.text);
  }
  for (const std::string& t : gone) (void)semantics_->remove_query(t);
  refresh_query_status();
  return {};
}

std::vector<std::string> Explorer::pending_queries() const {
  std::vector<std::string> out;
  if (!semantics_ || !running()) return out;
  for (const auto& q : queries_) {
    if (stale_.count(q.text) != 0 || !semantics_->memory().query_index(q.text)) {
      out.push_back(q.text);
    }
  }
  return out;
}

common::Result<std::vector<std::string>> Explorer::change_queries(
    const mission::MissionRequest& r) {
  if (!running()) return Error{"no mission runs"};
  if (auto s = mission::validate(r); !s.ok()) return s.error();
  if (!semantics_ && !ftu_planner_) {
    return Error{"the " + status_.planner + " planner is query-agnostic"};
  }
  std::vector<mission::Query> next = queries_;
  std::vector<std::string> embed;
  switch (r.command) {
    case mission::Command::kSetQuery:
      next = r.queries;
      for (const auto& q : next) embed.push_back(q.text);  // every one anew (running max restarts)
      break;
    case mission::Command::kAddQuery:
      for (const auto& q : r.queries) {
        auto it = std::find_if(next.begin(), next.end(),
                               [&](const mission::Query& w) { return w.text == q.text; });
        if (it != next.end()) {
          it->weight = q.weight;  // a query it has: only the weight changes
        } else {
          next.push_back(q);
          embed.push_back(q.text);
        }
      }
      break;
    case mission::Command::kRemoveQuery:
      for (const auto& q : r.queries) {
        auto it = std::find_if(next.begin(), next.end(),
                               [&](const mission::Query& w) { return w.text == q.text; });
        if (it == next.end()) {
          return Error{"no query '" + q.text + "' (the mission's: " + mission::query_label(next) +
                       ")"};
        }
        next.erase(it);
      }
      break;
    default:
      return Error{"not a query command"};
  }
  if (next.empty()) {
    return Error{"a " + status_.planner +
                 " mission needs at least one query (SET_QUERY replaces them)"};
  }
  if (next.size() > mission::kMaxQueries) {
    return Error{"at most " + std::to_string(mission::kMaxQueries) + " queries"};
  }
  if (ftu_planner_) {
    for (const auto& q : next) {
      if (auto s = ftu::check_query(config_.ftu, q.text); !s.ok()) return s.error();
    }
    embed.clear();  // ftu: the detector's classes, nothing to embed
  }
  queries_ = std::move(next);
  if (semantics_) {
    if (r.command == mission::Command::kSetQuery) semantics_->forget_visits();
    for (const std::string& t : embed) stale_.insert(t);
    for (const auto& q : queries_) {
      if (semantics_->memory().query_index(q.text) && stale_.count(q.text) == 0) {
        (void)semantics_->set_weight(q.text, q.weight);
      }
    }
    if (r.command == mission::Command::kRemoveQuery) {
      for (const auto& q : r.queries) {
        if (semantics_->memory().query_index(q.text)) (void)semantics_->remove_query(q.text);
      }
    }
  }
  refresh_query_status();
  return embed;
}

void Explorer::refresh_query_status() {
  status_.query = mission::query_label(queries_);
  status_.queries.clear();
  for (const auto& q : queries_) {
    QueryStatus qs;
    qs.text = q.text;
    qs.weight = q.weight;
    if (semantics_) {
      const auto& mem = semantics_->memory();
      if (auto k = mem.query_index(q.text); k && stale_.count(q.text) == 0) {
        qs.embedded = true;
        qs.running_max = mem.running_max(*k);
        for (const auto& inst : mem.instances()) {
          qs.instances_above_gate +=
              *k < inst.normalized_similarities.size() && inst.normalized_similarities[*k] >= 0.5f;
        }
      }
    }
    if (auto f = search_found_.find(q.text); f != search_found_.end()) qs.search_found = f->second;
    status_.queries.push_back(std::move(qs));
  }
}

void Explorer::update_reach(const Eigen::Vector3d& p) {
  for (const auto& inst : semantics_->memory().instances()) {
    const double dist = distance_to_box(inst.box_m, p);
    InstanceReach& r = reach_[inst.id];
    r.within_1m = r.within_1m || dist <= 1.0;
    r.within_1_5m = r.within_1_5m || dist <= 1.5;
  }
}

Status Explorer::on_color_image(const common::Image& image) {
  if (!semantics_ || !running() || config_.found_color_frames == 0) return {};
  if (auto s = image.validate(); !s.ok()) return Error{"colour image: " + s.error().message};
  if (image.encoding != common::Encoding::kRgb8 && image.encoding != common::Encoding::kBgr8 &&
      image.encoding != common::Encoding::kMono8) {
    return Error{"colour image: encoding " + std::string(common::to_string(image.encoding)) +
                 " (rgb8, bgr8 or mono8 expected)"};
  }
  color_frames_.push_back(image);
  while (color_frames_.size() > static_cast<size_t>(config_.found_color_frames)) {
    color_frames_.pop_front();
  }
  return {};
}

void Explorer::attach_crop(FoundEvent& e) const {
  const common::Image* best = nullptr;
  double best_dt = 0.25;  // s: the frame the patches came from, or one this near it
  for (const auto& f : color_frames_) {
    const double dt = std::abs((f.stamp - e.seen).seconds());
    if (dt <= best_dt) {
      best_dt = dt;
      best = &f;
    }
  }
  if (best == nullptr) {
    e.no_crop = color_frames_.empty()
                    ? "no colour frame received"
                    : "no colour frame within 0.25 s of " + std::to_string(e.seen.seconds()) + " s";
    return;
  }
  const common::PinholeIntrinsics* K = color_K_ ? &*color_K_ : (K_ ? &*K_ : nullptr);
  if (K == nullptr || K->width != static_cast<int>(best->width) ||
      K->height != static_cast<int>(best->height)) {
    e.no_crop = "no colour camera info of the frame's size";
    return;
  }
  auto T_world_body = poses_.lookup(best->stamp);
  if (!T_world_body.ok()) {
    e.no_crop = "no pose at the colour frame: " + T_world_body.error().message;
    return;
  }
  const Eigen::Isometry3d T_body_color =
      config_.color_camera_same_as_depth ? integrator_->T_body_camera() : T_body_color_;
  const auto rect = box_in_image(e.box_m, *T_world_body * T_body_color, *K, config_.found_crop_pad,
                                 static_cast<uint32_t>(config_.found_crop_min_px));
  if (!rect) {
    e.no_crop = "the box is not in the colour frame";
    return;
  }
  auto patch = crop(*best, *rect);
  if (!patch.ok()) {
    e.no_crop = patch.error().message;
    return;
  }
  auto jpeg = codec::encode(*patch, codec::ImageFormat::kJpeg, config_.found_jpeg_quality);
  if (!jpeg.ok()) {
    e.no_crop = "JPEG: " + jpeg.error().message;
    return;
  }
  e.crop_jpeg = std::move(*jpeg);
  e.crop_width = rect->width;
  e.crop_height = rect->height;
}

Status Explorer::on_color_camera_info(const common::PinholeIntrinsics& K) {
  if (auto s = K.validate(); !s.ok()) return Error{"colour camera: " + s.error().message};
  color_K_ = K;
  return {};
}

std::optional<semantics::DepthFrame> Explorer::frame_for_color(
    Time stamp, std::pair<std::string, std::string>& why) const {
  // The body pose when the colour frame was taken.
  auto T_world_body_color = poses_.lookup(stamp);
  if (!T_world_body_color.ok()) {
    why = {"no pose at the colour stamp",
           std::to_string(stamp.seconds()) + " s: " + T_world_body_color.error().message};
    return std::nullopt;
  }
  // The integrated depth frames within the window, nearest first; the first within the
  // motion limit.
  std::vector<std::pair<double, size_t>> near;
  for (size_t i = 0; i < depth_history_.size(); ++i) {
    const double dt = std::abs((depth_history_[i].first - stamp).seconds());
    if (dt <= config_.patch_window_s) near.push_back({dt, i});
  }
  if (near.empty()) {
    why = {"no depth frame in the window",
           "none integrated within " + std::to_string(config_.patch_window_s) +
               " s of the patches' stamp " + std::to_string(stamp.seconds()) + " s"};
    return std::nullopt;
  }
  std::stable_sort(near.begin(), near.end());
  const std::pair<Time, common::Image>* best = nullptr;
  Eigen::Isometry3d T_world_body_depth = Eigen::Isometry3d::Identity();
  double nearest_motion_m = 0.0, nearest_rotation_deg = 0.0;
  for (size_t k = 0; k < near.size(); ++k) {
    const auto& f = depth_history_[near[k].second];
    auto T = poses_.lookup(f.first);
    if (!T.ok()) continue;
    const Eigen::Isometry3d rel = T_world_body_color->inverse() * *T;
    const double motion = rel.translation().norm();
    const double rotation = Eigen::AngleAxisd(rel.linear()).angle() * 180.0 / M_PI;
    if (k == 0) {
      nearest_motion_m = motion;
      nearest_rotation_deg = rotation;
    }
    if (motion <= config_.patch_max_motion_m && rotation <= config_.patch_max_rotation_deg) {
      best = &f;
      T_world_body_depth = *T;
      break;
    }
  }
  if (best == nullptr) {
    why = {"motion above the limit",
           "the nearest depth frame is " + std::to_string(nearest_motion_m) + " m / " +
               std::to_string(nearest_rotation_deg) + " deg from the colour pose (limits " +
               std::to_string(config_.patch_max_motion_m) + " m, " +
               std::to_string(config_.patch_max_rotation_deg) + " deg)"};
    return std::nullopt;
  }
  semantics::DepthFrame frame;
  frame.depth = best->second;
  frame.depth_K = *K_;
  frame.color_K = color_K_.value_or(*K_);
  frame.T_world_depth = T_world_body_depth * integrator_->T_body_camera();
  // p_color = T_color_body * T_body(t_c)^-1 * T_body(t_d) * T_body_depth * p_depth. Exact
  // identities where they hold (same stamp, same camera), so that an RGB-D camera's patches
  // project exactly as through one camera.
  const bool same_stamp = best->first == stamp;
  const Eigen::Isometry3d T_bc_bd = same_stamp ? Eigen::Isometry3d::Identity()
                                               : T_world_body_color->inverse() * T_world_body_depth;
  if (config_.color_camera_same_as_depth) {
    frame.T_color_depth = same_stamp ? Eigen::Isometry3d::Identity()
                                     : integrator_->T_body_camera().inverse() * T_bc_bd *
                                           integrator_->T_body_camera();
  } else {
    frame.T_color_depth = T_body_color_.inverse() * T_bc_bd * integrator_->T_body_camera();
  }
  return frame;
}

Status Explorer::on_patches(std::shared_ptr<const clip::PatchEmbeddings> patches, Time stamp) {
  if (!semantics_ || !running() || !map_) return {};
  auto reject = [&](const std::string& reason, const std::string& detail) -> Status {
    ++status_.patches_rejected;
    ++status_.patch_rejections[reason];
    return Error{reason + ": " + detail};
  };
  if (!patches) return reject("no patches", "empty message");
  if (!K_) return reject("no camera info", "patches before any depth camera info");
  std::pair<std::string, std::string> why;
  auto frame = frame_for_color(stamp, why);
  if (!frame) return reject(why.first, why.second);
  if (auto s = semantics_->observe(std::move(patches), *frame, *map_, stamp); !s.ok()) {
    return reject("refused by the semantic pipeline", s.error().message);
  }
  ++status_.patches_fused;
  return {};
}

trajectory::PolyTrajectory Explorer::stop_trajectory(Time now) {
  trajectory::BoundaryState s;
  double yaw = 0.0;
  if (trajectory_) {
    const auto sp = trajectory_->sample(now);
    s.position = sp.position;
    s.velocity = sp.velocity;
    s.acceleration = sp.acceleration;
    yaw = sp.yaw_rad;
  } else if (odom_) {
    s.position = odom_->T_world_body.position;
    yaw = common::yaw_from_quaternion(odom_->T_world_body.orientation);
  }
  goal_tag_.reset();
  auto t =
      trajectory::make_stop_trajectory(s, yaw, config_.trajectory.limits.max_acceleration_m_s2,
                                       config_.trajectory.stop_hold_s, now, next_trajectory_id_++);
  trajectory_ = t;
  return t;
}

std::optional<trajectory::PolyTrajectory> Explorer::stop(Time now, const std::string& why) {
  if (!running()) return std::nullopt;
  ExplorerStep ignored;
  std::optional<trajectory::PolyTrajectory> t;
  if (trajectory_ || odom_) t = stop_trajectory(now);
  status_.elapsed_s = resumed_elapsed_s_ + (time_started_ ? (now - mission_start_).seconds() : 0.0);
  set_state(State::kStopped, why, ignored);
  return t;
}

Status Explorer::on_odometry(const common::Odometry& odom) {
  if (!odom.T_world_body.position.allFinite()) return Error{"non-finite odometry position"};
  if (auto s = poses_.add(odom.stamp, odom.T_world_body); !s.ok()) return s;
  odom_ = odom;
  if (running() && !bubble_done_ && config_.start_free_radius_m > 0.0 &&
      map_->is_in_box(odom.T_world_body.position)) {
    const Eigen::Vector3d r = Eigen::Vector3d::Constant(config_.start_free_radius_m);
    mapping::VoxelBox b;
    b.expand(map_->voxel_of(odom.T_world_body.position - r));
    b.expand(map_->voxel_of(odom.T_world_body.position + r));
    map_->set_state(b, mapping::VoxelState::kFree);
    bubble_done_ = true;
    map_dirty_ = true;
  }
  return {};
}

Status Explorer::on_camera_info(const common::PinholeIntrinsics& K, Time stamp) {
  if (auto s = K.validate(); !s.ok()) return s;
  K_ = K;
  K_stamp_ = stamp;
  return {};
}

Status Explorer::on_depth(const common::Image& depth, Time stamp) {
  if (!running()) return {};
  if (!K_) return Error{"depth frame before any camera info"};
  // A camera info stamped 0 is static (latched once); otherwise stamps must match.
  const Time k_stamp = K_stamp_.nanoseconds() == 0 ? stamp : K_stamp_;
  mapping::FrameRejection why = mapping::FrameRejection::kNone;
  auto box = integrator_->integrate(*map_, depth, stamp, *K_, k_stamp, poses_, &why);
  if (!box.ok()) {
    ++status_.frames_rejected;
    return box.error();
  }
  ++status_.frames_integrated;
  map_dirty_ = true;
  last_depth_ = stamp;
  if (semantics_ || ftu_planner_) {
    depth_history_.emplace_back(stamp, depth);
    while (depth_history_.size() > static_cast<size_t>(config_.depth_history_frames)) {
      depth_history_.pop_front();
    }
  }
  if (ftu_planner_) {
    // FTU's pose history: the rays of this frame's no-return pixels, in its camera's cell.
    if (auto T = poses_.lookup(stamp); T.ok()) {
      semantics::DepthFrame f;
      f.depth = depth;
      f.depth_K = *K_;
      f.color_K = *K_;
      f.T_world_depth = *T * integrator_->T_body_camera();
      ftu_history().observe(f);
    }
  }
  return {};
}

Status Explorer::on_detections(std::shared_ptr<const detection::DetectionFrame> detections,
                               Time stamp) {
  if (!ftu_planner_ || !running() || !map_) return {};
  if (!detections) return Error{"empty detections message"};
  if (!K_) return Error{"detections before any depth camera info"};
  std::pair<std::string, std::string> why;
  auto frame = frame_for_color(stamp, why);
  if (!frame) return Error{why.first + ": " + why.second};
  // FTU's filters, the class of interest = the query.
  detection::DetectionFilterConfig filters;
  for (const auto& q : queries_) filters.classes.push_back(q.text);
  filters.min_confidence = config_.ftu.min_confidence;
  filters.min_mask_fraction = config_.ftu.min_mask_fraction;
  detection::DetectionFrame kept = *detections;
  kept.detections = detection::apply_filters(*detections, filters);
  auto r = ftu_objects_->integrate(*frame, kept, *map_);
  if (!r.ok()) return Error{"not fused: " + r.error().message};
  ++status_.patches_fused;  // the perception frames fused (patches or detections)
  return {};
}

void Explorer::set_state(State s, const std::string& message, ExplorerStep& out) {
  if (s != status_.state || message != status_.message) out.state_changed = true;
  status_.state = s;
  status_.message = message;
}

std::optional<std::string> Explorer::replan_trigger(Time now) const {
  if (!trajectory_ || !have_plan_) return "first plan";
  if (pending_trigger_) return *pending_trigger_;
  if (ftu_planner_ && !status_.returning) return ftu_trigger(now);
  const double since = (now - last_plan_).seconds();
  // Flying home for the time budget: the same path until it ends (or a collision is predicted).
  const bool returning = status_.returning;
  if ((trajectory_->end_time() - now).seconds() < config_.end_margin_s) return "trajectory end";
  const bool committed = (goal_tag_ && config_.commit_to_object_goals && !paper_) || returning;
  if (since >= config_.replan_period_s && !committed) return "period";
  if (since >= config_.min_replan_interval_s && !committed) {
    for (const auto& [id, count] : goal_frontiers_) {
      const planning::Frontier* f = manager_->frontiers().find(id);
      if (f == nullptr || f->tiny) return "goal frontier gone";
      const double changed =
          count > 0 ? std::abs(static_cast<double>(f->voxel_count()) - static_cast<double>(count)) /
                          static_cast<double>(count)
                    : 1.0;
      if (changed >= config_.frontier_change_fraction ||
          f->changed_fraction >= config_.frontier_change_fraction) {
        return "goal frontier changed";
      }
    }
  }
  const double from_s = std::max(0.0, (now - trajectory_->t0).seconds());
  if (from_s < trajectory_->duration_s()) {
    trajectory::CollisionCheckConfig cc = config_.trajectory.collision;
    cc.safety_radius_m = config_.escape_safety_radius_m;
    const auto c = trajectory::check_collision(*trajectory_, *map_, cc, from_s);
    if (c.collides) return "predicted collision: " + c.describe();
  }
  return std::nullopt;
}

ExplorerStep Explorer::step(Time now) {
  ExplorerStep out;
  if (!running()) return out;
  if (!time_started_) {
    mission_start_ = now;
    next_retry_ = now;
    time_started_ = true;
  }
  status_.elapsed_s = resumed_elapsed_s_ + (now - mission_start_).seconds();
  if (semantics_ && odom_) {
    update_reach(odom_->T_world_body.position);
    semantics_->on_vehicle_position(odom_->T_world_body.position);
    for (FoundEvent& e :
         found_.update(semantics_->memory(), odom_->T_world_body.position, status_.elapsed_s,
                       config_.search_min_normalized, config_.search_min_similarity)) {
      attach_crop(e);
      ++status_.found_events;
      out.found.push_back(std::move(e));
    }
  }
  if (config_.mission_time_limit_s > 0.0 && status_.elapsed_s > config_.mission_time_limit_s) {
    if (trajectory_ || odom_) out.trajectory = stop_trajectory(now);
    set_state(State::kFailed, "mission time limit reached", out);
    return out;
  }
  if (status_.time_budget_s > 0.0) {
    check_budget(now, out);
    if (!running()) return out;
  }
  if (semantics_ && status_.mode == mission::Mode::kMap) refresh_query_status();  // each step
  if (status_.mode == mission::Mode::kSearch && semantics_ && odom_ &&
      status_.state != State::kInit) {
    // Per query: the reached instances that match it (its own normalised similarity and the
    // absolute floor). Done when every query of the mission has search_count of them.
    const auto& mem = semantics_->memory();
    const Eigen::Vector3d p = odom_->T_world_body.position;
    std::vector<uint32_t> found(mem.queries().size(), 0);
    for (const auto& inst : mem.instances()) {
      bool matches = false;
      for (size_t q = 0; q < found.size() && q < inst.similarities.size(); ++q) {
        matches = matches || is_search_match(inst, q);
      }
      if (!matches) continue;
      auto& reached = search_reached_[inst.id];
      reached = reached || distance_to_box(inst.box_m, p) <= config_.search_reach_m;
      if (!reached) continue;
      for (size_t q = 0; q < found.size() && q < inst.similarities.size(); ++q) {
        found[q] += is_search_match(inst, q) ? 1 : 0;
      }
    }
    search_found_.clear();
    bool done = !queries_.empty() && pending_queries().empty();
    uint32_t least = found.empty() ? 0 : found[0];
    std::string per_query;
    for (size_t q = 0; q < found.size(); ++q) {
      search_found_[mem.queries()[q].text] = found[q];
      least = std::min(least, found[q]);
      done = done && found[q] >= status_.search_count;
      per_query +=
          (per_query.empty() ? "" : ", ") + mem.queries()[q].text + " " + std::to_string(found[q]);
    }
    status_.search_found = least;
    refresh_query_status();
    if (done) {
      out.trajectory = stop_trajectory(now);
      const uint32_t n = least;
      set_state(State::kFinished,
                found.size() == 1
                    ? "search: " + std::to_string(n) + " instance" + (n == 1 ? "" : "s") +
                          " matching '" + status_.query + "' reached"
                    : "search: every query has " + std::to_string(status_.search_count) +
                          " reached instance" + (status_.search_count == 1 ? "" : "s") + " (" +
                          per_query + ")",
                out);
      return out;
    }
  }
  if (status_.state == State::kInit) {
    if (!odom_ || !K_ || status_.frames_integrated == 0) return out;
    // Every query's embedding first (later ones, ADD_QUERY, arrive while the vehicle flies).
    if (semantics_ && (!semantics_->has_query() || !pending_queries().empty())) return out;
    set_state(State::kPlanTraj, "planning", out);
  }
  std::vector<planning::StageTime> stages;
  if (map_dirty_) {
    auto u = manager_->update_map(*map_);
    if (!u.ok()) {
      if (trajectory_ || odom_) out.trajectory = stop_trajectory(now);
      set_state(State::kFailed, "map update failed: " + u.error().message, out);
      return out;
    }
    stages = u->timings;
    map_dirty_ = false;
    status_.explored_m3 = map_->explored_m3();
    status_.frontier_count = static_cast<uint32_t>(manager_->frontiers().frontiers().size());
  }
  if (now < next_retry_) return out;
  auto why = replan_trigger(now);
  if (!why) return out;
  pending_trigger_.reset();
  out.reason = *why;
  replan(now, out, std::move(stages));
  return out;
}

std::vector<double> Explorer::home_clearances() const {
  // The widest berth first: the smoothed trajectory cuts the corners of a tight path.
  return {config_.home_path_clearance_m, config_.exploration.goal_clearance_m, 0.0};
}

std::optional<std::vector<Eigen::Vector3d>> Explorer::home_path(const Eigen::Vector3d& from,
                                                                double clearance_m) {
  if (!home_m_ || !home_astar_) return std::nullopt;
  if ((from - *home_m_).norm() < 1e-6) return std::vector<Eigen::Vector3d>{from, from};
  planning::AstarRequest rq;
  rq.start_m = from;
  rq.goal_m = *home_m_;
  rq.mode = planning::Traversable::kFree;
  if (clearance_m > 0.0) rq.min_clearance_m = clearance_m;
  auto r = home_astar_->search(*map_, rq);
  if (!r.ok() || !r->found()) return std::nullopt;
  return planning::shorten_path(*map_, r->path, rq);
}

void Explorer::check_budget(Time now, ExplorerStep& out) {
  if (!home_m_ && odom_) home_m_ = odom_->T_world_body.position;  // where the mission started
  const double left_s = status_.time_budget_s - status_.elapsed_s;
  if (left_s <= 0.0) {
    const bool home = home_m_ && odom_ &&
                      (odom_->T_world_body.position - *home_m_).norm() <= config_.home_tolerance_m;
    if (trajectory_ || odom_) out.trajectory = stop_trajectory(now);
    if (home) {
      set_state(State::kFinished, "time budget used up, at the start", out);
    } else {
      set_state(State::kFailed, "time budget used up before the vehicle was back at the start",
                out);
    }
    return;
  }
  if (status_.returning || !home_m_ || !odom_ || status_.state == State::kInit ||
      now < next_home_check_) {
    return;
  }
  next_home_check_ = now + common::Duration::from_seconds(config_.return_check_interval_s);
  std::optional<std::vector<Eigen::Vector3d>> path;
  for (double c : home_clearances()) {
    if ((path = home_path(odom_->T_world_body.position, c))) break;
  }
  const double v = config_.trajectory.limits.max_velocity_m_s;
  status_.home_time_s = path ? planning::polyline_length_m(*path) / v : -1.0;
  // No path home known (yet): the reserve alone decides.
  const double need_s =
      config_.return_margin * std::max(0.0, status_.home_time_s) + config_.return_reserve_s;
  if (left_s > need_s) return;
  status_.returning = true;
  pending_trigger_ = "time budget: returning to the start";
  next_retry_ = now;
}

void Explorer::return_home(Time now, Time t0, const trajectory::BoundaryState& start, double yaw,
                           double yaw_rate, ExplorerStep& out) {
  if ((start.position - *home_m_).norm() <= config_.home_tolerance_m) {
    out.trajectory = stop_trajectory(now);
    if (start.velocity.norm() > 0.1) {  // brake, then finish at the next cycle
      next_retry_ = now + common::Duration::from_seconds(config_.retry_interval_s);
      pending_trigger_ = "time budget: at the start";
      set_state(State::kPlanTraj, "time budget: braking at the start", out);
      return;
    }
    char buf[160];
    std::snprintf(buf, sizeof(buf), "returned to the start for the time budget (%.1f of %.1f s)",
                  status_.elapsed_s, status_.time_budget_s);
    set_state(State::kFinished, buf, out);
    return;
  }
  auto retry = [&](const std::string& why) {
    out.trajectory = stop_trajectory(now);
    next_retry_ = now + common::Duration::from_seconds(config_.retry_interval_s);
    pending_trigger_ = "time budget: returning to the start";
    set_state(State::kPlanTraj, "time budget: " + why, out);
  };
  // The widest path home first; when its trajectory is refused, the next narrower one.
  std::optional<std::vector<Eigen::Vector3d>> path;
  common::Result<trajectory::PlanResult> plan = common::Error{"no path"};
  std::string why = "no path to the start over known free space";
  for (double c : home_clearances()) {
    path = home_path(start.position, c);
    if (!path) continue;
    trajectory::PlanRequest rq = plan_request(t0, start, yaw, yaw_rate, *path);
    rq.goal_yaw_rad = yaw;
    plan = planner_->plan(rq, *map_);
    if (plan.ok() && plan->status != trajectory::PlanStatus::kStop) {
      if (auto e = trajectory::first_keep_out_entry(plan->trajectory, keep_out_)) {
        ++status_.keep_out_refusals;
        plan->status = trajectory::PlanStatus::kStop;
        plan->reason = e->describe();
      }
    }
    if (plan.ok() && plan->status != trajectory::PlanStatus::kStop) break;
    why = "trajectory home refused: " + (plan.ok() ? plan->reason : plan.error().message);
    path.reset();
  }
  if (!path) return retry(why);
  ++next_trajectory_id_;
  trajectory_ = plan->trajectory;
  out.trajectory = plan->trajectory;
  goal_frontiers_.clear();
  goal_tag_.reset();
  char buf[160];
  std::snprintf(buf, sizeof(buf), "time budget: returning to the start (%.1f m, %.1f s left)",
                planning::polyline_length_m(*path), status_.time_budget_s - status_.elapsed_s);
  set_state(State::kExecTraj, buf, out);
}

trajectory::PlanRequest Explorer::plan_request(Time t0, const trajectory::BoundaryState& start,
                                               double yaw, double yaw_rate,
                                               std::vector<Eigen::Vector3d> path) const {
  trajectory::PlanRequest rq;
  rq.t0 = t0;
  rq.id = next_trajectory_id_;
  rq.start = start;
  rq.start_yaw_rad = yaw;
  rq.start_yaw_rate_rad_s = yaw_rate;
  rq.path = std::move(path);
  rq.path.front() = start.position;
  return rq;
}

void Explorer::look_around(Time now, Time t0, const trajectory::BoundaryState& start, double yaw,
                           int frontiers, ExplorerStep& out) {
  if (look_arounds_ < config_.look_around_turns) {
    if (start.velocity.norm() > 0.1) {  // brake first, then turn
      out.trajectory = stop_trajectory(now);
      next_retry_ = now + common::Duration::from_seconds(config_.retry_interval_s);
      set_state(State::kPlanTraj, "braking to look around", out);
      return;
    }
    ++look_arounds_;
    const trajectory::PolyTrajectory tr = turn_in_place(t0, start, yaw, M_PI / 2.0);
    goal_tag_.reset();
    trajectory_ = tr;
    out.trajectory = tr;
    set_state(State::kExecTraj,
              "looking around (" + std::to_string(look_arounds_) + "/" +
                  std::to_string(config_.look_around_turns) + "): " + std::to_string(frontiers) +
                  " frontiers without a usable viewpoint",
              out);
    return;
  }
  if (!blacklist_retried_ && manager_->blacklist_size() > 0) {
    manager_->clear_blacklist();
    blacklist_retried_ = true;
    look_arounds_ = 0;
    set_state(State::kPlanTraj, "retrying the blacklisted frontiers", out);
    return;
  }
  out.trajectory = stop_trajectory(now);
  set_state(State::kFinished,
            "exploration complete: " + std::to_string(frontiers) +
                " frontiers left without a reachable viewpoint",
            out);
}

trajectory::PolyTrajectory Explorer::turn_in_place(Time t0, const trajectory::BoundaryState& start,
                                                   double yaw, double d) {
  // Quintic yaw profile (zero rate and acceleration at both ends): peak rate 1.875 |d| / T.
  const double T =
      std::max(1.0, 1.2 * 1.875 * std::abs(d) / config_.trajectory.limits.max_yaw_rate_rad_s());
  trajectory::PolyTrajectory tr;
  tr.t0 = t0;
  tr.id = next_trajectory_id_++;
  trajectory::PolySegment s;
  s.duration_s = T;
  s.cx = {start.position.x()};
  s.cy = {start.position.y()};
  s.cz = {start.position.z()};
  s.cyaw = {yaw,
            0.0,
            0.0,
            10.0 * d / std::pow(T, 3),
            -15.0 * d / std::pow(T, 4),
            6.0 * d / std::pow(T, 5)};
  tr.segments.push_back(s);
  return tr;
}

ftu::PoseHistory& Explorer::ftu_history() {
  if (!ftu_history_) {  // needs the camera: built at the first depth frame or plan
    const double vfov = 2.0 * std::atan(0.5 * K_->height / K_->fy);
    ftu_history_ = std::make_unique<ftu::PoseHistory>(
        config_.ftu.pose_history_cell_m, config_.ftu.gains, vfov, config_.ftu.objects.pixel_stride);
  }
  return *ftu_history_;
}

common::Result<planning::CycleResult> Explorer::ftu_cycle(const Eigen::Vector3d& robot_m,
                                                          double yaw) {
  ftu_turn_.reset();
  if (ftu_goal_object_) ftu_objects_->record_visit(*ftu_goal_object_);  // arrived (or gave up)
  ftu_goal_object_.reset();
  const auto t = common::WallClock::steady_now();
  const double hfov = 2.0 * std::atan(0.5 * K_->width / K_->fx);
  const double vfov = 2.0 * std::atan(0.5 * K_->height / K_->fy);
  // Frontiers the manager blacklisted (no viewpoint flyable twice in a row) are not sampled.
  std::vector<const planning::Frontier*> frontiers;
  int blacklisted = 0;
  for (const planning::Frontier* f : manager_->frontiers().frontiers()) {
    if (!manager_->is_blacklisted(*f)) {
      frontiers.push_back(f);
    } else if (!f->tiny) {
      ++blacklisted;
    }
  }
  auto it =
      ftu_planner_->plan(*map_, frontiers, *ftu_objects_, ftu_history(), robot_m, yaw, hfov, vfov);
  if (!it.ok()) return it.error();
  planning::CycleResult c;
  c.timings.push_back({"ftu", ms_since(t)});
  c.frontier_count = it->frontier_samples;
  c.message = it->message;
  if (it->finished && blacklisted > 0) {
    // Only blacklisted frontiers left: look around, retry them, then finish (as FALCON).
    c.outcome = planning::CycleOutcome::kNoReachableGoal;
    c.unplannable_frontiers = blacklisted;
    c.message = std::to_string(blacklisted) + " blacklisted frontiers left";
    return c;
  }
  if (it->finished) {
    c.outcome = planning::CycleOutcome::kFinished;
    return c;
  }
  if (!it->choice) {
    // Nothing worth flying to although frontiers or objects remain: turn and look (then the
    // explorer's look-around rule finishes the mission).
    c.outcome = planning::CycleOutcome::kNoReachableGoal;
    c.unplannable_frontiers = std::max(1, it->frontiers_left + it->unfinished_objects);
    return c;
  }
  const ftu::FtuChoice& ch = *it->choice;
  c.outcome = planning::CycleOutcome::kGoal;
  c.goal_m = ch.goal_m;
  c.goal_yaw_rad = ch.yaw_rad;
  c.path = ch.path;
  c.goal_cost = ch.time_s;
  c.goal_geometric_s = ch.time_s;
  c.goal_first_choice = true;
  if (ch.candidate.kind == ftu::CandidateKind::kFrontier) {
    c.goal_frontier = static_cast<planning::FrontierId>(ch.candidate.id);
  }
  if (ch.candidate.kind == ftu::CandidateKind::kCurrent) {
    ftu_turn_ = std::remainder(ch.yaw_rad - yaw, 2.0 * M_PI);
  }
  if (ch.candidate.kind == ftu::CandidateKind::kObject) ftu_goal_object_ = ch.candidate.id;
  return c;
}

std::optional<std::string> Explorer::ftu_trigger(Time now) const {
  // Stop and go: plan again once the trajectory has ended, the vehicle is at its end within
  // FTU's goal tolerances and a depth frame was integrated there (or settle_timeout_s after
  // the end when it does not settle that well); a predicted collision still replans at once.
  const double left = (trajectory_->end_time() - now).seconds();
  if (left > 0.0) {
    const double from_s = std::max(0.0, (now - trajectory_->t0).seconds());
    trajectory::CollisionCheckConfig cc = config_.trajectory.collision;
    cc.safety_radius_m = config_.escape_safety_radius_m;
    const auto c = trajectory::check_collision(*trajectory_, *map_, cc, from_s);
    if (c.collides) return "predicted collision: " + c.describe();
    return std::nullopt;
  }
  if (-left >= config_.ftu.settle_timeout_s) return "at the goal (settle timeout)";
  if (!odom_ || !last_depth_ || *last_depth_ < trajectory_->end_time()) return std::nullopt;
  const auto end = trajectory_->sample(trajectory_->end_time());
  const Eigen::Vector3d d = odom_->T_world_body.position - end.position;
  const double dyaw = std::abs(std::remainder(
      common::yaw_from_quaternion(odom_->T_world_body.orientation) - end.yaw_rad, 2.0 * M_PI));
  if (d.head<2>().norm() <= config_.ftu.goal_tolerance_xy_m &&
      std::abs(d.z()) <= config_.ftu.goal_tolerance_z_m &&
      dyaw * 180.0 / M_PI <= config_.ftu.goal_tolerance_yaw_deg) {
    return "at the goal";
  }
  return std::nullopt;
}

mission::GoalDecision Explorer::decision(Time now, const std::string& trigger,
                                         mission::CycleEnd end, const planning::CycleResult* cycle,
                                         const Eigen::Vector3d& start) const {
  mission::GoalDecision d;
  d.stamp = now;
  d.replan = status_.replan_count;
  d.trigger = trigger;
  d.end = end;
  d.start_m = start;
  d.goal_m = start;
  if (cycle == nullptr) return d;
  for (const auto& n : cycle->local_path) {
    if (n.kind == planning::LocalNode::Kind::kFrontier) ++d.sop_frontiers;
    if (n.kind == planning::LocalNode::Kind::kExtra) ++d.sop_objects;
  }
  const semantics::SemanticPipeline* sem = semantics_.get();
  for (size_t k = 0; k < cycle->extras.size(); ++k) {
    const planning::ExtraViewpoint& e = cycle->extras[k];
    mission::ObjectCandidate c;
    c.instance_id = e.tag;
    c.position_m = e.position_m;
    if (k < cycle->extra_cost.size()) {
      auto finite = [](double x) { return std::isfinite(x) ? std::max(0.0, x) : 0.0; };
      c.geometric_cost_s = finite(cycle->extra_geometric_s[k]);
      c.cost = finite(cycle->extra_cost[k]);
    }
    if (sem != nullptr) {
      if (const semantics::ObjectInstance* inst = sem->memory().find(e.tag)) {
        c.similarity = inst->similarity;
        c.similarity_normalized = inst->normalized_similarity;
        c.box_min_m = inst->box_m.min;
        c.box_max_m = inst->box_m.max;
      }
    }
    d.candidates.push_back(c);
  }
  if (sem != nullptr) {
    for (const semantics::WithheldInstance& w : sem->withheld()) {
      const semantics::ObjectInstance* inst = sem->memory().find(w.instance_id);
      if (inst == nullptr) continue;
      mission::ObjectCandidate c;
      c.instance_id = w.instance_id;
      c.position_m = inst->centroid_m;
      c.similarity = inst->similarity;
      c.similarity_normalized = inst->normalized_similarity;
      c.box_min_m = inst->box_m.min;
      c.box_max_m = inst->box_m.max;
      c.withheld = static_cast<uint8_t>(w.reason);
      d.withheld.push_back(c);
    }
  }
  if (cycle->coverage_path.size() >= 2 &&
      cycle->coverage_path[1].kind != planning::CoverageNode::Kind::kRobot) {
    d.has_zone = true;
    d.zone_id = cycle->coverage_path[1].zone;
    if (sem != nullptr && cycle->coverage_path[1].kind == planning::CoverageNode::Kind::kFreeZone) {
      d.zone_similarity = semantics::sanitize_similarity(
          sem->region_similarity(cycle->coverage_path[1].zone).value_or(0.0));
    }
  }
  const bool with_goal =
      end == mission::CycleEnd::kGoal || end == mission::CycleEnd::kTrajectoryFailed;
  if (!with_goal || cycle->outcome != planning::CycleOutcome::kGoal) return d;
  d.goal_m = cycle->goal_m;
  d.goal_yaw_rad = cycle->goal_yaw_rad;
  for (size_t i = 1; i < cycle->path.size(); ++i) {
    d.path_length_m += (cycle->path[i] - cycle->path[i - 1]).norm();
  }
  d.geometric_cost_s = std::isfinite(cycle->goal_geometric_s) ? cycle->goal_geometric_s : 0.0;
  d.cost = std::isfinite(cycle->goal_cost) ? std::max(0.0, cycle->goal_cost) : 0.0;
  d.first_choice = cycle->goal_first_choice;
  if (cycle->goal_tag) {
    d.kind = mission::GoalKind::kObject;
    d.instance_id = *cycle->goal_tag;
    if (sem != nullptr) {
      if (const semantics::ObjectInstance* inst = sem->memory().find(*cycle->goal_tag)) {
        d.instance_similarity = inst->similarity;
        d.instance_similarity_normalized = inst->normalized_similarity;
        d.instance_box_min_m = inst->box_m.min;
        d.instance_box_max_m = inst->box_m.max;
      }
    }
  } else {
    d.kind = mission::GoalKind::kFrontier;
    d.frontier_id = cycle->goal_frontier == planning::kNoFrontier
                        ? 0
                        : static_cast<uint64_t>(cycle->goal_frontier);
    if (sem != nullptr && cycle->goal_frontier != planning::kNoFrontier) {
      const semantics::FrontierSemantics fs = sem->frontier_semantics(cycle->goal_frontier);
      d.frontier_similarity = semantics::sanitize_similarity(fs.similarity);
      d.frontier_confidence = semantics::sanitize_confidence(fs.confidence);
    }
  }
  return d;
}

void Explorer::replan(Time now, ExplorerStep& out, std::vector<planning::StageTime> stages) {
  const Time clock0 = clock_->now();
  const double offset_s =
      last_plan_duration_ms_ < config_.fast_plan_ms   ? config_.future_offset_fast_s
      : last_plan_duration_ms_ < config_.slow_plan_ms ? config_.future_offset_mid_s
                                                      : config_.future_offset_slow_s;
  const Time t0 = now + common::Duration::from_seconds(offset_s);
  trajectory::BoundaryState start;
  double yaw = 0.0, yaw_rate = 0.0;
  const bool tracking = trajectory_ && odom_ &&
                        (trajectory_->sample(now).position - odom_->T_world_body.position).norm() <=
                            config_.max_tracking_error_m;
  if (trajectory_ && !tracking) {
    ++status_.replans_from_odometry;
    start.position = odom_->T_world_body.position;
    start.velocity = odom_->T_world_body.orientation * odom_->linear_velocity_body;
    yaw = common::yaw_from_quaternion(odom_->T_world_body.orientation);
  } else if (trajectory_) {
    const auto sp = trajectory_->sample(t0);
    start.position = sp.position;
    start.velocity = sp.velocity;
    start.acceleration = sp.acceleration;
    yaw = sp.yaw_rad;
    yaw_rate = sp.yaw_rate_rad_s;
  } else {
    start.position = odom_->T_world_body.position;
    yaw = common::yaw_from_quaternion(odom_->T_world_body.orientation);
  }
  for (size_t k = 0; k < keep_out_.size(); ++k) {
    if (!keep_out_[k].contains(start.position)) continue;
    // No way out that does not fly inside it: an operator's error, said once, vehicle held.
    out.trajectory = stop_trajectory(now);
    char buf[200];
    std::snprintf(buf, sizeof(buf),
                  "the vehicle is inside keep-out box %zu at (%.2f, %.2f, %.2f): no plan flies "
                  "in a keep-out zone",
                  k + 1, start.position.x(), start.position.y(), start.position.z());
    set_state(State::kFailed, buf, out);
    return;
  }
  if (status_.returning) {
    return_home(now, t0, start, yaw, yaw_rate, out);
    return;
  }
  planning::RobotState robot;
  robot.position_m = start.position;
  robot.velocity_m_s = start.velocity;
  robot.yaw_rad = std::remainder(yaw, 2.0 * M_PI);
  last_plan_ = now;
  have_plan_ = true;
  ++status_.replan_count;
  out.replanned = true;

  auto finish_timing = [&](std::vector<planning::StageTime> st) {
    status_.last_stages = std::move(st);
    status_.last_replan_ms = 0.0;
    for (const auto& s : status_.last_stages) status_.last_replan_ms += s.ms;
    last_plan_duration_ms_ = (clock_->now() - clock0).milliseconds();
  };

  auto cycle = ftu_planner_ ? ftu_cycle(start.position, robot.yaw_rad)
                            : manager_->plan(*map_, robot, *policy_);
  if (!cycle.ok()) {
    finish_timing(stages);
    out.decision = decision(now, out.reason, mission::CycleEnd::kError, nullptr, start.position);
    out.trajectory = stop_trajectory(now);
    set_state(State::kFailed, "planning error: " + cycle.error().message, out);
    return;
  }
  for (const auto& s : cycle->timings) stages.push_back(s);
  status_.frontier_count = static_cast<uint32_t>(cycle->frontier_count);
  if (cycle->outcome == planning::CycleOutcome::kFinished) {
    finish_timing(stages);
    out.decision = decision(now, out.reason, mission::CycleEnd::kFinished, &*cycle, start.position);
    last_cycle_ = *cycle;
    out.trajectory = stop_trajectory(now);
    set_state(State::kFinished, "exploration complete: " + cycle->message, out);
    return;
  }
  auto fail = [&](const std::string& msg) {
    ++failures_;
    next_retry_ = now + common::Duration::from_seconds(config_.retry_interval_s);
    out.trajectory = stop_trajectory(now);
    if (failures_ >= config_.max_consecutive_failures) {
      set_state(State::kFailed, msg + " (" + std::to_string(failures_) + " times in a row)", out);
    } else {
      set_state(State::kPlanTraj, msg, out);
    }
  };
  if (cycle->outcome != planning::CycleOutcome::kGoal) {
    finish_timing(stages);
    last_cycle_ = *cycle;
    if (cycle->unplannable_frontiers > 0) {
      look_around(now, t0, start, yaw, cycle->unplannable_frontiers, out);
      out.decision = decision(now, out.reason,
                              status_.state == State::kFinished ? mission::CycleEnd::kFinished
                                                                : mission::CycleEnd::kLookAround,
                              &*cycle, start.position);
    } else {
      out.decision =
          decision(now, out.reason, mission::CycleEnd::kNoReachableGoal, &*cycle, start.position);
      fail(cycle->message);
    }
    return;
  }
  if (ftu_turn_) {                      // FTU's candidate 0: turn in place to the best yaw
    if (start.velocity.norm() > 0.1) {  // brake first
      finish_timing(stages);
      out.trajectory = stop_trajectory(now);
      next_retry_ = now + common::Duration::from_seconds(config_.retry_interval_s);
      set_state(State::kPlanTraj, "braking to turn in place", out);
      return;
    }
    finish_timing(stages);
    last_cycle_ = *cycle;
    const trajectory::PolyTrajectory tr = turn_in_place(t0, start, yaw, *ftu_turn_);
    goal_tag_.reset();
    goal_frontiers_.clear();
    trajectory_ = tr;
    out.trajectory = tr;
    // Not progress for the look-around rule: turns alone (without a flight between them)
    // end the mission as look-arounds do, or a mission that only turns would never end.
    failures_ = 0;
    out.decision = decision(now, out.reason, mission::CycleEnd::kGoal, &*cycle, start.position);
    set_state(State::kExecTraj, "turning in place to the best view (ftu)", out);
    return;
  }
  const auto t_traj = common::WallClock::steady_now();
  trajectory::PlanRequest rq = plan_request(t0, start, yaw, yaw_rate, cycle->path);
  // Unwrap the goal yaw next to the start yaw (the yaw polynomial is not wrapped).
  rq.goal_yaw_rad = yaw + std::remainder(cycle->goal_yaw_rad - yaw, 2.0 * M_PI);
  const auto start_clearance = map_->distance(start.position);
  const bool escape =
      start_clearance && *start_clearance < config_.trajectory.collision.safety_radius_m;
  auto plan = (escape ? escape_planner_ : planner_)->plan(rq, *map_);
  if (plan.ok() && plan->status != trajectory::PlanStatus::kStop) {
    if (auto e = trajectory::first_keep_out_entry(plan->trajectory, keep_out_)) {
      plan->status = trajectory::PlanStatus::kStop;  // refused: a trajectory failure below
      plan->reason = e->describe();
      ++status_.keep_out_refusals;
    }
  }
  bool defer = false;
  if (plan.ok() && plan->status != trajectory::PlanStatus::kStop && cycle->goal_tag && !paper_ &&
      config_.object_approach_known_free_m > 0.0) {
    if (auto why = unknown_near_end(plan->trajectory, *map_, config_.object_approach_known_free_m,
                                    config_.escape_safety_radius_m)) {
      plan->status = trajectory::PlanStatus::kStop;
      plan->reason = *why;
      defer = config_.object_approach_defer_cycles > 0 && semantics_ != nullptr;
    }
  }
  stages.push_back({"trajectory", ms_since(t_traj)});
  finish_timing(stages);
  last_cycle_ = *cycle;
  if (defer) {  // not flown now, not a failure: the next cycle plans without this instance
    semantics_->defer_object(*cycle->goal_tag, config_.object_approach_defer_cycles);
    out.decision =
        decision(now, out.reason, mission::CycleEnd::kTrajectoryFailed, &*cycle, start.position);
    pending_trigger_ = "object approach deferred";
    ++status_.object_approaches_deferred;
    return;
  }
  if (!plan.ok() || plan->status == trajectory::PlanStatus::kStop) {
    if (cycle->goal_frontier != planning::kNoFrontier &&
        cycle->goal_frontier == last_failed_frontier_) {
      manager_->blacklist(cycle->goal_frontier);
    }
    last_failed_frontier_ = cycle->goal_frontier;
    // The same for object viewpoints (SAGE): the instance gets no viewpoint again.
    if (cycle->goal_tag && semantics_ && cycle->goal_tag == last_failed_tag_) {
      semantics_->drop_object(*cycle->goal_tag);
    }
    last_failed_tag_ = cycle->goal_tag;
    if (ftu_planner_) ftu_planner_->reject_goal(cycle->goal_m);  // FTU: draw another goal
    out.decision =
        decision(now, out.reason, mission::CycleEnd::kTrajectoryFailed, &*cycle, start.position);
    fail("trajectory: " + (plan.ok() ? plan->reason : plan.error().message));
    return;
  }
  out.decision = decision(now, out.reason, mission::CycleEnd::kGoal, &*cycle, start.position);
  failures_ = 0;
  last_failed_frontier_ = planning::kNoFrontier;
  last_failed_tag_.reset();
  look_arounds_ = 0;
  blacklist_retried_ = false;
  ++next_trajectory_id_;
  trajectory_ = plan->trajectory;
  out.trajectory = plan->trajectory;
  goal_frontiers_.clear();
  for (planning::FrontierId id : cycle->selected) {
    if (const planning::Frontier* f = manager_->frontiers().find(id)) {
      goal_frontiers_.push_back({id, static_cast<int64_t>(f->voxel_count())});
    }
  }
  goal_tag_ = cycle->goal_tag;
  set_state(State::kExecTraj,
            ftu_planner_ ? "flying to the next best view (ftu): " +
                               std::string(cycle->goal_frontier != planning::kNoFrontier
                                               ? "frontier " + std::to_string(cycle->goal_frontier)
                                               : "an unfinished object")
            : cycle->goal_tag
                ? "flying to the viewpoint of object " + std::to_string(*cycle->goal_tag)
                : "flying to a viewpoint of frontier " + std::to_string(cycle->goal_frontier),
            out);
}

// ---------------------------------------------------------------- save and resume

namespace {

constexpr const char* kSnapshotFormat = "sage-mission-snapshot";
constexpr int kSnapshotVersion = 1;

nlohmann::ordered_json box_json(const mission::TaskBox& b) {
  return {b.min_m.x(), b.min_m.y(), b.min_m.z(), b.max_m.x(), b.max_m.y(), b.max_m.z()};
}

mission::TaskBox box_of(const nlohmann::json& j) {
  if (!j.is_array() || j.size() != 6) throw std::invalid_argument("a box is 6 numbers");
  mission::TaskBox b;
  b.min_m = Eigen::Vector3d(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
  b.max_m = Eigen::Vector3d(j[3].get<double>(), j[4].get<double>(), j[5].get<double>());
  return b;
}

}  // namespace

Status Explorer::save(const std::string& dir) const {
  if (!map_) return Error{"save: no mission runs or ran"};
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Error{"save: cannot create " + dir + ": " + ec.message()};
  common::ByteWriter mw;
  map_->save_layers(mw);
  if (auto s = common::write_file_atomically(dir + "/map.bin",
                                             common::frame_file("SAGEMAP", 1, mw.data()));
      !s.ok()) {
    return Error{"save: " + s.error().message};
  }
  if (semantics_) {
    common::ByteWriter sw;
    semantics_->memory().save(sw);
    if (auto s = common::write_file_atomically(dir + "/memory.bin",
                                               common::frame_file("SAGEMEM", 1, sw.data()));
        !s.ok()) {
      return Error{"save: " + s.error().message};
    }
  }
  if (auto s = mapping::export_bt(*map_, dir + "/map.bt"); !s.ok()) {
    return Error{"save: " + s.error().message};
  }
  const mission::MissionRequest& r = request_;
  nlohmann::ordered_json j;
  j["format"] = kSnapshotFormat;
  j["version"] = kSnapshotVersion;
  j["mission_id"] = r.mission_id;
  j["planner"] = std::string(mission::to_string(r.planner));
  j["queries"] = nlohmann::ordered_json::array();
  for (const auto& q : queries_) j["queries"].push_back({{"text", q.text}, {"weight", q.weight}});
  j["box"] = box_json(mission::TaskBox{map_->config().box_min_m, map_->config().box_max_m});
  j["keep_out"] = nlohmann::ordered_json::array();
  for (const auto& b : r.keep_out) j["keep_out"].push_back(box_json(b));
  j["time_budget_s"] = r.time_budget_s;
  j["mode"] = std::string(mission::to_string(r.mode));
  j["search_count"] = r.search_count;
  j["elapsed_s"] = status_.elapsed_s;
  j["home_m"] = home_m_ ? nlohmann::ordered_json{home_m_->x(), home_m_->y(), home_m_->z()}
                        : nlohmann::ordered_json(nullptr);
  j["state"] = std::string(to_string(status_.state));
  j["memory"] = semantics_ != nullptr;
  if (auto s = common::write_file_atomically(dir + "/mission.json", j.dump(2) + "\n"); !s.ok()) {
    return Error{"save: " + s.error().message};
  }
  return {};
}

Status Explorer::resume(const std::string& dir, std::unique_ptr<planning::CostPolicy> policy) {
  if (running()) return Error{"resume: a mission runs"};
  auto text = common::read_file(dir + "/mission.json");
  if (!text.ok()) return Error{"resume: " + text.error().message + " (not a saved mission?)"};
  mission::MissionRequest r;
  std::optional<Eigen::Vector3d> home;
  double elapsed = 0.0;
  bool with_memory = false;
  try {
    const auto j = nlohmann::json::parse(*text);
    if (!j.is_object() || j.value("format", "") != kSnapshotFormat) {
      return Error{"resume: " + dir + "/mission.json is not a " + kSnapshotFormat};
    }
    if (j.at("version").get<int>() != kSnapshotVersion) {
      return Error{"resume: snapshot version " + std::to_string(j.at("version").get<int>()) +
                   " (this build reads version " + std::to_string(kSnapshotVersion) + ")"};
    }
    r.command = mission::Command::kStart;
    r.mission_id = j.at("mission_id").get<std::string>();
    auto planner = mission::parse_planner(j.at("planner").get<std::string>());
    if (!planner.ok()) return Error{"resume: " + planner.error().message};
    r.planner = *planner;
    for (const auto& q : j.at("queries")) {
      r.queries.push_back({q.at("text").get<std::string>(), q.at("weight").get<double>()});
    }
    r.box = box_of(j.at("box"));
    for (const auto& b : j.at("keep_out")) r.keep_out.push_back(box_of(b));
    r.time_budget_s = j.at("time_budget_s").get<double>();
    auto mode = mission::parse_mode(j.at("mode").get<std::string>());
    if (!mode.ok()) return Error{"resume: " + mode.error().message};
    r.mode = *mode;
    r.search_count = j.at("search_count").get<uint32_t>();
    elapsed = j.at("elapsed_s").get<double>();
    if (!j.at("home_m").is_null()) {
      const auto& h = j.at("home_m");
      home = Eigen::Vector3d(h.at(0).get<double>(), h.at(1).get<double>(), h.at(2).get<double>());
    }
    with_memory = j.at("memory").get<bool>();
  } catch (const std::exception& e) {
    return Error{"resume: " + dir + "/mission.json is malformed: " + e.what()};
  }
  if (!std::isfinite(elapsed) || elapsed < 0.0) return Error{"resume: a bad elapsed time"};
  auto map_file = common::read_file(dir + "/map.bin");
  if (!map_file.ok()) return Error{"resume: " + map_file.error().message};
  auto map_payload = common::unframe_file(*map_file, "SAGEMAP", 1);
  if (!map_payload.ok()) return Error{"resume: map.bin: " + map_payload.error().message};
  std::string memory_payload;
  if (with_memory) {
    auto f = common::read_file(dir + "/memory.bin");
    if (!f.ok()) return Error{"resume: " + f.error().message};
    auto p = common::unframe_file(*f, "SAGEMEM", 1);
    if (!p.ok()) return Error{"resume: memory.bin: " + p.error().message};
    memory_payload = std::move(*p);
  }
  if (auto s = start(r, std::move(policy)); !s.ok()) return Error{"resume: " + s.error().message};
  auto fail = [&](const std::string& why) {
    status_.state = State::kIdle;  // nothing started
    status_.message = why;
    return Error{why};
  };
  common::ByteReader mr(*map_payload);
  if (auto s = map_->restore_layers(mr); !s.ok()) return fail("resume: " + s.error().message);
  if (semantics_ && with_memory) {
    common::ByteReader sr(memory_payload);
    if (auto s = semantics_->restore_memory(sr); !s.ok()) {
      return fail("resume: " + s.error().message);
    }
  }
  resumed_elapsed_s_ = elapsed;
  home_m_ = home;
  map_dirty_ = true;
  refresh_query_status();
  status_.elapsed_s = elapsed;
  status_.explored_m3 = map_->explored_m3();
  char known[64];
  std::snprintf(known, sizeof known, "%.1f m^3 known", status_.explored_m3);
  status_.message = "resumed from " + dir + " at t = " + std::to_string(elapsed) + " s with " +
                    known + "; " + status_.message;
  return {};
}

}  // namespace sage::explorer
