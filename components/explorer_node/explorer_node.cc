#include "components/explorer_node/explorer_node.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <map>
#include <thread>
#include <vector>

#include "components/common/geometry.h"
#include "components/common/log.h"
#include "components/mapping/octomap_io.h"
#include "components/mapping_dds/octomap_publisher.h"
#include "components/mission/mission.h"
#include "components/transport/convert.h"
#include "components/transport/endpoint.h"
#include "components/transport/sequence.h"
#include "components/transport/topics.h"
#include "components/transport/waitset.h"

namespace sage::explorer {

namespace {

using common::Time;
using transport::borrow;
using transport::view_string;

const std::string kNode = "sage-explorer";
const std::string kClipNode = "sage-clip-server";
const std::string kWorld = "world";
const std::string kEmpty;
// Lockstep: how long the CLIP server may be silent (no heartbeat) while a frame waits for its
// Ack / patches before the frame goes on without them (a dead server; a slow one is waited
// for, so that load never changes a mission).
constexpr std::chrono::seconds kClipLockstepTimeout{5};

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop = true; }

// CameraInfo -> intrinsics (k = [fx 0 cx; 0 fy cy; 0 0 1]); validated by the explorer.
common::PinholeIntrinsics intrinsics(const sensor_msgs_msg_dds__CameraInfo_& m) {
  common::PinholeIntrinsics K;
  K.width = static_cast<int>(m.width);
  K.height = static_cast<int>(m.height);
  K.fx = m.k[0];
  K.cx = m.k[2];
  K.fy = m.k[4];
  K.cy = m.k[5];
  return K;
}

// Owns the strings / sequences a MarkerArray borrows until it is written.
class MarkerBuilder {
 public:
  explicit MarkerBuilder(Time stamp) : stamp_(stamp) {}

  void add(const std::string& ns, int32_t id, int32_t type, double scale, float r, float g, float b,
           const std::vector<Eigen::Vector3d>& points) {
    ns_.push_back(std::make_unique<std::string>(ns));
    auto pts = std::make_unique<std::vector<geometry_msgs_msg_dds__Point_>>();
    for (const auto& p : points) pts->push_back({p.x(), p.y(), p.z()});
    visualization_msgs_msg_dds__Marker_ m;
    std::memset(&m, 0, sizeof(m));
    m.header.stamp = transport::to_msg(stamp_);
    m.header.frame_id = borrow(kWorld);
    m.ns = borrow(*ns_.back());
    m.id = id;
    m.type = type;
    m.action = visualization_msgs_msg_dds__Marker_Constants_ADD;
    m.pose.orientation.w = 1.0;
    m.scale = {scale, scale, scale};
    m.color = {r, g, b, 1.0f};
    m.text = borrow(empty_);
    m.texture_resource = borrow(empty_);
    m.mesh_resource = borrow(empty_);
    m.texture.header.frame_id = borrow(empty_);
    m.texture.format = borrow(empty_);
    transport::borrow(m.points, pts->data(), pts->size());
    points_.push_back(std::move(pts));
    markers_.push_back(m);
  }
  // An axis-aligned box (CUBE marker centred at `center`, full extents `size`).
  void add_box(const std::string& ns, int32_t id, const Eigen::Vector3d& center,
               const Eigen::Vector3d& size, float r, float g, float b, float a) {
    add(ns, id, visualization_msgs_msg_dds__Marker_Constants_CUBE, 1.0, r, g, b, {});
    auto& m = markers_.back();
    m.pose.position = {center.x(), center.y(), center.z()};
    m.scale = {size.x(), size.y(), size.z()};
    m.color.a = a;
  }
  void delete_all() {
    add("", 0, visualization_msgs_msg_dds__Marker_Constants_POINTS, 1.0, 0, 0, 0, {});
    markers_.back().action = visualization_msgs_msg_dds__Marker_Constants_DELETEALL;
  }
  visualization_msgs_msg_dds__MarkerArray_ message() {
    visualization_msgs_msg_dds__MarkerArray_ a;
    std::memset(&a, 0, sizeof(a));
    transport::borrow(a.markers, markers_.data(), markers_.size());
    return a;
  }

 private:
  Time stamp_;
  const std::string empty_;
  std::vector<std::unique_ptr<std::string>> ns_;
  std::vector<std::unique_ptr<std::vector<geometry_msgs_msg_dds__Point_>>> points_;
  std::vector<visualization_msgs_msg_dds__Marker_> markers_;
};

}  // namespace

int run_explorer_node(const ExplorerNodeOptions& o, const transport::DomainOptions& dds) {
  auto log = common::logger(kNode);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  // Lockstep: plan durations on the simulated clock (set to each odometry stamp), so they
  // are 0 and the future offset is the same in every run. Real time: the wall clock.
  common::ManualClock sim_clock;
  common::WallClock wall_clock;
  const common::Clock& planning_clock =
      o.lockstep ? static_cast<const common::Clock&>(sim_clock) : wall_clock;
  // Lockstep: no wall-clock caps in the optimisers, so that a mission repeats exactly
  // whatever the machine's load (real time keeps them: a plan must not take too long).
  const ExplorerConfig config = o.lockstep ? without_wall_clock_caps(o.config) : o.config;
  auto created = Explorer::create(config, planning_clock);
  if (!created.ok()) {
    log->error("{}", created.error().message);
    return 2;
  }
  Explorer& ex = created.value();
  log->info("configuration:\n{}", common::describe_config(config));
  if (o.lockstep) log->info("lockstep: optimiser wall-clock caps off (iteration caps only)");

  transport::Participant p(dds);
  namespace t = transport::topics;
  transport::Reader<sensor_msgs_msg_dds__Image_> depth_r(p, t::kDepth);
  transport::Reader<sensor_msgs_msg_dds__CameraInfo_> info_r(p, t::kDepthInfo);
  transport::Reader<nav_msgs_msg_dds__Odometry_> odom_r(p, t::kOdometry);
  transport::Reader<sage_msgs_msg_dds__MissionCommand_> cmd_r(p, t::kMissionCommand);
  transport::Reader<sage_msgs_msg_dds__Heartbeat_> hb_r(p, t::kLockstepHeartbeat);
  transport::Writer<sage_msgs_msg_dds__Heartbeat_> hb_w(p, t::kLockstepHeartbeat);
  transport::Writer<sage_msgs_msg_dds__Ack_> ack_w(p, t::kLockstepAck);
  transport::Writer<sage_msgs_msg_dds__PolyTrajectory_> traj_w(p, t::kTrajectory);
  std::optional<transport::Writer<sage_msgs_msg_dds__Setpoint_>> setpoint_w;
  if (o.setpoint_rate_hz > 0.0) setpoint_w.emplace(p, t::kSetpoint);
  std::optional<Time> last_setpoint;
  transport::Writer<sage_msgs_msg_dds__MissionStatus_> status_w(p, t::kMissionStatus);
  transport::Writer<visualization_msgs_msg_dds__MarkerArray_> markers_w(p, t::kMarkers);
  // SAGE: CLIP server inputs / outputs (planners sage and semantics).
  transport::Reader<sage_msgs_msg_dds__PatchEmbeddings_> patches_r(p, t::kPatches);
  transport::Reader<sage_msgs_msg_dds__QueryEmbedding_> qemb_r(p, t::kQueryEmbedding);
  transport::Reader<sensor_msgs_msg_dds__CameraInfo_> color_info_r(p, t::kColorInfo);
  transport::Reader<sage_msgs_msg_dds__Ack_> ack_r(p, t::kLockstepAck);
  transport::Writer<sage_msgs_msg_dds__TextQuery_> query_w(p, t::kTextQuery);
  transport::Writer<sage_msgs_msg_dds__ObjectInstances_> objects_w(p, t::kObjects);
  transport::Writer<sage_msgs_msg_dds__GoalDecision_> decision_w(p, t::kGoalDecision);
  auto octomap = mapping::OctomapPublisher::create(p, {});
  if (!octomap.ok()) {
    log->error("{}", octomap.error().message);
    return 2;
  }
  transport::WaitSet ws(p);
  for (auto* r : {&depth_r.raw(), &info_r.raw(), &odom_r.raw(), &cmd_r.raw(), &hb_r.raw(),
                  &patches_r.raw(), &qemb_r.raw(), &color_info_r.raw(), &ack_r.raw()}) {
    ws.attach(*r, 0);
  }
  common::RejectCounter depth_rejects(log, "depth image");
  common::RejectCounter info_rejects(log, "camera info");
  common::RejectCounter odom_rejects(log, "odometry");
  common::RejectCounter cmd_rejects(log, "mission command");
  common::RejectCounter patch_rejects(log, "patch embeddings");
  common::RejectCounter query_rejects(log, "query embedding");
  common::RejectCounter clip_waits(log, "clip lockstep");
  struct Announced {
    uint64_t frame = 0;
    bool has_camera = false;
  };
  std::map<int64_t, Announced> announced;  // lockstep: sim frames by stamp (ns)
  std::map<int64_t, std::optional<common::Odometry>> odom_q;
  std::map<int64_t, std::optional<common::Image>> depth_q;
  // SAGE inputs by stamp (ns); a message that failed conversion is queued empty.
  std::map<int64_t, std::shared_ptr<const clip::PatchEmbeddings>> patch_q;
  std::map<int64_t, uint32_t> clip_acks;  // lockstep: the CLIP server's Ack_.outputs by stamp
  bool clip_lockstep = false;             // the CLIP server takes part in lockstep
  // Lockstep: when the current tick started waiting for the CLIP server (epoch = not waiting).
  std::chrono::steady_clock::time_point clip_wait_since{};
  std::chrono::steady_clock::time_point clip_heard{};  // the CLIP server's last heartbeat
  uint32_t query_id = 0;  // TextQuery_.query_id of the query the explorer waits for / uses
  bool start_failed = false;
  auto last_status_wall = std::chrono::steady_clock::now() - std::chrono::hours(1);

  uint32_t last_traj_id = 0;
  std::optional<Time> now;  // newest odometry stamp: the explorer's time line
  Time last_status = Time::from_nanoseconds(0);
  bool status_sent = false;
  bool ended = false;
  bool pending_start = o.start.has_value();
  uint64_t hb_seq = 0;
  uint64_t replans_from_odometry = 0;  // logged when it grows
  auto last_hb_wall = std::chrono::steady_clock::now() - std::chrono::hours(1);

  auto publish_status = [&](Time stamp) {
    const ExplorerStatus& s = ex.status();
    sage_msgs_msg_dds__MissionStatus_ m;
    std::memset(&m, 0, sizeof(m));
    m.header.stamp = transport::to_msg(stamp);
    m.header.frame_id = borrow(kWorld);
    m.mission_id = borrow(s.mission_id);
    m.state = static_cast<uint8_t>(s.state);
    m.planner = borrow(s.planner);
    m.query = borrow(s.query);
    m.elapsed_s = s.elapsed_s;
    m.explored_m3 = s.explored_m3;
    m.frontier_count = s.frontier_count;
    m.replan_count = s.replan_count;
    m.last_replan_ms = static_cast<float>(s.last_replan_ms);
    std::vector<sage_msgs_msg_dds__StageTiming_> st(s.last_stages.size());
    for (size_t i = 0; i < st.size(); ++i) {
      st[i].name = borrow(s.last_stages[i].stage);
      st[i].duration_ms = static_cast<float>(s.last_stages[i].ms);
    }
    transport::borrow(m.stage_timings, st.data(), st.size());
    m.message = borrow(s.message);
    m.patches_fused = static_cast<uint32_t>(s.patches_fused);
    m.patches_rejected = static_cast<uint32_t>(s.patches_rejected);
    std::vector<sage_msgs_msg_dds__ReasonCount_> rc;
    for (const auto& [reason, count] : s.patch_rejections) {
      rc.push_back({borrow(reason), static_cast<uint32_t>(count)});
    }
    transport::borrow(m.patch_rejections, rc.data(), rc.size());
    status_w.write(m);
    last_status = stamp;
    last_status_wall = std::chrono::steady_clock::now();
    status_sent = true;
  };
  auto publish_trajectory = [&](const trajectory::PolyTrajectory& tr) {
    traj_w.write(transport::PolyTrajectoryMsg(tr, kWorld).get());
    last_traj_id = tr.id;
  };

  auto request_query = [&](const std::string& text, Time stamp) {
    sage_msgs_msg_dds__TextQuery_ q;
    std::memset(&q, 0, sizeof(q));
    q.header.stamp = transport::to_msg(stamp);
    q.header.frame_id = borrow(kEmpty);
    q.query_id = ++query_id;
    q.text = borrow(text);
    query_w.write(q);
    log->info("query '{}' (id {}) sent to the CLIP server", text, query_id);
  };
  auto publish_objects = [&](Time stamp) {
    const auto* sem = ex.semantics();
    if (sem == nullptr) return;
    const auto& mem = sem->memory();
    std::vector<sage_msgs_msg_dds__ObjectInstance_> v;
    v.reserve(mem.instances().size());
    for (const auto& inst : mem.instances()) {
      sage_msgs_msg_dds__ObjectInstance_ oi;
      std::memset(&oi, 0, sizeof(oi));
      oi.id = static_cast<uint32_t>(inst.id);
      oi.centroid = {inst.centroid_m.x(), inst.centroid_m.y(), inst.centroid_m.z()};
      oi.box_min = {inst.box_m.min.x(), inst.box_m.min.y(), inst.box_m.min.z()};
      oi.box_max = {inst.box_m.max.x(), inst.box_m.max.y(), inst.box_m.max.z()};
      oi.voxel_count = static_cast<uint32_t>(inst.voxel_count());
      oi.similarity = inst.similarity;
      oi.similarity_normalized = inst.normalized_similarity;
      oi.first_seen = transport::to_msg(inst.first_seen);
      oi.last_seen = transport::to_msg(inst.last_seen);
      if (auto it = ex.instance_reach().find(inst.id); it != ex.instance_reach().end()) {
        oi.reached_1m = it->second.within_1m;
        oi.reached_1_5m = it->second.within_1_5m;
      }
      v.push_back(oi);
    }
    const std::string query = ex.status().query;
    sage_msgs_msg_dds__ObjectInstances_ m;
    std::memset(&m, 0, sizeof(m));
    m.header.stamp = transport::to_msg(stamp);
    m.header.frame_id = borrow(kWorld);
    m.query = borrow(query);
    m.running_max_similarity = mem.running_max();
    transport::borrow(m.instances, v.data(), v.size());
    objects_w.write(m);
  };

  auto publish_markers = [&](Time stamp) {
    const auto* mgr = ex.manager();
    if (mgr == nullptr) return;
    MarkerBuilder b(stamp);
    b.delete_all();
    std::vector<Eigen::Vector3d> vps;
    int32_t id = 0;
    for (const planning::Frontier* f : mgr->frontiers().frontiers()) {
      const float hue = static_cast<float>((f->id * 37) % 100) / 100.0f;
      b.add("frontiers", id++, visualization_msgs_msg_dds__Marker_Constants_CUBE_LIST, 0.1, hue,
            1.0f - hue, 0.5f, f->downsampled_m);
      if (!f->viewpoints.empty()) vps.push_back(f->viewpoints.front().position_m);
    }
    b.add("viewpoints", 0, visualization_msgs_msg_dds__Marker_Constants_SPHERE_LIST, 0.2, 0.1f,
          0.4f, 1.0f, vps);
    if (const auto& c = ex.last_cycle()) {
      std::vector<Eigen::Vector3d> cov;
      for (const auto& n : c->coverage_path) cov.push_back(n.position_m);
      b.add("coverage_path", 0, visualization_msgs_msg_dds__Marker_Constants_LINE_STRIP, 0.05, 1.0f,
            0.6f, 0.0f, cov);
      b.add("goal_path", 0, visualization_msgs_msg_dds__Marker_Constants_LINE_STRIP, 0.05, 0.0f,
            0.9f, 0.2f, c->path);
    }
    if (const auto* sem = ex.semantics()) {
      // Object boxes coloured by normalised similarity (blue 0 -> red 1); opaque from half
      // the running max (the instances SAGE steers to), translucent below.
      for (const auto& inst : sem->memory().instances()) {
        const float s = std::clamp(inst.normalized_similarity, 0.0f, 1.0f);
        b.add_box("objects", static_cast<int32_t>(inst.id), inst.box_m.center(), inst.box_m.size(),
                  s, 0.1f, 1.0f - s, s >= 0.5f ? 0.8f : 0.25f);
      }
    }
    markers_w.write(b.message());
  };
  auto on_end = [&](Time stamp) {
    ended = true;
    const ExplorerStatus& s = ex.status();
    log->info("mission '{}' {}: {} (t = {:.1f} s, explored {:.1f} m^3, {} replans)", s.mission_id,
              to_string(s.state), s.message, s.elapsed_s, s.explored_m3, s.replan_count);
    if (!o.map_out.empty() && ex.map() != nullptr) {
      if (auto st = mapping::export_bt(*ex.map(), o.map_out); !st.ok()) {
        log->error("map export: {}", st.error().message);
      } else {
        log->info("wrote {}", o.map_out);
      }
    }
    if (ex.map() != nullptr) (void)(*octomap)->maybe_publish(*ex.map(), stamp);
    publish_objects(stamp);
    if (const auto* sem = ex.semantics()) {
      int above = 0;
      for (const auto& inst : sem->memory().instances())
        above += inst.normalized_similarity >= 0.5f;
      log->info(
          "semantic memory: {} instances, {} at >= 0.5 of the running max {:.3f} for '{}'; "
          "{} patch frames fused, {} rejected; {} object approaches deferred; {:.1f} MB",
          sem->memory().instances().size(), above, sem->memory().running_max(), s.query,
          s.patches_fused, s.patches_rejected, s.object_approaches_deferred,
          sem->footprint_bytes() / 1e6);
      for (const auto& [reason, count] : s.patch_rejections) {
        log->info("  patch frames rejected, {}: {}", reason, count);
      }
    }
  };

  log->info("{}; lockstep {}; {}", dds.describe(), o.lockstep,
            o.start ? "mission '" + o.start->id + "' starts at the first odometry"
                    : std::string("waiting for a START command"));
  while (!g_stop) {
    // Register for lockstep once every input is matched (a volatile frame published before
    // matching would be lost and never acknowledged).
    const bool inputs_matched = odom_r.raw().matched_writers() > 0 &&
                                depth_r.raw().matched_writers() > 0 &&
                                hb_r.raw().matched_writers() > 0 && ex.has_camera_info();
    if (o.lockstep && inputs_matched && !ended &&
        std::chrono::steady_clock::now() - last_hb_wall > std::chrono::milliseconds(500)) {
      sage_msgs_msg_dds__Heartbeat_ hb;
      std::memset(&hb, 0, sizeof(hb));
      hb.node = borrow(kNode);
      hb.header.frame_id = borrow(kWorld);
      hb.sequence = ++hb_seq;
      hb.lockstep = true;
      hb_w.write(hb);
      last_hb_wall = std::chrono::steady_clock::now();
    }
    ws.wait(std::chrono::milliseconds(50));
    hb_r.take([&](const sage_msgs_msg_dds__Heartbeat_& m, const dds_sample_info_t&) {
      if (o.lockstep && view_string(m.node) == "sage-sim") {
        announced[transport::from_msg(m.header.stamp).nanoseconds()] = {m.sequence, m.has_camera};
      }
      if (view_string(m.node) == kClipNode) clip_heard = std::chrono::steady_clock::now();
      if (o.lockstep && view_string(m.node) == kClipNode && m.lockstep && !clip_lockstep) {
        clip_lockstep = true;
        log->info("lockstep: {} takes part; sage / semantics ticks wait for its patches",
                  kClipNode);
      }
    });
    ack_r.take([&](const sage_msgs_msg_dds__Ack_& m, const dds_sample_info_t&) {
      if (o.lockstep && view_string(m.node) == kClipNode) {
        clip_acks[transport::from_msg(m.header.stamp).nanoseconds()] = m.outputs;
      }
    });
    color_info_r.take([&](const sensor_msgs_msg_dds__CameraInfo_& m, const dds_sample_info_t&) {
      if (auto s = ex.on_color_camera_info(intrinsics(m)); !s.ok()) {
        info_rejects.reject("invalid colour intrinsics", s.error().message);
      }
    });
    qemb_r.take([&](const sage_msgs_msg_dds__QueryEmbedding_& m, const dds_sample_info_t&) {
      if (m.query_id != query_id || query_id == 0) return;  // an older query's answer
      clip::TextEmbedding q;
      q.model_id = std::string(view_string(m.model_id));
      q.text = std::string(view_string(m.text));
      const auto e = transport::view(m.embedding);
      q.embedding.assign(e.begin(), e.end());
      double n2 = 0.0;
      bool finite = true;
      for (float x : q.embedding) {
        finite = finite && std::isfinite(x);
        n2 += static_cast<double>(x) * static_cast<double>(x);
      }
      if (q.embedding.empty() || !finite || std::abs(std::sqrt(n2) - 1.0) > 1e-3) {
        query_rejects.reject("invalid embedding",
                             "query '" + q.text + "': empty, non-finite or not unit length");
        return;
      }
      if (auto s = ex.on_query_embedding(q); !s.ok()) {
        query_rejects.reject("refused", s.error().message);
        return;
      }
      log->info("query embedding for '{}' ({}, {} values)", q.text, q.model_id, q.embedding.size());
      publish_status(now.value_or(transport::from_msg(m.header.stamp)));  // the new query
    });
    patches_r.take([&](const sage_msgs_msg_dds__PatchEmbeddings_& m, const dds_sample_info_t&) {
      const Time stamp = transport::from_msg(m.header.stamp);
      auto c = transport::from_msg(m);
      if (!c.ok()) {
        patch_rejects.reject(c.rejection.reason, c.rejection.detail);
        patch_q[stamp.nanoseconds()] = nullptr;
        return;
      }
      patch_q[stamp.nanoseconds()] =
          std::make_shared<const clip::PatchEmbeddings>(std::move(c.value->patches));
    });
    cmd_r.take([&](const sage_msgs_msg_dds__MissionCommand_& m, const dds_sample_info_t&) {
      const auto stamp = now.value_or(transport::from_msg(m.header.stamp));
      if (m.command == sage_msgs_msg_dds__MissionCommand_Constants_START) {
        Mission mi;
        mi.id = std::string(view_string(m.mission_id));
        mi.planner = std::string(view_string(m.planner));
        mi.query = std::string(view_string(m.query));
        mi.box_min_m = {m.task_box_min.x, m.task_box_min.y, m.task_box_min.z};
        mi.box_max_m = {m.task_box_max.x, m.task_box_max.y, m.task_box_max.z};
        if (mi.box_min_m.isZero() && mi.box_max_m.isZero()) {  // no box: the configured one
          mi.box_min_m = o.config.map.box_min_m;
          mi.box_max_m = o.config.map.box_max_m;
        }
        if (mission::is_semantic_planner(mi.planner) && mi.query.empty()) {
          cmd_rejects.reject("START refused", "planner '" + mi.planner + "' needs a query");
        } else if (auto s = ex.start(mi); !s.ok()) {
          cmd_rejects.reject("START refused", s.error().message);
        } else {
          ended = false;
          patch_q.clear();
          log->info("mission '{}' started ({}, query '{}')", mi.id, mi.planner, mi.query);
          if (ex.semantic()) request_query(mi.query, stamp);
          publish_status(stamp);
        }
      } else if (m.command == sage_msgs_msg_dds__MissionCommand_Constants_STOP) {
        const bool was_running = ex.running();
        if (auto tr = ex.stop(stamp, "stopped by command")) publish_trajectory(*tr);
        publish_status(stamp);
        if (was_running) on_end(stamp);
      } else if (m.command == sage_msgs_msg_dds__MissionCommand_Constants_SET_QUERY) {
        const std::string q(view_string(m.query));
        if (q.empty()) {
          cmd_rejects.reject("SET_QUERY refused", "empty query");
        } else if (!ex.semantic() || !ex.running()) {
          log->info("query '{}' ignored: {}", q,
                    ex.running() ? "the falcon planner is query-agnostic" : "no mission runs");
        } else {
          // The memory is re-scored when the embedding arrives (the running max restarts).
          request_query(q, stamp);
        }
      } else {
        cmd_rejects.reject("unknown command", std::to_string(m.command));
      }
    });
    info_r.take([&](const sensor_msgs_msg_dds__CameraInfo_& m, const dds_sample_info_t&) {
      if (auto s = ex.on_camera_info(intrinsics(m), transport::from_msg(m.header.stamp)); !s.ok()) {
        info_rejects.reject("invalid intrinsics", s.error().message);
      }
    });
    // Inputs are queued by stamp. A depth frame whose image failed conversion is queued
    // empty: its tick still counts as delivered.
    depth_r.take([&](const sensor_msgs_msg_dds__Image_& m, const dds_sample_info_t&) {
      const Time stamp = transport::from_msg(m.header.stamp);
      auto c = transport::from_msg(m);
      if (!c.ok()) {
        depth_rejects.reject(c.rejection.reason, c.rejection.detail);
        depth_q[stamp.nanoseconds()] = std::nullopt;
        return;
      }
      depth_q[stamp.nanoseconds()] = std::move(*c.value);
    });
    odom_r.take(
        [&](const nav_msgs_msg_dds__Odometry_& m, const dds_sample_info_t&) {
          auto c = transport::from_msg(m);
          if (!c.ok()) {
            odom_rejects.reject(c.rejection.reason, c.rejection.detail);
            // Lockstep: the tick is still processed (without a pose update).
            odom_q[transport::from_msg(m.header.stamp).nanoseconds()] = std::nullopt;
            return;
          }
          odom_q[c.value->stamp.nanoseconds()] = std::move(*c.value);
        },
        64);

    // One tick: odometry, then its depth frame (poses up to the image stamp are in), then
    // the explorer step at the tick's stamp.
    auto fuse_patches = [&](int64_t ns, const std::shared_ptr<const clip::PatchEmbeddings>& pe) {
      if (!pe) return;  // rejected at conversion (counted there)
      if (auto s = ex.on_patches(pe, Time::from_nanoseconds(ns)); !s.ok()) {
        patch_rejects.reject("not fused", s.error().message);
      }
    };
    auto process_tick = [&](Time t, std::optional<common::Odometry> odom,
                            std::optional<std::optional<common::Image>> depth,
                            std::optional<std::shared_ptr<const clip::PatchEmbeddings>> patches =
                                std::nullopt) {
      if (odom) {
        if (auto s = ex.on_odometry(*odom); !s.ok()) {
          odom_rejects.reject("odometry refused", s.error().message);
        }
      }
      now = now ? std::max(*now, t) : t;
      sim_clock.set(*now);
      if (pending_start) {
        pending_start = false;
        if (auto s = ex.start(*o.start); !s.ok()) {
          log->error("cannot start the mission: {}", s.error().message);
          g_stop = true;
          start_failed = true;
          return;
        }
        log->info("mission '{}' started ({}, query '{}')", o.start->id, o.start->planner,
                  o.start->query);
        if (ex.semantic()) request_query(o.start->query, *now);
        publish_status(*now);
      }
      if (depth && *depth) {
        if (auto s = ex.on_depth(**depth, t); !s.ok()) {
          depth_rejects.reject("frame rejected", s.error().message);
        }
      }
      if (patches) fuse_patches(t.nanoseconds(), *patches);  // with the depth frame just in
      const bool was_running = ex.running();
      ExplorerStep st = ex.step(*now);
      if (st.trajectory) publish_trajectory(*st.trajectory);
      // The goal trace (before the lockstep Ack, like the trajectory).
      if (st.decision) decision_w.write(transport::GoalDecisionMsg(*st.decision, kWorld).get());
      if (ex.status().replans_from_odometry > replans_from_odometry) {
        replans_from_odometry = ex.status().replans_from_odometry;
        log->info(
            "replan #{} starts from the odometry: the vehicle is more than {} m off its "
            "trajectory ({} such replans)",
            ex.status().replan_count, o.config.max_tracking_error_m, replans_from_odometry);
      }
      if (st.replanned) {
        if (const auto& c = ex.last_cycle(); c && log->should_log(spdlog::level::debug)) {
          int extras = 0;
          for (const auto& n : c->local_path) extras += n.kind == planning::LocalNode::Kind::kExtra;
          log->debug(
              "replan #{} ({}): {:.1f} ms; goal ({:.2f}, {:.2f}, {:.2f}) {}; {} object "
              "viewpoints in the local path",
              ex.status().replan_count, st.reason, ex.status().last_replan_ms, c->goal_m.x(),
              c->goal_m.y(), c->goal_m.z(),
              c->goal_tag ? "object " + std::to_string(*c->goal_tag)
                          : "frontier " + std::to_string(c->goal_frontier),
              extras);
        }
        publish_markers(*now);
        publish_objects(*now);
      }
      if (st.state_changed || st.replanned || !status_sent ||
          (*now - last_status).seconds() >= 1.0 / o.status_rate_hz) {
        publish_status(*now);
      }
      if (ex.map() != nullptr && ex.running()) {
        auto r = (*octomap)->maybe_publish(*ex.map(), *now);
        if (!r.ok()) log->warn("octomap: {}", r.error().message);
      }
      if (was_running && !ex.running()) on_end(*now);
      if (setpoint_w && ex.current_trajectory() &&
          (!last_setpoint || (*now - *last_setpoint).seconds() >= 1.0 / o.setpoint_rate_hz)) {
        const auto& tr = *ex.current_trajectory();
        const trajectory::Setpoint sp = tr.sample(*now);
        sage_msgs_msg_dds__Setpoint_ m;
        std::memset(&m, 0, sizeof(m));
        m.header.stamp = transport::to_msg(*now);
        m.header.frame_id = borrow(kWorld);
        m.trajectory_id = tr.id;
        m.position = {sp.position.x(), sp.position.y(), sp.position.z()};
        m.velocity = {sp.velocity.x(), sp.velocity.y(), sp.velocity.z()};
        m.acceleration = {sp.acceleration.x(), sp.acceleration.y(), sp.acceleration.z()};
        m.yaw_rad = sp.yaw_rad;
        m.yaw_rate_rad_s = sp.yaw_rate_rad_s;
        setpoint_w->write(m);
        last_setpoint = *now;
      }
    };

    if (!o.lockstep) {
      // Real time: everything received, in stamp order; images after the poses.
      std::optional<Time> newest;
      for (auto& [ns, od] : odom_q) {
        if (od) {
          if (auto s = ex.on_odometry(*od); !s.ok()) {
            odom_rejects.reject("odometry refused", s.error().message);
          }
        }
        newest = Time::from_nanoseconds(ns);
      }
      odom_q.clear();
      if (newest) {
        auto depths = std::move(depth_q);
        depth_q.clear();
        // Depth frames newer than the newest pose wait for the next round.
        for (auto it = depths.begin(); it != depths.end();) {
          if (it->first > newest->nanoseconds()) {
            depth_q.insert(*it);
            it = depths.erase(it);
          } else {
            ++it;
          }
        }
        bool first = true;
        for (auto& [ns, img] : depths) {
          process_tick(Time::from_nanoseconds(ns), std::nullopt,
                       std::optional<std::optional<common::Image>>(std::move(img)));
          first = false;
        }
        if (first) process_tick(*newest, std::nullopt, std::nullopt);
      }
      // Patches arrive after their depth frame (the encoder takes ~0.1 s): fused with the
      // integrated frame of their stamp; ones newer than the newest pose wait.
      for (auto it = patch_q.begin(); it != patch_q.end();) {
        const std::optional<Time> limit = newest ? newest : now;
        if (!limit || it->first > limit->nanoseconds()) break;
        fuse_patches(it->first, it->second);
        it = patch_q.erase(it);
      }
    } else {
      // Lockstep: ticks in order, each once its announcement, its odometry and (when it has
      // camera images) its depth frame are in - whatever order DDS delivered them in - so
      // a mission does not depend on delivery timing.
      while (!announced.empty() && !g_stop) {
        const auto [ns, info] = *announced.begin();
        auto od = odom_q.find(ns);
        if (od == odom_q.end()) break;
        auto dp = depth_q.find(ns);
        if (info.has_camera && dp == depth_q.end()) break;
        // sage / semantics: no tick before the query embedding (the simulator waits, so the
        // mission does not depend on how fast the CLIP server answers), and each tick after
        // the CLIP server's Ack for it and, when it wrote patches for it, those patches.
        std::optional<std::shared_ptr<const clip::PatchEmbeddings>> patches;
        if (ex.semantic() && ex.running()) {
          if (ex.waiting_for_query()) break;
          if (clip_lockstep) {
            auto ack = clip_acks.find(ns);
            const bool have_ack = ack != clip_acks.end();
            auto pq = patch_q.find(ns);
            const bool complete = have_ack && (ack->second == 0 || pq != patch_q.end());
            if (!complete) {
              // Wait as long as the server is alive (it heartbeats): a loaded machine slows
              // the mission down but must not change it. Go on without it only once it has
              // been silent for kClipLockstepTimeout.
              const auto tnow = std::chrono::steady_clock::now();
              if (clip_wait_since == std::chrono::steady_clock::time_point{})
                clip_wait_since = tnow;
              const auto heard = std::max(clip_wait_since, clip_heard);
              if (tnow - heard < kClipLockstepTimeout) break;
              clip_waits.reject("timeout", "no Ack / patches from " + kClipNode + " for frame " +
                                               std::to_string(info.frame) +
                                               " and no heartbeat for " +
                                               std::to_string(kClipLockstepTimeout.count()) +
                                               " s; going on without it");
            }
            clip_wait_since = {};
            if (pq != patch_q.end()) patches = pq->second;
          } else if (auto pq = patch_q.find(ns); pq != patch_q.end()) {
            patches = pq->second;
          }
        }
        clip_acks.erase(clip_acks.begin(), clip_acks.upper_bound(ns));
        patch_q.erase(patch_q.begin(), patch_q.upper_bound(ns));
        std::optional<std::optional<common::Image>> depth;
        if (dp != depth_q.end()) depth = std::move(dp->second);
        process_tick(Time::from_nanoseconds(ns), std::move(od->second), std::move(depth),
                     std::move(patches));
        odom_q.erase(odom_q.begin(), std::next(od));
        depth_q.erase(depth_q.begin(), depth_q.upper_bound(ns));
        sage_msgs_msg_dds__Ack_ ack;
        std::memset(&ack, 0, sizeof(ack));
        ack.header.stamp = transport::to_msg(Time::from_nanoseconds(ns));
        ack.header.frame_id = borrow(kWorld);
        ack.node = borrow(kNode);
        ack.frame = info.frame;
        ack.last_command_id = last_traj_id;
        ack_w.write(ack);
        announced.erase(announced.begin());
      }
    }
    // Without inputs (no simulator / vehicle yet) the status still goes out at its rate.
    if (std::chrono::steady_clock::now() - last_status_wall >
        std::chrono::duration<double>(1.0 / o.status_rate_hz)) {
      publish_status(now.value_or(wall_clock.now()));
    }
    if (o.exit_when_done && ended) {
      // Lockstep: keep acking until the simulator has gone (it ends after our status).
      if (!o.lockstep || odom_r.raw().matched_writers() == 0) break;
    }
  }
  if (start_failed) return 2;
  depth_rejects.log_summary();
  odom_rejects.log_summary();
  info_rejects.log_summary();
  cmd_rejects.log_summary();
  patch_rejects.log_summary();
  query_rejects.log_summary();
  clip_waits.log_summary();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  return 0;
}

}  // namespace sage::explorer
