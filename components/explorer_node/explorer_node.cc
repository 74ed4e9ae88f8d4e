#include "components/explorer_node/explorer_node.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <thread>
#include <vector>

#include "components/codec/image_codec.h"
#include "components/common/config.h"
#include "components/common/geometry.h"
#include "components/common/log.h"
#include "components/common/stop_signal.h"
#include "components/mapping/octomap_io.h"
#include "components/transport/convert.h"
#include "components/transport/sequence.h"
#include "components/transport/topics.h"

namespace sage::explorer {

namespace {

using common::Time;
using transport::borrow;
using transport::view_string;

const std::string kNode = "sage-explorer";
const std::string kClipNode = "sage-clip-server";
const std::string kDetectorNode = "sage-detector";
const std::string kWorld = "world";
// Lockstep: how long the CLIP server may be silent (no heartbeat) while a frame waits for its
// Ack / patches before the frame goes on without them (a dead server; a slow one is waited
// for, so that load never changes a mission).
constexpr std::chrono::seconds kClipLockstepTimeout{5};
namespace t = transport::topics;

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
    auto m = transport::zeroed<visualization_msgs_msg_dds__Marker_>();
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
    auto a = transport::zeroed<visualization_msgs_msg_dds__MarkerArray_>();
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

common::Result<std::unique_ptr<ExplorerNode>> ExplorerNode::create(
    const ExplorerNodeOptions& o, const transport::Participant& p) {
  // Lockstep: no wall-clock caps in the optimisers, so that a mission repeats exactly
  // whatever the machine's load (real time keeps them: a plan must not take too long).
  const ExplorerConfig config = o.lockstep ? without_wall_clock_caps(o.config) : o.config;
  std::unique_ptr<ExplorerNode> n(new ExplorerNode(o, p));
  const common::Clock& planning_clock =
      o.lockstep ? static_cast<const common::Clock&>(n->sim_clock_) : n->wall_clock_;
  auto created = Explorer::create(config, planning_clock);
  if (!created.ok()) return created.error();
  n->ex_.emplace(std::move(created.value()));
  n->log_->info("configuration:\n{}", common::describe_config(config));
  if (o.lockstep) n->log_->info("lockstep: optimiser wall-clock caps off (iteration caps only)");
  auto octomap = mapping::OctomapPublisher::create(p, {});
  if (!octomap.ok()) return octomap.error();
  n->octomap_ = std::move(*octomap);
  return n;
}

ExplorerNode::ExplorerNode(const ExplorerNodeOptions& o, const transport::Participant& p)
    : o_(o),
      log_(common::logger(kNode)),
      depth_r_(p, t::kDepth),
      info_r_(p, t::kDepthInfo),
      odom_r_(p, t::kOdometry),
      cmd_r_(p, t::kMissionCommand),
      hb_r_(p, t::kLockstepHeartbeat),
      hb_w_(p, t::kLockstepHeartbeat),
      ack_w_(p, t::kLockstepAck),
      traj_w_(p, t::kTrajectory),
      status_w_(p, t::kMissionStatus),
      markers_w_(p, t::kMarkers),
      patches_r_(p, t::kPatches),
      detections_r_(p, t::kDetections),
      qemb_r_(p, t::kQueryEmbedding),
      color_info_r_(p, t::kColorInfo),
      color_r_(p, t::kColor),
      found_w_(p, t::kFound),
      ack_r_(p, t::kLockstepAck),
      query_w_(p, t::kTextQuery),
      objects_w_(p, t::kObjects),
      decision_w_(p, t::kGoalDecision),
      ws_(p),
      depth_rejects_(log_, "depth image"),
      info_rejects_(log_, "camera info"),
      odom_rejects_(log_, "odometry"),
      cmd_rejects_(log_, "mission command"),
      patch_rejects_(log_, "patch embeddings"),
      detection_rejects_(log_, "detections"),
      query_rejects_(log_, "query embedding"),
      clip_waits_(log_, "clip lockstep"),
      color_rejects_(log_, "colour image"),
      inputs_(common::Duration::from_seconds(static_cast<double>(kClipLockstepTimeout.count()))),
      pending_start_(o.start.has_value() || !o.resume_dir.empty()),
      last_status_wall_(std::chrono::steady_clock::now() - std::chrono::hours(1)) {
  if (o.setpoint_rate_hz > 0.0) setpoint_w_.emplace(p, t::kSetpoint);
  for (auto* r : {&depth_r_.raw(), &info_r_.raw(), &odom_r_.raw(), &cmd_r_.raw(), &hb_r_.raw(),
                  &patches_r_.raw(), &detections_r_.raw(), &qemb_r_.raw(), &color_info_r_.raw(),
                  &ack_r_.raw()}) {
    ws_.attach(*r, 0);
  }
}

common::Time ExplorerNode::wall_now() const { return common::WallClock::steady_now(); }

// ---- outputs ----

void ExplorerNode::publish_status(Time stamp) {
  const ExplorerStatus& s = ex_->status();
  auto m = transport::zeroed<sage_msgs_msg_dds__MissionStatus_>();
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
  std::vector<sage_msgs_msg_dds__QueryStatus_> qs;
  for (const auto& q : s.queries) {
    qs.push_back({borrow(q.text), q.weight, q.embedded, q.running_max, q.instances_above_gate,
                  q.search_found});
  }
  transport::borrow(m.queries, qs.data(), qs.size());
  m.mode = static_cast<uint8_t>(s.mode);
  m.search_count = s.search_count;
  m.time_budget_s = s.time_budget_s;
  m.home_time_s = s.home_time_s;
  m.returning = s.returning;
  status_w_.write(m);
  last_status_ = stamp;
  last_status_wall_ = std::chrono::steady_clock::now();
  status_sent_ = true;
}

void ExplorerNode::publish_trajectory(const trajectory::PolyTrajectory& tr) {
  last_traj_id_ = tr.id;
  if (o_.map_only) return;  // plans, never commands
  traj_w_.write(transport::PolyTrajectoryMsg(tr, kWorld).get());
}

void ExplorerNode::request_query(const std::string& text, Time stamp) {
  // The latest request per text is the one answered (an older answer is dropped).
  std::erase_if(query_ids_, [&](const auto& kv) { return kv.second == text; });
  query_ids_[++query_id_] = text;
  const transport::TextQuery q{query_id_, stamp, text};
  query_w_.write(transport::borrow_msg(q));
  log_->info("query '{}' (id {}) sent to the CLIP server", text, query_id_);
}

void ExplorerNode::publish_objects(Time stamp) {
  const auto* sem = ex_->semantics();
  if (sem == nullptr) return;
  const auto& mem = sem->memory();
  std::vector<sage_msgs_msg_dds__ObjectInstance_> v;
  v.reserve(mem.instances().size());
  std::vector<char*> texts;
  for (const auto& q : mem.queries()) texts.push_back(borrow(q.text));
  for (const auto& inst : mem.instances()) {
    auto oi = transport::zeroed<sage_msgs_msg_dds__ObjectInstance_>();
    oi.id = static_cast<uint32_t>(inst.id);
    oi.centroid = {inst.centroid_m.x(), inst.centroid_m.y(), inst.centroid_m.z()};
    oi.box_min = {inst.box_m.min.x(), inst.box_m.min.y(), inst.box_m.min.z()};
    oi.box_max = {inst.box_m.max.x(), inst.box_m.max.y(), inst.box_m.max.z()};
    oi.voxel_count = static_cast<uint32_t>(inst.voxel_count());
    oi.similarity = inst.similarity;
    oi.similarity_normalized = inst.normalized_similarity;
    oi.first_seen = transport::to_msg(inst.first_seen);
    oi.last_seen = transport::to_msg(inst.last_seen);
    if (auto it = ex_->instance_reach().find(inst.id); it != ex_->instance_reach().end()) {
      oi.reached_1m = it->second.within_1m;
      oi.reached_1_5m = it->second.within_1_5m;
    }
    transport::borrow(oi.query_similarities, inst.similarities.data(), inst.similarities.size());
    transport::borrow(oi.query_similarities_normalized, inst.normalized_similarities.data(),
                      inst.normalized_similarities.size());
    v.push_back(oi);
  }
  const std::string query = ex_->status().query;
  auto m = transport::zeroed<sage_msgs_msg_dds__ObjectInstances_>();
  m.header.stamp = transport::to_msg(stamp);
  m.header.frame_id = borrow(kWorld);
  m.query = borrow(query);
  m.running_max_similarity = mem.running_max();
  transport::borrow(m.queries, texts.data(), texts.size());
  transport::borrow(m.instances, v.data(), v.size());
  objects_w_.write(m);
}

void ExplorerNode::publish_markers(Time stamp) {
  const auto* mgr = ex_->manager();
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
  b.add("viewpoints", 0, visualization_msgs_msg_dds__Marker_Constants_SPHERE_LIST, 0.2, 0.1f, 0.4f,
        1.0f, vps);
  if (const auto& c = ex_->last_cycle()) {
    std::vector<Eigen::Vector3d> cov;
    for (const auto& n : c->coverage_path) cov.push_back(n.position_m);
    b.add("coverage_path", 0, visualization_msgs_msg_dds__Marker_Constants_LINE_STRIP, 0.05, 1.0f,
          0.6f, 0.0f, cov);
    b.add("goal_path", 0, visualization_msgs_msg_dds__Marker_Constants_LINE_STRIP, 0.05, 0.0f, 0.9f,
          0.2f, c->path);
  }
  if (const auto* sem = ex_->semantics()) {
    // Object boxes coloured by normalised similarity (blue 0 -> red 1); opaque from half
    // the running max (the instances SAGE steers to), translucent below.
    for (const auto& inst : sem->memory().instances()) {
      const float s = std::clamp(inst.normalized_similarity, 0.0f, 1.0f);
      b.add_box("objects", static_cast<int32_t>(inst.id), inst.box_m.center(), inst.box_m.size(), s,
                0.1f, 1.0f - s, s >= 0.5f ? 0.8f : 0.25f);
    }
  }
  markers_w_.write(b.message());
}

void ExplorerNode::on_end(Time stamp) {
  ended_ = true;
  lockstep_.leave();
  const ExplorerStatus& s = ex_->status();
  log_->info("mission '{}' {}: {} (t = {:.1f} s, explored {:.1f} m^3, {} replans)", s.mission_id,
             to_string(s.state), s.message, s.elapsed_s, s.explored_m3, s.replan_count);
  if (!o_.save_dir.empty()) save(o_.save_dir, "final");
  if (!o_.map_out.empty() && ex_->map() != nullptr) {
    if (auto st = mapping::export_bt(*ex_->map(), o_.map_out); !st.ok()) {
      log_->error("map export: {}", st.error().message);
    } else {
      log_->info("wrote {}", o_.map_out);
    }
  }
  if (ex_->map() != nullptr) (void)octomap_->publish(*ex_->map(), stamp);  // the final map
  publish_objects(stamp);
  if (const auto* sem = ex_->semantics()) {
    int above = 0;
    for (const auto& inst : sem->memory().instances()) above += inst.normalized_similarity >= 0.5f;
    log_->info(
        "semantic memory: {} instances, {} at >= 0.5 of the running max {:.3f} for '{}'; "
        "{} patch frames fused, {} rejected; {} object approaches deferred; {:.1f} MB",
        sem->memory().instances().size(), above, sem->memory().running_max(), s.query,
        s.patches_fused, s.patches_rejected, s.object_approaches_deferred,
        sem->footprint_bytes() / 1e6);
    for (const auto& [reason, count] : s.patch_rejections) {
      log_->info("  patch frames rejected, {}: {}", reason, count);
    }
  }
}

void ExplorerNode::publish_setpoint() {
  if (o_.map_only || !setpoint_w_ || !ex_->current_trajectory() || !now_) return;
  if (last_setpoint_ && (*now_ - *last_setpoint_).seconds() < 1.0 / o_.setpoint_rate_hz) return;
  const auto& tr = *ex_->current_trajectory();
  const trajectory::Setpoint sp = tr.sample(*now_);
  auto m = transport::zeroed<sage_msgs_msg_dds__Setpoint_>();
  m.header.stamp = transport::to_msg(*now_);
  m.header.frame_id = borrow(kWorld);
  m.trajectory_id = tr.id;
  m.position = {sp.position.x(), sp.position.y(), sp.position.z()};
  m.velocity = {sp.velocity.x(), sp.velocity.y(), sp.velocity.z()};
  m.acceleration = {sp.acceleration.x(), sp.acceleration.y(), sp.acceleration.z()};
  m.yaw_rad = sp.yaw_rad;
  m.yaw_rate_rad_s = sp.yaw_rate_rad_s;
  setpoint_w_->write(m);
  last_setpoint_ = *now_;
}

// ---- inputs ----

void ExplorerNode::on_heartbeat(const sage_msgs_msg_dds__Heartbeat_& m) {
  const std::string_view node = view_string(m.node);
  if (o_.lockstep) {
    lockstep_.on_heartbeat(node, m.sequence, transport::from_msg(m.header.stamp), m.has_camera,
                           m.has_color);
  }
  if (node == kClipNode) inputs_.on_clip_heartbeat(wall_now());
  if (o_.lockstep && node == kClipNode && m.lockstep && inputs_.on_clip_lockstep()) {
    log_->info("lockstep: {} takes part; sage / semantics ticks wait for its patches", kClipNode);
  }
  if (node == kDetectorNode) inputs_.on_detector_heartbeat(wall_now());
  if (o_.lockstep && node == kDetectorNode && m.lockstep && inputs_.on_detector_lockstep()) {
    log_->info("lockstep: {} takes part; ftu ticks wait for its detections", kDetectorNode);
  }
}

void ExplorerNode::on_clip_ack(const sage_msgs_msg_dds__Ack_& m) {
  if (o_.lockstep && view_string(m.node) == kClipNode) {
    inputs_.on_clip_ack(transport::from_msg(m.header.stamp), m.outputs);
  }
  if (o_.lockstep && view_string(m.node) == kDetectorNode) {
    inputs_.on_detector_ack(transport::from_msg(m.header.stamp), m.outputs);
  }
}

void ExplorerNode::on_color_camera_info(const sensor_msgs_msg_dds__CameraInfo_& m) {
  if (auto s = ex_->on_color_camera_info(intrinsics(m)); !s.ok()) {
    info_rejects_.reject("invalid colour intrinsics", s.error().message);
  }
}

void ExplorerNode::save(const std::string& dir, const char* why) {
  const auto t0 = std::chrono::steady_clock::now();
  if (auto s = ex_->save(dir); !s.ok()) {
    log_->error("{} save into {} failed: {}", why, dir, s.error().message);
    return;
  }
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  log_->info("{} save: mission '{}' at t = {:.1f} s into {} ({:.0f} ms)", why,
             ex_->status().mission_id, ex_->status().elapsed_s, dir, ms);
}

void ExplorerNode::on_color(const sensor_msgs_msg_dds__Image_& m) {
  if (!ex_->semantic() || !ex_->running()) return;  // only the crops use it
  auto c = transport::color_image_from_msg(m);
  if (!c.ok()) {
    color_rejects_.reject(c.rejection.reason, c.rejection.detail);
    return;
  }
  if (auto s = ex_->on_color_image(*c.value); !s.ok()) {
    color_rejects_.reject("refused", s.error().message);
  }
}

void ExplorerNode::publish_found(const FoundEvent& e, Time stamp) {
  auto m = transport::zeroed<sage_msgs_msg_dds__FoundObject_>();
  const std::string& id = ex_->status().mission_id;
  static const std::string kJpeg(codec::format_string(codec::ImageFormat::kJpeg));
  static const std::string kColorFrame = "color_optical";
  m.header.stamp = transport::to_msg(stamp);
  m.header.frame_id = borrow(kWorld);
  m.mission_id = borrow(id);
  m.kind = static_cast<uint8_t>(e.kind);
  m.instance_id = static_cast<uint32_t>(e.instance_id);
  m.query = borrow(e.query);
  m.elapsed_s = e.elapsed_s;
  m.centroid = {e.centroid_m.x(), e.centroid_m.y(), e.centroid_m.z()};
  m.box_min = {e.box_m.min.x(), e.box_m.min.y(), e.box_m.min.z()};
  m.box_max = {e.box_m.max.x(), e.box_m.max.y(), e.box_m.max.z()};
  m.similarity = e.similarity;
  m.similarity_normalized = e.normalized_similarity;
  m.crop.header.stamp = transport::to_msg(e.seen);
  m.crop.header.frame_id = borrow(kColorFrame);
  m.crop.format = borrow(kJpeg);
  transport::borrow(m.crop.data, const_cast<uint8_t*>(e.crop_jpeg.data()), e.crop_jpeg.size());
  found_w_.write(m);
  log_->info(
      "found: '{}' instance {} {} at t {:.1f} s, ({:.2f}, {:.2f}, {:.2f}) m, similarity {:.3f} "
      "(normalised {:.2f}){}",
      e.query, e.instance_id, to_string(e.kind), e.elapsed_s, e.centroid_m.x(), e.centroid_m.y(),
      e.centroid_m.z(), e.similarity, e.normalized_similarity,
      e.crop_jpeg.empty()
          ? ", no crop (" + e.no_crop + ")"
          : ", crop " + std::to_string(e.crop_width) + "x" + std::to_string(e.crop_height) + " px");
}

void ExplorerNode::on_query_embedding(const sage_msgs_msg_dds__QueryEmbedding_& m) {
  const auto pending = query_ids_.find(m.query_id);
  // An older request's answer, or not ours (another client of the CLIP server, e.g.
  // `sage-mission objects --map`, whose id may collide: the text tells).
  if (pending == query_ids_.end() || transport::view_string(m.text) != pending->second) return;
  query_ids_.erase(pending);
  auto c = transport::from_msg(m);
  if (!c.ok()) {
    query_rejects_.reject(c.rejection.reason, c.rejection.detail);
    return;
  }
  const clip::TextEmbedding& q = c.value->embedding;
  if (auto s = ex_->on_query_embedding(q); !s.ok()) {
    query_rejects_.reject("refused", s.error().message);
    return;
  }
  log_->info("query embedding for '{}' ({}, {} values)", q.text, q.model_id, q.embedding.size());
  publish_status(now_.value_or(c.value->stamp));   // the new query
  publish_objects(now_.value_or(c.value->stamp));  // re-scored for it
}

void ExplorerNode::on_patches(const sage_msgs_msg_dds__PatchEmbeddings_& m) {
  const Time stamp = transport::from_msg(m.header.stamp);
  auto c = transport::from_msg(m);
  if (!c.ok()) {
    patch_rejects_.reject(c.rejection.reason, c.rejection.detail);
    inputs_.add_patches(stamp, nullptr);
    return;
  }
  inputs_.add_patches(stamp,
                      std::make_shared<const clip::PatchEmbeddings>(std::move(c.value->patches)));
}

void ExplorerNode::on_detections(const sage_msgs_msg_dds__Detections_& m) {
  const Time stamp = transport::from_msg(m.header.stamp);
  auto c = transport::from_msg(m);
  if (!c.ok()) {
    detection_rejects_.reject(c.rejection.reason, c.rejection.detail);
    inputs_.add_detections(stamp, nullptr);
    return;
  }
  inputs_.add_detections(stamp,
                         std::make_shared<const detection::DetectionFrame>(std::move(*c.value)));
}

void ExplorerNode::begin_mission(const mission::MissionRequest& r, Time stamp) {
  log_->info("mission '{}' started ({}, quer{} '{}')", r.mission_id, mission::to_string(r.planner),
             r.queries.size() == 1 ? "y" : "ies", mission::query_label(r.queries));
  for (size_t k = 0; k < r.keep_out.size(); ++k) {
    const auto& b = r.keep_out[k];
    log_->info("keep-out box {}: [{:.2f}, {:.2f}, {:.2f}] - [{:.2f}, {:.2f}, {:.2f}] m", k + 1,
               b.min_m.x(), b.min_m.y(), b.min_m.z(), b.max_m.x(), b.max_m.y(), b.max_m.z());
  }
  if (!r.keep_out.empty()) {
    log_->info("keep-out: {} zones, {} map voxels held as obstacles", r.keep_out.size(),
               ex_->status().keep_out_voxels);
  }
  query_ids_.clear();
  for (const std::string& t : ex_->pending_queries()) request_query(t, stamp);
  publish_status(stamp);
}

void ExplorerNode::on_command(const sage_msgs_msg_dds__MissionCommand_& m) {
  const auto stamp = now_.value_or(transport::from_msg(m.header.stamp));
  auto c = transport::from_msg(m);
  if (!c.ok()) {
    cmd_rejects_.reject(c.rejection.reason, c.rejection.detail);
    return;
  }
  const mission::MissionRequest& r = *c.value;
  switch (r.command) {
    case mission::Command::kStart:
      if (auto s = ex_->start(r); !s.ok()) {
        cmd_rejects_.reject("START refused", s.error().message);
        return;
      }
      ended_ = false;
      lockstep_.rejoin();
      inputs_.clear_patches();
      begin_mission(r, stamp);
      return;
    case mission::Command::kStop: {
      const bool was_running = ex_->running();
      if (auto tr = ex_->stop(stamp, "stopped by command")) publish_trajectory(*tr);
      publish_status(stamp);
      if (was_running) on_end(stamp);
      return;
    }
    case mission::Command::kSave:
      save(r.path, "commanded");
      return;
    case mission::Command::kSetQuery:
    case mission::Command::kAddQuery:
    case mission::Command::kRemoveQuery: {
      auto embed = ex_->change_queries(r);
      if (!embed.ok()) {
        log_->info("{} '{}' ignored: {}", mission::to_string(r.command),
                   mission::query_label(r.queries), embed.error().message);
        return;
      }
      log_->info("{} '{}': the mission's queries are now '{}'", mission::to_string(r.command),
                 mission::query_label(r.queries), ex_->status().query);
      // Each new query joins the memory when its embedding arrives.
      for (const std::string& t : *embed) request_query(t, stamp);
      publish_status(stamp);
      publish_objects(stamp);
      return;
    }
  }
}

void ExplorerNode::on_camera_info(const sensor_msgs_msg_dds__CameraInfo_& m) {
  if (auto s = ex_->on_camera_info(intrinsics(m), transport::from_msg(m.header.stamp)); !s.ok()) {
    info_rejects_.reject("invalid intrinsics", s.error().message);
  }
}

// Inputs are queued by stamp. A depth frame whose image failed conversion is queued empty:
// its tick still counts as delivered.
void ExplorerNode::on_depth(const sensor_msgs_msg_dds__Image_& m) {
  const Time stamp = transport::from_msg(m.header.stamp);
  auto c = transport::from_msg(m);
  if (!c.ok()) {
    depth_rejects_.reject(c.rejection.reason, c.rejection.detail);
    inputs_.add_depth(stamp, std::nullopt);
    return;
  }
  inputs_.add_depth(stamp, std::move(*c.value));
}

void ExplorerNode::on_odometry(const nav_msgs_msg_dds__Odometry_& m) {
  auto c = transport::from_msg(m);
  if (!c.ok()) {
    odom_rejects_.reject(c.rejection.reason, c.rejection.detail);
    // Lockstep: the tick is still processed (without a pose update).
    inputs_.add_odometry(transport::from_msg(m.header.stamp), std::nullopt);
    return;
  }
  const Time stamp = c.value->stamp;
  inputs_.add_odometry(stamp, std::move(*c.value));
}

// ---- ticks ----

void ExplorerNode::fuse_patches(Time stamp, const PatchesPtr& pe) {
  if (!pe) return;  // rejected at conversion (counted there)
  if (auto s = ex_->on_patches(pe, stamp); !s.ok()) {
    patch_rejects_.reject("not fused", s.error().message);
  }
}

void ExplorerNode::fuse_detections(Time stamp, const DetectionsPtr& d) {
  if (!d) return;  // rejected at conversion (counted there)
  if (auto s = ex_->on_detections(d, stamp); !s.ok()) {
    detection_rejects_.reject("not fused", s.error().message);
  }
}

// One tick: odometry, then its depth frame (poses up to the image stamp are in), then the
// explorer step at the tick's stamp.
void ExplorerNode::process_tick(TickInputs tick) {
  const Time t = tick.stamp;
  if (tick.odometry) {
    if (auto s = ex_->on_odometry(*tick.odometry); !s.ok()) {
      odom_rejects_.reject("odometry refused", s.error().message);
    }
  }
  now_ = now_ ? std::max(*now_, t) : t;
  sim_clock_.set(*now_);
  if (pending_start_) {
    pending_start_ = false;
    const auto s = o_.resume_dir.empty() ? ex_->start(*o_.start) : ex_->resume(o_.resume_dir);
    if (!s.ok()) {
      log_->error("cannot start the mission: {}", s.error().message);
      start_failed_ = true;
      return;
    }
    if (!o_.resume_dir.empty()) log_->info("{}", ex_->status().message);
    begin_mission(ex_->request(), *now_);
  }
  if (tick.depth && *tick.depth) {
    if (auto s = ex_->on_depth(**tick.depth, t); !s.ok()) {
      depth_rejects_.reject("frame rejected", s.error().message);
    }
  }
  if (tick.patches) fuse_patches(t, *tick.patches);  // with the depth frame just in
  if (tick.detections) fuse_detections(t, *tick.detections);
  const bool was_running = ex_->running();
  ExplorerStep st = ex_->step(*now_);
  if (st.trajectory) publish_trajectory(*st.trajectory);
  for (const FoundEvent& e : st.found) publish_found(e, *now_);
  if (!o_.save_dir.empty() && ex_->running() && o_.save_every_s > 0.0 &&
      (!last_save_s_ || ex_->status().elapsed_s - *last_save_s_ >= o_.save_every_s)) {
    last_save_s_ = ex_->status().elapsed_s;
    save(o_.save_dir, "periodic");
  }
  // The goal trace (before the lockstep Ack, like the trajectory).
  if (st.decision) decision_w_.write(transport::GoalDecisionMsg(*st.decision, kWorld).get());
  if (ex_->status().replans_from_odometry > replans_from_odometry_) {
    replans_from_odometry_ = ex_->status().replans_from_odometry;
    log_->info(
        "replan #{} starts from the odometry: the vehicle is more than {} m off its "
        "trajectory ({} such replans)",
        ex_->status().replan_count, o_.config.max_tracking_error_m, replans_from_odometry_);
  }
  if (st.replanned) {
    if (const auto& c = ex_->last_cycle(); c && log_->should_log(spdlog::level::debug)) {
      int extras = 0;
      for (const auto& n : c->local_path) extras += n.kind == planning::LocalNode::Kind::kExtra;
      log_->debug(
          "replan #{} ({}): {:.1f} ms; goal ({:.2f}, {:.2f}, {:.2f}) {}; {} object "
          "viewpoints in the local path",
          ex_->status().replan_count, st.reason, ex_->status().last_replan_ms, c->goal_m.x(),
          c->goal_m.y(), c->goal_m.z(),
          c->goal_tag ? "object " + std::to_string(*c->goal_tag)
                      : "frontier " + std::to_string(c->goal_frontier),
          extras);
    }
    publish_markers(*now_);
    publish_objects(*now_);
  }
  if (st.state_changed || st.replanned || !status_sent_ ||
      (*now_ - last_status_).seconds() >= 1.0 / o_.status_rate_hz) {
    publish_status(*now_);
  }
  if (ex_->map() != nullptr && ex_->running()) {
    auto r = octomap_->maybe_publish(*ex_->map(), *now_);
    if (!r.ok()) log_->warn("octomap: {}", r.error().message);
  }
  if (was_running && !ex_->running()) on_end(*now_);
  publish_setpoint();
}

void ExplorerNode::process_realtime() {
  // Everything received, in stamp order; images after the poses.
  RealtimeInputs in = inputs_.take_realtime();
  for (const auto& od : in.odometry) {
    if (auto s = ex_->on_odometry(od); !s.ok()) {
      odom_rejects_.reject("odometry refused", s.error().message);
    }
  }
  for (auto& tick : in.ticks) process_tick(std::move(tick));
  // Patches arrive after their depth frame (the encoder takes ~0.1 s): fused with the
  // integrated frame of their stamp; ones newer than the newest pose wait.
  const std::optional<Time> limit = in.newest ? in.newest : now_;
  if (!limit) return;
  for (const auto& [stamp, pe] : inputs_.take_patches_until(*limit)) fuse_patches(stamp, pe);
  for (const auto& [stamp, d] : inputs_.take_detections_until(*limit)) fuse_detections(stamp, d);
}

void ExplorerNode::process_lockstep() {
  // Ticks in order, each once its announcement, its odometry and (when it has camera images)
  // its depth frame are in - whatever order DDS delivered them in - so a mission does not
  // depend on delivery timing.
  while (!start_failed_) {
    const auto frame = lockstep_.front();
    if (!frame) return;
    const SemanticGate gate{(ex_->semantic() || ex_->ftu()) && ex_->running(),
                            ex_->waiting_for_query(), ex_->ftu()};
    auto tick = inputs_.take_lockstep(*frame, gate, wall_now());
    if (!tick) return;
    if (tick->clip_timed_out) {
      clip_waits_.reject(
          "timeout", "no Ack / outputs from " + (ex_->ftu() ? kDetectorNode : kClipNode) +
                         " for frame " + std::to_string(frame->frame) + " and no heartbeat for " +
                         std::to_string(kClipLockstepTimeout.count()) + " s; going on without it");
    }
    process_tick(std::move(*tick));
    const lockstep::Ack ack = lockstep_.ack_front(last_traj_id_, 0);
    ack_w_.write(transport::borrow_msg(ack, kNode));
  }
}

void ExplorerNode::spin_once(std::chrono::milliseconds wait) {
  // Register for lockstep once every input is matched (a volatile frame published before
  // matching would be lost and never acknowledged).
  if (o_.lockstep) {
    const bool inputs_matched = odom_r_.raw().matched_writers() > 0 &&
                                depth_r_.raw().matched_writers() > 0 &&
                                hb_r_.raw().matched_writers() > 0 && ex_->has_camera_info();
    if (auto seq = lockstep_.heartbeat_due(wall_now(), inputs_matched)) {
      hb_w_.write(transport::registration_msg(kNode, *seq, Time::from_nanoseconds(0)));
    }
  }
  ws_.wait(wait);
  hb_r_.take([&](const auto& m, const dds_sample_info_t&) { on_heartbeat(m); });
  ack_r_.take([&](const auto& m, const dds_sample_info_t&) { on_clip_ack(m); });
  color_info_r_.take([&](const auto& m, const dds_sample_info_t&) { on_color_camera_info(m); });
  color_r_.take([&](const auto& m, const dds_sample_info_t&) { on_color(m); });
  qemb_r_.take([&](const auto& m, const dds_sample_info_t&) { on_query_embedding(m); });
  patches_r_.take([&](const auto& m, const dds_sample_info_t&) { on_patches(m); });
  detections_r_.take([&](const auto& m, const dds_sample_info_t&) { on_detections(m); });
  cmd_r_.take([&](const auto& m, const dds_sample_info_t&) { on_command(m); });
  info_r_.take([&](const auto& m, const dds_sample_info_t&) { on_camera_info(m); });
  depth_r_.take([&](const auto& m, const dds_sample_info_t&) { on_depth(m); });
  odom_r_.take([&](const auto& m, const dds_sample_info_t&) { on_odometry(m); }, 64);
  if (o_.lockstep) {
    process_lockstep();
  } else {
    process_realtime();
  }
  // Without inputs (no simulator / vehicle yet) the status still goes out at its rate.
  if (std::chrono::steady_clock::now() - last_status_wall_ >
      std::chrono::duration<double>(1.0 / o_.status_rate_hz)) {
    publish_status(now_.value_or(wall_clock_.now()));
  }
}

bool ExplorerNode::done() const {
  if (start_failed_) return true;
  if (!o_.exit_when_done || !ended_) return false;
  // Lockstep: keep acking until the simulator has gone (it ends after our status).
  return !o_.lockstep || odom_r_.raw_const().matched_writers() == 0;
}

void ExplorerNode::log_summaries() {
  depth_rejects_.log_summary();
  odom_rejects_.log_summary();
  info_rejects_.log_summary();
  cmd_rejects_.log_summary();
  patch_rejects_.log_summary();
  detection_rejects_.log_summary();
  query_rejects_.log_summary();
  color_rejects_.log_summary();
  clip_waits_.log_summary();
}

int run_explorer_node(const ExplorerNodeOptions& o, const transport::DomainOptions& dds) {
  common::install_stop_handlers();  // idempotent (node_main installs them too)
  auto log = common::logger(kNode);
  transport::Participant p(dds);
  auto node = ExplorerNode::create(o, p);
  if (!node.ok()) {
    log->error("{}", node.error().message);
    return 2;
  }
  if (o.map_only) {
    log->info("map-only: the explorer maps and plans but publishes no trajectory or setpoint");
  }
  log->info("{}; lockstep {}; {}", dds.describe(), o.lockstep,
            !o.resume_dir.empty()
                ? "the mission saved in " + o.resume_dir + " resumes at the first odometry"
            : o.start ? "mission '" + o.start->mission_id + "' starts at the first odometry"
                      : std::string("waiting for a START command"));
  while (!common::stop_requested() && !(*node)->done())
    (*node)->spin_once(std::chrono::milliseconds(50));
  if ((*node)->exit_code() != 0) return (*node)->exit_code();
  (*node)->log_summaries();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  return 0;
}

}  // namespace sage::explorer
