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
#include "components/common/log.h"
#include "components/common/stop_signal.h"
#include "components/transport/convert.h"
#include "components/transport/endpoint.h"
#include "components/transport/sequence.h"
#include "components/transport/waitset.h"
#include "sim/eval/goal_trace.h"
#include "sim/eval/results.h"
#include "sim/eval/topdown.h"
#include "sim/scene/categories.h"

namespace sage::sim {
namespace {

using transport::borrow;
using transport::view;
using transport::view_string;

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

common::PinholeIntrinsics intrinsics(const render::PinholeCamera& c) {
  return {c.width, c.height, c.fx, c.fy, c.cx, c.cy};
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

struct MissionEnd {
  bool ended = false;
  bool completed = false;
  common::Time at;
  std::string why;
};

}  // namespace

int run_sim_node(const SimNodeOptions& o, const transport::DomainOptions& dds) {
  auto log = common::logger("sage-sim");
  const auto wall_start = std::chrono::steady_clock::now();
  auto wall_now = [&] {
    return common::Time::from_nanoseconds(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                              std::chrono::steady_clock::now() - wall_start)
                                              .count());
  };

  auto scene = load_scene(o.scene_spec);
  if (!scene.ok()) {
    log->error("{}", scene.error().message);
    return 2;
  }
  // Targets of the query and of every further query scored (explicit --targets override
  // them all); checked before the mission flies.
  std::vector<std::vector<eval::TargetObject>> score_targets;
  for (const std::string& q : o.score_queries) {
    auto cats = CategoryTable::default_table().relevant_categories(
        q, std::vector<std::string>(o.targets.begin(), o.targets.end()));
    if (!cats.ok()) {
      log->error("{}", cats.error().message);
      return 2;
    }
    score_targets.push_back(eval::relevant_targets(scene.value(), cats.value()));
  }
  auto categories = CategoryTable::default_table().relevant_categories(
      o.query, std::vector<std::string>(o.targets.begin(), o.targets.end()));
  if (!categories.ok()) {
    log->error("{}", categories.error().message);
    return 2;
  }
  const auto targets = eval::relevant_targets(scene.value(), categories.value());
  auto start = seeded_start(scene.value(), o.seed, o.sim.start_height_m);
  if (!start.ok()) {
    log->error("{}", start.error().message);
    return 2;
  }
  log->info(
      "scene {}: {} objects, {} relevant to '{}'; start ({:.2f}, {:.2f}, {:.2f}) yaw {:.1f} deg",
      o.scene_spec, scene->objects.size(), targets.size(), o.query, start->position.x(),
      start->position.y(), start->position.z(), start->yaw * 180.0 / common::kPi);
  {
    const auto& b = scene->task_box;
    log->info("task box of the scene (for ./sage mission start): --box {:.2f},{:.2f},{:.2f},{:.2f},{:.2f},{:.2f}",
              b.min.x(), b.min.y(), b.min.z(), b.max.x(), b.max.y(), b.max.z());
  }
  log->info("config:\n{}", common::describe_config(o.sim));
  auto created = Simulator::create(scene.value(), start.value(), o.sim, o.seed);
  if (!created.ok()) {
    log->error("{}", created.error().message);
    return 2;
  }
  Simulator& sim = *created.value();

  transport::Participant p(dds);
  namespace t = transport::topics;
  transport::Writer<rosgraph_msgs_msg_dds__Clock_> clock_w(p, t::kClock);
  transport::Writer<nav_msgs_msg_dds__Odometry_> odom_w(p, t::kOdometry);
  transport::Writer<sensor_msgs_msg_dds__Image_> depth_w(p, t::kDepth);
  transport::Writer<sensor_msgs_msg_dds__CameraInfo_> depth_info_w(p, t::kDepthInfo);
  transport::Writer<sensor_msgs_msg_dds__Image_> color_w(p, t::kColor);
  transport::Writer<sensor_msgs_msg_dds__CameraInfo_> color_info_w(p, t::kColorInfo);
  transport::Writer<sensor_msgs_msg_dds__Image_> instance_w(p, t::kSimInstance);
  std::optional<transport::Writer<sensor_msgs_msg_dds__CompressedImage_>> jpeg_w;
  if (o.color_jpeg_quality > 0) jpeg_w.emplace(p, t::kColorCompressed);
  const std::string jpeg_format(codec::format_string(codec::ImageFormat::kJpeg));
  transport::Writer<sage_msgs_msg_dds__SimGroundTruth_> gt_w(p, t::kSimGroundTruth);
  transport::Writer<sage_msgs_msg_dds__Heartbeat_> hb_w(p, t::kLockstepHeartbeat);
  transport::Reader<sage_msgs_msg_dds__PolyTrajectory_> traj_r(p, t::kTrajectory);
  transport::Reader<sage_msgs_msg_dds__Setpoint_> setpoint_r(p, t::kSetpoint);
  transport::Reader<sage_msgs_msg_dds__MissionStatus_> status_r(p, t::kMissionStatus);
  transport::Reader<sage_msgs_msg_dds__Heartbeat_> hb_r(p, t::kLockstepHeartbeat);
  transport::Reader<sage_msgs_msg_dds__Ack_> ack_r(p, t::kLockstepAck);
  // The explorer's object instances (sage / semantics), for the picture.
  transport::Reader<sage_msgs_msg_dds__ObjectInstances_> objects_r(p, t::kObjects);
  // The explorer's decisions (goal trace), one recorder per scored query.
  transport::Reader<sage_msgs_msg_dds__GoalDecision_> decision_r(p, t::kGoalDecision);
  common::RejectCounter decision_rejects(log, "goal decision");
  std::vector<eval::TraceRecorder> recorders;
  recorders.emplace_back(scene.value(), targets, Simulator::epoch());
  for (const auto& st : score_targets)
    recorders.emplace_back(scene.value(), st, Simulator::epoch());
  auto take_decisions = [&] {
    decision_r.take([&](const sage_msgs_msg_dds__GoalDecision_& m, const dds_sample_info_t&) {
      auto d = transport::from_msg(m);
      if (!d.ok()) {
        decision_rejects.reject(d.rejection.reason, d.rejection.detail);
        return;
      }
      for (auto& r : recorders) r.on_decision(*d.value);
    });
  };
  std::vector<eval::FoundObject> found;
  std::optional<common::Time> found_stamp;
  auto take_objects = [&] {
    objects_r.take([&](const sage_msgs_msg_dds__ObjectInstances_& m, const dds_sample_info_t&) {
      found.clear();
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
        found.push_back(f);
      }
      found_stamp = transport::from_msg(m.header.stamp);
      for (auto& r : recorders) r.on_objects(*found_stamp, found);
    });
  };
  transport::WaitSet ws(p);
  for (auto* r : {&traj_r.raw(), &setpoint_r.raw(), &status_r.raw(), &hb_r.raw(), &ack_r.raw(),
                  &decision_r.raw(), &objects_r.raw()}) {
    ws.attach(*r, 0);
  }
  common::RejectCounter traj_rejects(log, "trajectory");
  common::RejectCounter setpoint_rejects(log, "setpoint");

  // Latched: camera info and ground truth.
  const std::string model = "plumb_bob";
  depth_info_w.write(transport::camera_info_msg(intrinsics(sim.rig().depth), kDepthFrame, model));
  color_info_w.write(transport::camera_info_msg(intrinsics(sim.rig().color), kColorFrame, model));
  {
    auto gt = transport::zeroed<sage_msgs_msg_dds__SimGroundTruth_>();
    const std::string world = "world";
    gt.header.frame_id = borrow(world);
    gt.header.stamp = transport::to_msg(Simulator::epoch());
    gt.scene = borrow(o.scene_spec);
    gt.task_box_min = {scene->task_box.min.x(), scene->task_box.min.y(), scene->task_box.min.z()};
    gt.task_box_max = {scene->task_box.max.x(), scene->task_box.max.y(), scene->task_box.max.z()};
    gt.reachable_free_m3 = sim.reachable_m3();
    std::vector<sage_msgs_msg_dds__SimObject_> objs(scene->objects.size());
    for (size_t i = 0; i < objs.size(); ++i) {
      const auto& so = scene->objects[i];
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
    gt_w.write(gt);
  }

  lockstep::LockstepCoordinator coordinator(o.lockstep_config);
  std::map<std::string, uint32_t> acked_command_id;
  uint32_t newest_command_id = 0;
  MissionEnd end;
  // The planner's explored volume by status stamp: the score takes the newest at or before
  // the end, whatever DDS delivered by the time the loop stopped (deterministic).
  std::map<int64_t, double> explored_by_stamp;
  uint32_t replan_count = 0;
  int64_t patches_fused = 0, patches_rejected = 0;  // the planner's, from its status
  std::vector<double> replan_ms;
  uint64_t hb_seq = 0;

  auto drain = [&] {
    take_decisions();
    take_objects();
    hb_r.take([&](const sage_msgs_msg_dds__Heartbeat_& m, const dds_sample_info_t&) {
      const std::string node(view_string(m.node));
      if (node != "sage-sim" && m.lockstep) coordinator.on_heartbeat(node, wall_now());
    });
    ack_r.take([&](const sage_msgs_msg_dds__Ack_& m, const dds_sample_info_t&) {
      const std::string node(view_string(m.node));
      coordinator.on_ack(node, m.frame);
      auto& id = acked_command_id[node];
      id = std::max(id, m.last_command_id);
    });
    traj_r.take([&](const sage_msgs_msg_dds__PolyTrajectory_& m, const dds_sample_info_t&) {
      newest_command_id = std::max(newest_command_id, m.trajectory_id);
      auto traj = transport::from_msg(m);
      if (!traj.ok()) {
        traj_rejects.reject(traj.rejection.reason, traj.rejection.detail);
        return;
      }
      log->debug("trajectory {}: t0 {:.3f} s, {} segments, {:.3f} s, applied at {:.3f} s",
                 traj.value->id, traj.value->t0.seconds(), traj.value->segments.size(),
                 traj.value->duration_s(), sim.now().seconds());
      if (auto s = sim.command(*traj.value); !s.ok()) {
        traj_rejects.reject("invalid trajectory", s.error().message);
      }
    });
    setpoint_r.take([&](const sage_msgs_msg_dds__Setpoint_& m, const dds_sample_info_t&) {
      newest_command_id = std::max(newest_command_id, m.trajectory_id);
      Setpoint sp = from_msg(m);
      if (!finite(sp)) {
        setpoint_rejects.reject("non-finite setpoint", "setpoint has NaN/Inf");
      } else if (auto s = sim.command(sp); !s.ok()) {
        setpoint_rejects.reject("invalid setpoint", s.error().message);
      }
    });
    status_r.take([&](const sage_msgs_msg_dds__MissionStatus_& m, const dds_sample_info_t&) {
      explored_by_stamp[transport::from_msg(m.header.stamp).nanoseconds()] = m.explored_m3;
      patches_fused = std::max<int64_t>(patches_fused, m.patches_fused);
      patches_rejected = std::max<int64_t>(patches_rejected, m.patches_rejected);
      if (m.replan_count > replan_count) {
        replan_count = m.replan_count;
        replan_ms.push_back(m.last_replan_ms);
      }
      if (end.ended) return;
      const auto state = m.state;
      if (state == sage_msgs_msg_dds__MissionStatus_Constants_FINISHED ||
          state == sage_msgs_msg_dds__MissionStatus_Constants_STOPPED ||
          state == sage_msgs_msg_dds__MissionStatus_Constants_FAILED) {
        end.ended = true;
        end.completed = state == sage_msgs_msg_dds__MissionStatus_Constants_FINISHED;
        end.at = transport::from_msg(m.header.stamp);
        end.why = "planner reported state " + std::to_string(state) + ": " +
                  std::string(view_string(m.message));
      }
    });
  };

  if (o.lockstep) {
    log->info("lockstep: waiting for consumers ({} required)",
              o.lockstep_config.required_consumers.size());
    try {
      while (!coordinator.consumers_ready(wall_now())) {
        if (common::stop_requested()) return 0;
        ws.wait(std::chrono::milliseconds(50));
        drain();
      }
    } catch (const std::exception& e) {
      log->error("{}", e.what());
      return 3;
    }
    // Every consumer reads the frame announcements: wait until this side has matched
    // their readers too (+1: our own reader), then let discovery settle, so that no
    // volatile sample of frame 0 is published before a consumer can receive it.
    const auto match_deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (hb_w.raw().matched_readers() < coordinator.consumers().size() + 1 &&
           std::chrono::steady_clock::now() < match_deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    std::string names;
    for (const auto& c : coordinator.consumers()) names += " " + c;
    log->info("lockstep consumers:{}", names);
  }

  const double tick_s = sim.tick_s();
  size_t dropped_reported = 0;
  while (true) {
    const SimFrame& f = sim.step();
    rosgraph_msgs_msg_dds__Clock_ clk;
    clk.clock = transport::to_msg(f.stamp);
    clock_w.write(clk);
    odom_w.write(transport::borrow_msg(f.odometry));
    if (f.has_camera) {
      depth_w.write(image_msg(f.images.depth.depth_mm, f.stamp, kDepthFrame));
    }
    if (f.has_color) {
      color_w.write(image_msg(f.images.color.rgb, f.stamp, kColorFrame));
      if (jpeg_w) {
        const render::Image& rgb = f.images.color.rgb;
        common::Image img =
            common::Image::create(static_cast<uint32_t>(rgb.width),
                                  static_cast<uint32_t>(rgb.height), common::Encoding::kRgb8);
        for (int v = 0; v < rgb.height; ++v) {
          std::memcpy(img.data.data() + static_cast<size_t>(v) * img.step,
                      rgb.data.data() + static_cast<size_t>(v) * rgb.step, img.step);
        }
        auto bytes = codec::encode(img, codec::ImageFormat::kJpeg, o.color_jpeg_quality);
        if (!bytes.ok()) {
          log->warn("JPEG: {}", bytes.error().message);
        } else {
          auto m = transport::zeroed<sensor_msgs_msg_dds__CompressedImage_>();
          m.header.stamp = transport::to_msg(f.stamp);
          m.header.frame_id = borrow(kColorFrame);
          m.format = borrow(jpeg_format);
          transport::borrow(m.data, bytes->data(), bytes->size());
          jpeg_w->write(m);
        }
      }
      instance_w.write(image_msg(f.images.color.instance, f.stamp, kColorFrame));
      const render::Image& inst = f.images.color.instance;
      for (auto& r : recorders) {
        r.on_color_frame(f.stamp, inst.data.data(), inst.width, inst.height,
                         static_cast<size_t>(inst.step), f.odometry.T_world_body.position);
      }
    }
    auto hb = transport::zeroed<sage_msgs_msg_dds__Heartbeat_>();
    const std::string me = "sage-sim";
    hb.header.stamp = transport::to_msg(f.stamp);
    hb.node = borrow(me);
    hb.sequence = f.tick;
    hb.lockstep = false;
    hb.has_camera = f.has_camera;
    hb.has_color = f.has_color;
    hb_w.write(hb);
    ++hb_seq;

    if (o.lockstep) {
      coordinator.begin_frame(f.tick, wall_now());
      while (true) {
        drain();
        bool commands_in = true;
        for (const auto& [node, id] : acked_command_id) {
          if (id > newest_command_id) commands_in = false;
        }
        if (coordinator.may_advance(wall_now()) && commands_in) break;
        if (common::stop_requested()) break;  // ends below, after this frame
        ws.wait(std::chrono::milliseconds(20));
      }
      if (coordinator.dropped().size() > dropped_reported) {
        for (size_t i = dropped_reported; i < coordinator.dropped().size(); ++i) {
          log->warn("lockstep: consumer '{}' did not ack within {} s; continuing without it",
                    coordinator.dropped()[i], o.lockstep_config.ack_timeout_s);
        }
        dropped_reported = coordinator.dropped().size();
      }
    } else {
      const auto target =
          wall_start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                           std::chrono::duration<double>(static_cast<double>(f.tick + 1) * tick_s /
                                                         o.realtime_factor));
      while (std::chrono::steady_clock::now() < target) {
        ws.wait(std::min<std::chrono::nanoseconds>(
            std::chrono::milliseconds(5), std::chrono::duration_cast<std::chrono::nanoseconds>(
                                              target - std::chrono::steady_clock::now())));
        drain();
      }
      drain();
    }
    if (end.ended) break;
    if (common::stop_requested()) {  // SIGINT / SIGTERM: end here, and score what was flown
      end = {true, false, sim.now(), "stopped by a signal"};
      break;
    }
    if (sim.timed_out()) {
      end = {true, false, sim.now(), "time limit " + std::to_string(o.sim.max_mission_s) + " s"};
      break;
    }
    if (f.tick % 300 == 0) {
      log->info("t = {:.1f} s, explored (gt) {:.1f} m^3, path {:.1f} m, collisions {}",
                (f.stamp - Simulator::epoch()).seconds(), sim.explored_gt_m3(),
                sim.vehicle().path_length_m(), sim.collisions());
    }
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  // The explorer writes its final object instances as it ends: wait briefly for them.
  if (objects_r.raw().matched_writers() > 0) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    do {
      take_objects();
      if (found_stamp && *found_stamp >= end.at) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    } while (std::chrono::steady_clock::now() < until);
    const eval::FoundReport report = eval::match_found(scene.value(), targets, found);
    log->info(
        "explorer reported {} object instances, {} at >= 0.5 of the running max ({} on a "
        "target); {} of {} targets found",
        found.size(), report.strong, report.strong_on_targets, report.targets_found,
        report.targets);
    if (!o.objects_out.empty()) {
      std::ofstream f(o.objects_out);
      f << "Object instances reported by the explorer for '" << o.query << "' on " << o.scene_spec
        << " (normalised similarity >= 0.5), matched to the ground truth:\n\n"
        << eval::found_table(found, report);
      if (!f) {
        log->error("cannot write {}", o.objects_out);
        return 4;
      }
      log->info("wrote {}", o.objects_out);
    }
  }
  log->info("mission ended: {} (sim {:.2f} s, wall {:.2f} s)", end.why,
            (end.at - Simulator::epoch()).seconds(), wall_s);

  // Score the mission up to the instant it ended (lockstep may have run a tick past it).
  eval::MissionInputs in;
  for (const auto& s : sim.trajectory()) {
    if (s.stamp <= end.at) in.trajectory.push_back(s);
  }
  in.targets = targets;
  in.end = end.at;
  in.collisions = sim.collisions();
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
    auto it = explored_by_stamp.upper_bound(end.at.nanoseconds());
    in.explored_m3 = it == explored_by_stamp.begin() ? 0.0 : std::prev(it)->second;
  }
  in.explored_gt_m3 = sim.explored_gt_m3();
  in.reachable_m3 = sim.reachable_m3();
  in.reachable_covered = sim.reachable_covered();
  in.replan_ms = replan_ms;
  in.patches_fused = patches_fused;
  in.patches_rejected = patches_rejected;
  auto metrics = eval::compute_mission_metrics(in);
  if (!metrics.ok()) {
    log->error("metrics: {}", metrics.error().message);
    return 4;
  }
  for (const auto& c : sim.vehicle().collisions()) log->warn("collision: {}", to_string(c));
  std::vector<eval::RunResult> runs{
      eval::make_run_result(o.scene_spec, o.query, o.planner, o.trial, o.seed, metrics.value())};
  // A query-agnostic planner's trajectory scored for further queries (the paper reuses
  // FALCON's runs for every query of a scene).
  for (size_t i = 0; i < o.score_queries.size(); ++i) {
    eval::MissionInputs in_q = in;
    in_q.targets = score_targets[i];
    auto m = eval::compute_mission_metrics(in_q);
    if (!m.ok()) {
      log->error("metrics ('{}'): {}", o.score_queries[i], m.error().message);
      return 4;
    }
    runs.push_back(eval::make_run_result(o.scene_spec, o.score_queries[i], o.planner, o.trial,
                                         o.seed, m.value()));
  }
  if (!o.result_out.empty()) {
    if (auto s = eval::write_results_json(o.result_out, runs); !s.ok()) {
      log->error("{}", s.error().message);
      return 4;
    }
    log->info("wrote {}", o.result_out);
  }
  if (!o.trace_out.empty()) {
    take_decisions();
    std::vector<eval::GoalTrace> traces;
    traces.push_back(
        recorders[0].finish({o.scene_spec, o.query, o.planner, o.trial, o.seed}, metrics.value()));
    for (size_t i = 0; i < o.score_queries.size(); ++i) {
      eval::MissionInputs in_q = in;
      in_q.targets = score_targets[i];
      auto m = eval::compute_mission_metrics(in_q);
      if (!m.ok()) continue;  // reported above
      traces.push_back(recorders[i + 1].finish(
          {o.scene_spec, o.score_queries[i], o.planner, o.trial, o.seed}, m.value()));
    }
    if (auto s = eval::write_goal_traces(o.trace_out, traces); !s.ok()) {
      log->error("{}", s.error().message);
      return 4;
    }
    log->info("wrote {}", o.trace_out);
  }
  if (!o.picture_out.empty()) {
    if (auto s = eval::write_top_down_png(o.picture_out, scene.value(), targets, in.trajectory,
                                          metrics->thresholds, {}, found);
        !s.ok()) {
      log->error("{}", s.error().message);
      return 4;
    }
    log->info("wrote {}", o.picture_out);
  }
  traj_rejects.log_summary();
  setpoint_rejects.log_summary();
  decision_rejects.log_summary();
  return 0;
}

}  // namespace sage::sim
