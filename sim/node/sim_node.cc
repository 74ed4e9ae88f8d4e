#include "sim/node/sim_node.h"

#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <thread>

#include "components/codec/image_codec.h"
#include "components/common/clock.h"
#include "components/common/config.h"
#include "components/common/log.h"
#include "components/common/stop_signal.h"
#include "components/transport/convert.h"
#include "components/transport/endpoint.h"
#include "components/transport/sequence.h"
#include "components/transport/waitset.h"
#include "sim/core/images.h"
#include "sim/eval/goal_trace.h"
#include "sim/eval/results.h"
#include "sim/eval/topdown.h"
#include "sim/scene/categories.h"

namespace sage::sim {
namespace {

using transport::borrow;
using transport::view;
using transport::view_string;

namespace t = transport::topics;
const std::string kNode = "sage-sim";
const std::string kDepthFrame = "sage_depth_optical";
const std::string kColorFrame = "sage_color_optical";

// A message borrowing a rendered image's buffers (valid while `img` lives).
sensor_msgs_msg_dds__Image_ image_msg(const render::Image& img, common::Time stamp,
                                      const std::string& frame_id) {
  auto m = transport::zeroed<sensor_msgs_msg_dds__Image_>();
  m.header.stamp = transport::to_msg(stamp);
  m.header.frame_id = borrow(frame_id);
  m.width = static_cast<uint32_t>(img.width);
  m.height = static_cast<uint32_t>(img.height);
  m.step = static_cast<uint32_t>(img.step);
  m.encoding = borrow(img.encoding);
  borrow(m.data, img.data.data(), img.data.size());
  return m;
}

Setpoint from_msg(const sage_msgs_msg_dds__Setpoint_& m) {
  Setpoint s;
  s.stamp = transport::from_msg(m.header.stamp);
  s.position = {m.position.x, m.position.y, m.position.z};
  s.velocity = {m.velocity.x, m.velocity.y, m.velocity.z};
  s.acceleration = {m.acceleration.x, m.acceleration.y, m.acceleration.z};
  s.yaw_rad = m.yaw_rad;
  s.yaw_rate_rad_s = m.yaw_rate_rad_s;
  return s;
}

bool finite(const Setpoint& s) {
  return common::is_finite(s.position) && common::is_finite(s.velocity) &&
         common::is_finite(s.acceleration) && std::isfinite(s.yaw_rad) &&
         std::isfinite(s.yaw_rate_rad_s);
}

}  // namespace

common::Result<std::unique_ptr<SimNode>> SimNode::create(const SimNodeOptions& o,
                                                         const transport::Participant& p) {
  auto log = common::logger(kNode);
  auto scene = load_scene(o.scene_spec);
  if (!scene.ok()) return scene.error();
  // Targets of the query and of every further query scored (explicit --targets override
  // them all); checked before the mission flies.
  std::vector<std::vector<eval::TargetObject>> score_targets;
  for (const std::string& q : o.score_queries) {
    auto cats = CategoryTable::default_table().relevant_categories(
        q, std::vector<std::string>(o.targets.begin(), o.targets.end()));
    if (!cats.ok()) return cats.error();
    score_targets.push_back(eval::relevant_targets(scene.value(), cats.value()));
  }
  auto categories = CategoryTable::default_table().relevant_categories(
      o.query, std::vector<std::string>(o.targets.begin(), o.targets.end()));
  if (!categories.ok()) return categories.error();
  auto targets = eval::relevant_targets(scene.value(), categories.value());
  auto start = seeded_start(scene.value(), o.seed, o.sim.start_height_m);
  if (!start.ok()) return start.error();
  log->info(
      "scene {}: {} objects, {} relevant to '{}'; start ({:.2f}, {:.2f}, {:.2f}) yaw {:.1f} deg",
      o.scene_spec, scene->objects.size(), targets.size(), o.query, start->position.x(),
      start->position.y(), start->position.z(), start->yaw * 180.0 / common::kPi);
  {
    const auto& b = scene->task_box;
    log->info(
        "task box of the scene (for ./sage mission start): --box "
        "{:.2f},{:.2f},{:.2f},{:.2f},{:.2f},{:.2f}",
        b.min.x(), b.min.y(), b.min.z(), b.max.x(), b.max.y(), b.max.z());
  }
  log->info("config:\n{}", common::describe_config(o.sim));
  auto created = Simulator::create(scene.value(), start.value(), o.sim, o.seed);
  if (!created.ok()) return created.error();
  return std::unique_ptr<SimNode>(new SimNode(o, p, std::move(scene.value()), std::move(targets),
                                              std::move(score_targets),
                                              std::move(created.value())));
}

SimNode::SimNode(const SimNodeOptions& o, const transport::Participant& p, Scene scene,
                 std::vector<eval::TargetObject> targets,
                 std::vector<std::vector<eval::TargetObject>> score_targets,
                 std::unique_ptr<Simulator> sim)
    : o_(o),
      log_(common::logger(kNode)),
      scene_(std::move(scene)),
      targets_(std::move(targets)),
      score_targets_(std::move(score_targets)),
      sim_(std::move(sim)),
      wall_start_(std::chrono::steady_clock::now()),
      clock_w_(p, t::kClock),
      odom_w_(p, t::kOdometry),
      depth_w_(p, t::kDepth),
      depth_info_w_(p, t::kDepthInfo),
      color_w_(p, t::kColor),
      color_info_w_(p, t::kColorInfo),
      instance_w_(p, t::kSimInstance),
      gt_w_(p, t::kSimGroundTruth),
      hb_w_(p, t::kLockstepHeartbeat),
      traj_r_(p, t::kTrajectory),
      setpoint_r_(p, t::kSetpoint),
      status_r_(p, t::kMissionStatus),
      hb_r_(p, t::kLockstepHeartbeat),
      ack_r_(p, t::kLockstepAck),
      objects_r_(p, t::kObjects),
      decision_r_(p, t::kGoalDecision),
      ws_(p),
      decision_rejects_(log_, "goal decision"),
      traj_rejects_(log_, "trajectory"),
      setpoint_rejects_(log_, "setpoint"),
      monitor_(o.lockstep_config) {
  if (o.color_jpeg_quality > 0) jpeg_w_.emplace(p, t::kColorCompressed);
  recorders_.emplace_back(scene_, targets_, Simulator::epoch());
  for (const auto& st : score_targets_) recorders_.emplace_back(scene_, st, Simulator::epoch());
  for (auto* r : {&traj_r_.raw(), &setpoint_r_.raw(), &status_r_.raw(), &hb_r_.raw(), &ack_r_.raw(),
                  &decision_r_.raw(), &objects_r_.raw()}) {
    ws_.attach(*r, 0);
  }
}

common::Time SimNode::wall_now() const {
  return common::Time::from_nanoseconds(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                            std::chrono::steady_clock::now() - wall_start_)
                                            .count());
}

// ---- inputs ----

void SimNode::on_decision(const sage_msgs_msg_dds__GoalDecision_& m) {
  auto d = transport::from_msg(m);
  if (!d.ok()) {
    decision_rejects_.reject(d.rejection.reason, d.rejection.detail);
    return;
  }
  for (auto& r : recorders_) r.on_decision(*d.value);
}

void SimNode::on_objects(const sage_msgs_msg_dds__ObjectInstances_& m) {
  found_.clear();
  for (const auto& inst : transport::view(m.instances)) {
    eval::FoundObject f;
    f.box_min_m = {inst.box_min.x, inst.box_min.y, inst.box_min.z};
    f.box_max_m = {inst.box_max.x, inst.box_max.y, inst.box_max.z};
    f.normalized_similarity = inst.similarity_normalized;
    f.id = inst.id;
    f.similarity = inst.similarity;
    f.voxel_count = inst.voxel_count;
    f.reached_1m = inst.reached_1m;
    f.reached_1_5m = inst.reached_1_5m;
    found_.push_back(f);
  }
  found_stamp_ = transport::from_msg(m.header.stamp);
  for (auto& r : recorders_) r.on_objects(*found_stamp_, found_);
}

void SimNode::on_heartbeat(const sage_msgs_msg_dds__Heartbeat_& m) {
  const std::string node(view_string(m.node));
  if (node != kNode && m.lockstep) monitor_.coordinator().on_heartbeat(node, wall_now());
}

void SimNode::on_ack(const sage_msgs_msg_dds__Ack_& m) {
  monitor_.on_ack(std::string(view_string(m.node)), m.frame, m.last_command_id);
}

void SimNode::on_trajectory(const sage_msgs_msg_dds__PolyTrajectory_& m) {
  monitor_.on_command(m.trajectory_id);
  auto traj = transport::from_msg(m);
  if (!traj.ok()) {
    traj_rejects_.reject(traj.rejection.reason, traj.rejection.detail);
    return;
  }
  log_->debug("trajectory {}: t0 {:.3f} s, {} segments, {:.3f} s, applied at {:.3f} s",
              traj.value->id, traj.value->t0.seconds(), traj.value->segments.size(),
              traj.value->duration_s(), sim_->now().seconds());
  if (auto s = sim_->command(*traj.value); !s.ok()) {
    traj_rejects_.reject("invalid trajectory", s.error().message);
  }
}

void SimNode::on_setpoint(const sage_msgs_msg_dds__Setpoint_& m) {
  monitor_.on_command(m.trajectory_id);
  Setpoint sp = from_msg(m);
  if (!finite(sp)) {
    setpoint_rejects_.reject("non-finite setpoint", "setpoint has NaN/Inf");
  } else if (auto s = sim_->command(sp); !s.ok()) {
    setpoint_rejects_.reject("invalid setpoint", s.error().message);
  }
}

void SimNode::on_status(const sage_msgs_msg_dds__MissionStatus_& m) {
  PlannerStatus s;
  s.stamp = transport::from_msg(m.header.stamp);
  s.state = m.state;
  s.message = std::string(view_string(m.message));
  s.explored_m3 = m.explored_m3;
  s.replan_count = m.replan_count;
  s.last_replan_ms = m.last_replan_ms;
  s.patches_fused = m.patches_fused;
  s.patches_rejected = m.patches_rejected;
  monitor_.on_status(s);
}

void SimNode::drain() {
  decision_r_.take([&](const auto& m, const dds_sample_info_t&) { on_decision(m); });
  objects_r_.take([&](const auto& m, const dds_sample_info_t&) { on_objects(m); });
  hb_r_.take([&](const auto& m, const dds_sample_info_t&) { on_heartbeat(m); });
  ack_r_.take([&](const auto& m, const dds_sample_info_t&) { on_ack(m); });
  traj_r_.take([&](const auto& m, const dds_sample_info_t&) { on_trajectory(m); });
  setpoint_r_.take([&](const auto& m, const dds_sample_info_t&) { on_setpoint(m); });
  status_r_.take([&](const auto& m, const dds_sample_info_t&) { on_status(m); });
}

// ---- the mission ----

void SimNode::publish_latched() {
  const std::string model = "plumb_bob";
  depth_info_w_.write(
      transport::camera_info_msg(intrinsics(sim_->rig().depth), kDepthFrame, model));
  color_info_w_.write(
      transport::camera_info_msg(intrinsics(sim_->rig().color), kColorFrame, model));
  auto gt = transport::zeroed<sage_msgs_msg_dds__SimGroundTruth_>();
  const std::string world = "world";
  gt.header.frame_id = borrow(world);
  gt.header.stamp = transport::to_msg(Simulator::epoch());
  gt.scene = borrow(o_.scene_spec);
  gt.task_box_min = {scene_.task_box.min.x(), scene_.task_box.min.y(), scene_.task_box.min.z()};
  gt.task_box_max = {scene_.task_box.max.x(), scene_.task_box.max.y(), scene_.task_box.max.z()};
  gt.reachable_free_m3 = sim_->reachable_m3();
  std::vector<sage_msgs_msg_dds__SimObject_> objs(scene_.objects.size());
  for (size_t i = 0; i < objs.size(); ++i) {
    const auto& so = scene_.objects[i];
    auto& m = objs[i];
    m = transport::zeroed<sage_msgs_msg_dds__SimObject_>();
    m.instance_id = so.instance_id;
    m.category = borrow(so.category);
    m.asset_id = borrow(so.asset_id);
    m.pose.position = {so.bounds.center.x(), so.bounds.center.y(), so.bounds.center.z()};
    const Eigen::Quaterniond q(so.bounds.R_world_box);
    m.pose.orientation = {q.x(), q.y(), q.z(), q.w()};
    const Eigen::Vector3d size = 2.0 * so.bounds.half_extents;
    m.size = {size.x(), size.y(), size.z()};
  }
  borrow(gt.objects, objs.data(), objs.size());
  gt_w_.write(gt);
}

int SimNode::wait_for_consumers() {
  auto& coordinator = monitor_.coordinator();
  log_->info("lockstep: waiting for consumers ({} required)",
             o_.lockstep_config.required_consumers.size());
  try {
    while (!coordinator.consumers_ready(wall_now())) {
      if (common::stop_requested()) return 0;
      ws_.wait(std::chrono::milliseconds(50));
      drain();
    }
  } catch (const std::exception& e) {
    log_->error("{}", e.what());
    return 3;
  }
  // Every consumer reads the frame announcements: wait until this side has matched their
  // readers too (+1: our own reader), then let discovery settle, so that no volatile sample
  // of frame 0 is published before a consumer can receive it.
  const auto match_deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (hb_w_.raw().matched_readers() < coordinator.consumers().size() + 1 &&
         std::chrono::steady_clock::now() < match_deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  std::string names;
  for (const auto& c : coordinator.consumers()) names += " " + c;
  log_->info("lockstep consumers:{}", names);
  return 0;
}

void SimNode::publish_frame(const SimFrame& f) {
  rosgraph_msgs_msg_dds__Clock_ clk;
  clk.clock = transport::to_msg(f.stamp);
  clock_w_.write(clk);
  odom_w_.write(transport::borrow_msg(f.odometry));
  if (f.has_camera) depth_w_.write(image_msg(f.images.depth.depth_mm, f.stamp, kDepthFrame));
  if (f.has_color) {
    color_w_.write(image_msg(f.images.color.rgb, f.stamp, kColorFrame));
    if (jpeg_w_) {
      const common::Image img = to_common_image(f.images.color.rgb, common::Encoding::kRgb8);
      auto bytes = codec::encode(img, codec::ImageFormat::kJpeg, o_.color_jpeg_quality);
      if (!bytes.ok()) {
        log_->warn("JPEG: {}", bytes.error().message);
      } else {
        static const std::string jpeg_format(codec::format_string(codec::ImageFormat::kJpeg));
        auto m = transport::zeroed<sensor_msgs_msg_dds__CompressedImage_>();
        m.header.stamp = transport::to_msg(f.stamp);
        m.header.frame_id = borrow(kColorFrame);
        m.format = borrow(jpeg_format);
        transport::borrow(m.data, bytes->data(), bytes->size());
        jpeg_w_->write(m);
      }
    }
    instance_w_.write(image_msg(f.images.color.instance, f.stamp, kColorFrame));
    const render::Image& inst = f.images.color.instance;
    for (auto& r : recorders_) {
      r.on_color_frame(f.stamp, inst.data.data(), inst.width, inst.height,
                       static_cast<size_t>(inst.step), f.odometry.T_world_body.position);
    }
  }
  // The frame announcement (components/lockstep/coordinator.h): after the frame's data.
  auto hb = transport::zeroed<sage_msgs_msg_dds__Heartbeat_>();
  hb.header.stamp = transport::to_msg(f.stamp);
  hb.node = borrow(kNode);
  hb.sequence = f.tick;
  hb.lockstep = false;
  hb.has_camera = f.has_camera;
  hb.has_color = f.has_color;
  hb_w_.write(hb);
}

void SimNode::wait_for_frame(const SimFrame& f) {
  if (o_.lockstep) {
    auto& coordinator = monitor_.coordinator();
    coordinator.begin_frame(f.tick, wall_now());
    while (true) {
      drain();
      if (monitor_.may_advance(wall_now())) break;
      if (common::stop_requested()) break;  // ends after this frame
      ws_.wait(std::chrono::milliseconds(20));
    }
    if (coordinator.dropped().size() > dropped_reported_) {
      for (size_t i = dropped_reported_; i < coordinator.dropped().size(); ++i) {
        log_->warn("lockstep: consumer '{}' did not ack within {} s; continuing without it",
                   coordinator.dropped()[i], o_.lockstep_config.ack_timeout_s);
      }
      dropped_reported_ = coordinator.dropped().size();
    }
    return;
  }
  const auto target =
      wall_start_ +
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(
          static_cast<double>(f.tick + 1) * sim_->tick_s() / o_.realtime_factor));
  while (std::chrono::steady_clock::now() < target) {
    ws_.wait(std::min<std::chrono::nanoseconds>(
        std::chrono::milliseconds(5), std::chrono::duration_cast<std::chrono::nanoseconds>(
                                          target - std::chrono::steady_clock::now())));
    drain();
  }
  drain();
}

int SimNode::run() {
  publish_latched();
  if (o_.lockstep) {
    if (const int rc = wait_for_consumers(); rc != 0 || common::stop_requested()) return rc;
  }
  while (true) {
    const SimFrame& f = sim_->step();
    publish_frame(f);
    wait_for_frame(f);
    if (monitor_.mission_end().ended) break;
    if (common::stop_requested()) {  // SIGINT / SIGTERM: end here, and score what was flown
      monitor_.end(sim_->now(), "stopped by a signal");
      break;
    }
    if (sim_->timed_out()) {
      monitor_.end(sim_->now(), "time limit " + std::to_string(o_.sim.max_mission_s) + " s");
      break;
    }
    if (f.tick % 300 == 0) {
      log_->info("t = {:.1f} s, explored (gt) {:.1f} m^3, path {:.1f} m, collisions {}",
                 (f.stamp - Simulator::epoch()).seconds(), sim_->explored_gt_m3(),
                 sim_->vehicle().path_length_m(), sim_->collisions());
    }
  }
  return finish();
}

int SimNode::finish() {
  const MissionEnd& end = monitor_.mission_end();
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count();
  // The explorer writes its final object instances as it ends: wait briefly for them.
  if (objects_r_.raw().matched_writers() > 0) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    do {
      objects_r_.take([&](const auto& m, const dds_sample_info_t&) { on_objects(m); });
      if (found_stamp_ && *found_stamp_ >= end.at) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    } while (std::chrono::steady_clock::now() < until);
    const eval::FoundReport report = eval::match_found(scene_, targets_, found_);
    log_->info(
        "explorer reported {} object instances, {} at >= 0.5 of the running max ({} on a "
        "target); {} of {} targets found",
        found_.size(), report.strong, report.strong_on_targets, report.targets_found,
        report.targets);
    if (!o_.objects_out.empty()) {
      std::ofstream f(o_.objects_out);
      f << "Object instances reported by the explorer for '" << o_.query << "' on " << o_.scene_spec
        << " (normalised similarity >= 0.5), matched to the ground truth:\n\n"
        << eval::found_table(found_, report);
      if (!f) {
        log_->error("cannot write {}", o_.objects_out);
        return 4;
      }
      log_->info("wrote {}", o_.objects_out);
    }
  }
  log_->info("mission ended: {} (sim {:.2f} s, wall {:.2f} s)", end.why,
             (end.at - Simulator::epoch()).seconds(), wall_s);

  // Score the mission up to the instant it ended (lockstep may have run a tick past it).
  eval::MissionInputs in;
  for (const auto& s : sim_->trajectory()) {
    if (s.stamp <= end.at) in.trajectory.push_back(s);
  }
  in.targets = targets_;
  in.end = end.at;
  in.collisions = sim_->collisions();
  in.completed = end.completed;
  in.wall_s = wall_s;
  {
    // Statuses up to the end were written before the planner acked those frames; give the
    // last ones time to arrive (the planner is blocked on the next frame meanwhile).
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(300);
    while (std::chrono::steady_clock::now() < until) {
      drain();
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    in.explored_m3 = monitor_.explored_at_end_m3();
  }
  in.explored_gt_m3 = sim_->explored_gt_m3();
  in.reachable_m3 = sim_->reachable_m3();
  in.reachable_covered = sim_->reachable_covered();
  in.replan_ms = monitor_.replan_ms();
  in.patches_fused = monitor_.patches_fused();
  in.patches_rejected = monitor_.patches_rejected();
  auto metrics = eval::compute_mission_metrics(in);
  if (!metrics.ok()) {
    log_->error("metrics: {}", metrics.error().message);
    return 4;
  }
  for (const auto& c : sim_->vehicle().collisions()) log_->warn("collision: {}", to_string(c));
  std::vector<eval::RunResult> runs{eval::make_run_result(o_.scene_spec, o_.query, o_.planner,
                                                          o_.trial, o_.seed, metrics.value())};
  // A query-agnostic planner's trajectory scored for further queries (the paper reuses
  // FALCON's runs for every query of a scene).
  for (size_t i = 0; i < o_.score_queries.size(); ++i) {
    eval::MissionInputs in_q = in;
    in_q.targets = score_targets_[i];
    auto m = eval::compute_mission_metrics(in_q);
    if (!m.ok()) {
      log_->error("metrics ('{}'): {}", o_.score_queries[i], m.error().message);
      return 4;
    }
    runs.push_back(eval::make_run_result(o_.scene_spec, o_.score_queries[i], o_.planner, o_.trial,
                                         o_.seed, m.value()));
  }
  if (!o_.result_out.empty()) {
    if (auto s = eval::write_results_json(o_.result_out, runs); !s.ok()) {
      log_->error("{}", s.error().message);
      return 4;
    }
    log_->info("wrote {}", o_.result_out);
  }
  if (!o_.trace_out.empty()) {
    decision_r_.take([&](const auto& m, const dds_sample_info_t&) { on_decision(m); });
    std::vector<eval::GoalTrace> traces;
    traces.push_back(recorders_[0].finish({o_.scene_spec, o_.query, o_.planner, o_.trial, o_.seed},
                                          metrics.value()));
    for (size_t i = 0; i < o_.score_queries.size(); ++i) {
      eval::MissionInputs in_q = in;
      in_q.targets = score_targets_[i];
      auto m = eval::compute_mission_metrics(in_q);
      if (!m.ok()) continue;  // reported above
      traces.push_back(recorders_[i + 1].finish(
          {o_.scene_spec, o_.score_queries[i], o_.planner, o_.trial, o_.seed}, m.value()));
    }
    if (auto s = eval::write_goal_traces(o_.trace_out, traces); !s.ok()) {
      log_->error("{}", s.error().message);
      return 4;
    }
    log_->info("wrote {}", o_.trace_out);
  }
  if (!o_.picture_out.empty()) {
    if (auto s = eval::write_top_down_png(o_.picture_out, scene_, targets_, in.trajectory,
                                          metrics->thresholds, {}, found_);
        !s.ok()) {
      log_->error("{}", s.error().message);
      return 4;
    }
    log_->info("wrote {}", o_.picture_out);
  }
  traj_rejects_.log_summary();
  setpoint_rejects_.log_summary();
  decision_rejects_.log_summary();
  return 0;
}

int run_sim_node(const SimNodeOptions& o, const transport::DomainOptions& dds) {
  auto log = common::logger(kNode);
  common::install_stop_handlers();  // idempotent (node_main installs them too)
  transport::Participant p(dds);
  auto node = SimNode::create(o, p);
  if (!node.ok()) {
    log->error("{}", node.error().message);
    return 2;
  }
  return (*node)->run();
}

}  // namespace sage::sim
