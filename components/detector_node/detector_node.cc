#include "components/detector_node/detector_node.h"

#include <thread>

#include "components/common/clock.h"
#include "components/common/config.h"
#include "components/common/stop_signal.h"
#include "components/transport/convert.h"
#include "components/transport/sequence.h"
#include "components/transport/topics.h"

namespace sage::detection {

namespace {

namespace t = transport::topics;
using common::Time;
using transport::borrow;
using transport::view_string;
using SteadyClock = std::chrono::steady_clock;

const std::string kNode = "sage-detector";
const std::string kComponent = "detector";
const std::string kEmpty;

double ms_since(SteadyClock::time_point t0) {
  return std::chrono::duration<double, std::milli>(SteadyClock::now() - t0).count();
}
Time wall_time() { return common::WallClock().now(); }

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

}  // namespace

common::Result<std::unique_ptr<DetectorNode>> DetectorNode::create(
    const DetectorNodeOptions& o, const transport::Participant& p) {
  auto log = common::logger(kNode);
  auto d = make_detector(o.config);
  if (!d.ok()) return d.error();
  log->info("detector: backend {}, model {}{}, classes: {}", (*d)->backend(), (*d)->model_id(),
            (*d)->needs_simulated_perception() ? " (SIMULATED perception)" : "",
            join((*d)->classes()));
  log->info("configuration:\n{}", common::describe_config(o.config));
  return std::unique_ptr<DetectorNode>(new DetectorNode(o, p, std::move(*d)));
}

DetectorNode::DetectorNode(const DetectorNodeOptions& o, const transport::Participant& p,
                           std::unique_ptr<Detector> detector)
    : o_(o),
      log_(common::logger(kNode)),
      detector_(std::move(detector)),
      oracle_(detector_->needs_simulated_perception()),
      color_r_(p, t::kColor),
      hb_r_(p, t::kLockstepHeartbeat),
      detections_w_(p, t::kDetections),
      health_w_(p, t::kDetectorHealth),
      hb_w_(p, t::kLockstepHeartbeat),
      ack_w_(p, t::kLockstepAck),
      ws_(p),
      color_rejects_(log_, "colour image"),
      instance_rejects_(log_, "instance image"),
      odom_rejects_(log_, "odometry"),
      detect_rejects_(log_, "detector"),
      meter_(5.0),
      sync_(o.config.frames, oracle_, o.lockstep),
      pose_buffer_(std::move(mapping::PoseBuffer::create({2.0, 0.2, 10000}).value())),
      last_health_(SteadyClock::now() - std::chrono::hours(1)) {
  if (oracle_) {
    instance_r_.emplace(p, t::kSimInstance);
    gt_r_.emplace(p, t::kSimGroundTruth);
    odom_r_.emplace(p, t::kOdometry);
  }
  ws_.attach(color_r_.raw(), 0);
  ws_.attach(hb_r_.raw(), 0);
  if (oracle_) {
    ws_.attach(instance_r_->raw(), 0);
    ws_.attach(gt_r_->raw(), 0);
    ws_.attach(odom_r_->raw(), 0);
  }
}

bool DetectorNode::detect_and_publish(const clip::CameraFrame& f) {
  common::SimulatedPerception sim;
  if (oracle_) {
    sim.instance = f.instance ? &*f.instance : nullptr;
    sim.camera_position_m = f.camera_position_m;
  }
  auto r = detector_->detect(f.rgb, oracle_ ? &sim : nullptr);
  if (!r.ok()) {
    ++failures_;
    last_error_ = r.error().message;
    detect_rejects_.reject("detection failed", r.error().message);
    return false;
  }
  r->stamp = f.stamp;
  r->frame_id = f.frame_id;
  detections_w_.write(transport::DetectionsMsg(*r).get());
  detections_ += r->detections.size();
  meter_.record(wall_time(), ms_since(f.received));
  return true;
}

std::optional<Eigen::Vector3d> DetectorNode::camera_position(Time stamp) {
  auto T = pose_buffer_.lookup(stamp);
  if (!T.ok()) {
    if (!warned_no_pose_) {
      log_->warn("no pose at frame stamp {:.3f} s ({}); oracle frames go without distances",
                 stamp.seconds(), T.error().message);
      warned_no_pose_ = true;
    }
    return std::nullopt;
  }
  return (*T) * o_.config.oracle_camera_offset_m;
}

// ---- inputs ----

void DetectorNode::on_heartbeat(const sage_msgs_msg_dds__Heartbeat_& m) {
  if (o_.lockstep) {
    lockstep_.on_heartbeat(view_string(m.node), m.sequence, transport::from_msg(m.header.stamp),
                           m.has_camera, m.has_color);
  }
}

void DetectorNode::on_ground_truth(const sage_msgs_msg_dds__SimGroundTruth_& m) {
#ifdef SAGE_HAVE_ORACLE
  auto* od = dynamic_cast<sim::oracle::OracleDetector*>(detector_.get());
  if (od == nullptr) return;
  std::vector<sim::oracle::OracleObject> objs;
  for (auto& g : transport::ground_truth_objects(m)) {
    objs.push_back({g.instance_id, std::move(g.category), g.box_center_m, g.box_size_m});
  }
  if (auto s = od->set_ground_truth(std::move(objs)); !s.ok()) {
    log_->error("ground truth refused: {}", s.error().message);
    return;
  }
  log_->info("ground truth of '{}': {} objects", view_string(m.scene),
             transport::view(m.objects).size());
  have_gt_ = true;
#else
  (void)m;
#endif
}

void DetectorNode::on_odometry(const nav_msgs_msg_dds__Odometry_& m) {
  auto c = transport::from_msg(m);
  if (!c.ok()) {
    odom_rejects_.reject(c.rejection.reason, c.rejection.detail);
    sync_.on_odometry(transport::from_msg(m.header.stamp));
    return;
  }
  if (auto s = pose_buffer_.add(c.value->stamp, c.value->T_world_body); !s.ok()) {
    odom_rejects_.reject("pose refused", s.error().message);
  }
  sync_.on_odometry(c.value->stamp);
}

void DetectorNode::on_instance(const sensor_msgs_msg_dds__Image_& m) {
  sync_.on_instance(transport::from_msg(m.header.stamp), [&]() -> std::optional<common::Image> {
    auto c = transport::instance_image_from_msg(m);
    if (!c.ok()) {
      instance_rejects_.reject(c.rejection.reason, c.rejection.detail);
      return std::nullopt;
    }
    return std::move(*c.value);
  });
}

void DetectorNode::on_color(const sensor_msgs_msg_dds__Image_& m) {
  const Time stamp = transport::from_msg(m.header.stamp);
  auto f = sync_.on_colour(stamp, [&]() -> std::optional<clip::CameraFrame> {
    auto c = transport::color_image_from_msg(m);
    if (!c.ok()) {
      color_rejects_.reject(c.rejection.reason, c.rejection.detail);
      return std::nullopt;
    }
    return clip::CameraFrame{stamp,
                             std::string(view_string(m.header.frame_id)),
                             std::move(*c.value),
                             std::nullopt,
                             std::nullopt,
                             SteadyClock::now()};
  });
  if (f) ready_.push_back(std::move(*f));  // real time, no oracle: straight to detection
}

// ---- frames ----

void DetectorNode::process_realtime() {
  if (oracle_) {
    if (!have_gt_ && sync_.has_pending() && !warned_no_gt_) {
      log_->warn("no ground truth yet (rt/sage/sim/ground_truth): oracle frames wait");
      warned_no_gt_ = true;
    }
    uint64_t dropped = 0;
    for (clip::CameraFrame& f : sync_.take_paired(have_gt_, dropped)) {
      f.camera_position_m = camera_position(f.stamp);
      ready_.push_back(std::move(f));
    }
    dropped_ += dropped;
  }
  for (const auto& f : ready_) detect_and_publish(f);
  ready_.clear();
}

void DetectorNode::process_lockstep() {
  while (!common::stop_requested()) {
    const auto frame = lockstep_.front();
    if (!frame) break;
    auto ready = sync_.take_lockstep(frame->stamp, frame->has_color);
    if (!ready) break;
    uint32_t outputs = 0;
    if (ready->encode) {
      if (oracle_) ready->encode->camera_position_m = camera_position(ready->encode->stamp);
      if (detect_and_publish(*ready->encode)) outputs = 1;
    } else if (ready->dropped) {
      ++dropped_;
    }
    ack_w_.write(transport::borrow_msg(lockstep_.ack_front(0, outputs), kNode));
  }
  sync_.trim(64);
}

void DetectorNode::publish_health(const std::string& state, const std::string& message) {
  auto h = transport::zeroed<sage_msgs_msg_dds__ComponentHealth_>();
  const Time now = wall_time();
  h.header.stamp = transport::to_msg(now);
  h.header.frame_id = borrow(kEmpty);
  h.component = borrow(kComponent);
  const std::string backend(detector_->backend());
  h.backend = borrow(backend);
  h.model_id = borrow(detector_->model_id());
  h.state = borrow(state);
  h.rate_hz = static_cast<float>(meter_.rate_hz(now));
  h.queue_depth = 0;
  h.latency_ms = static_cast<float>(meter_.mean_latency_ms(now));
  h.processed = meter_.total();
  h.dropped = dropped_;
  h.message = borrow(message);
  health_w_.write(h);
}

void DetectorNode::health_timer() {
  if (SteadyClock::now() - last_health_ <=
      std::chrono::duration<double>(1.0 / o_.config.health_rate_hz)) {
    return;
  }
  std::string state = meter_.total() == 0 ? "starting" : "ok";
  std::string message = std::to_string(meter_.total()) + " frames, " + std::to_string(detections_) +
                        " detections, " + std::to_string(dropped_) +
                        " dropped; classes: " + join(detector_->classes());
  if (failures_ > 0) {
    state = "degraded";
    message += "; " + std::to_string(failures_) + " failed (last: " + last_error_ + ")";
  }
  if (oracle_ && !have_gt_) message += "; waiting for ground truth";
  if (o_.lockstep && !lockstep_.simulator_seen()) message += "; waiting for the simulator";
  publish_health(state, message);
  if (state != prev_state_) log_->info("health: {}", state);
  prev_state_ = state;
  last_health_ = SteadyClock::now();
}

void DetectorNode::spin_once(std::chrono::milliseconds wait) {
  if (o_.lockstep) {
    const bool inputs_ready = color_r_.raw().matched_writers() > 0 &&
                              hb_r_.raw().matched_writers() > 0 &&
                              (!oracle_ || (instance_r_->raw().matched_writers() > 0 && have_gt_ &&
                                            odom_r_->raw().matched_writers() > 0));
    if (auto seq = lockstep_.heartbeat_due(common::WallClock::steady_now(), inputs_ready)) {
      hb_w_.write(transport::registration_msg(kNode, *seq, wall_time()));
    }
  }
  ws_.wait(wait);
  hb_r_.take([&](const auto& m, const dds_sample_info_t&) { on_heartbeat(m); });
  if (oracle_) {
    gt_r_->take([&](const auto& m, const dds_sample_info_t&) { on_ground_truth(m); });
    odom_r_->take([&](const auto& m, const dds_sample_info_t&) { on_odometry(m); }, 64);
    instance_r_->take([&](const auto& m, const dds_sample_info_t&) { on_instance(m); });
  }
  color_r_.take([&](const auto& m, const dds_sample_info_t&) { on_color(m); });
  if (o_.lockstep) {
    process_lockstep();
  } else {
    process_realtime();
  }
  health_timer();
}

void DetectorNode::shut_down() {
  publish_health("stopped", std::to_string(meter_.total()) + " frames, " +
                                std::to_string(detections_) + " detections");
  log_->info("stopped: {} frames detected ({} detections), {} dropped, {} failed", meter_.total(),
             detections_, dropped_, failures_);
  color_rejects_.log_summary();
  instance_rejects_.log_summary();
  odom_rejects_.log_summary();
  detect_rejects_.log_summary();
}

int run_detector_node(const DetectorNodeOptions& o, const transport::DomainOptions& dds) {
  auto log = common::logger(kNode);
  transport::Participant p(dds);
  auto node = DetectorNode::create(o, p);
  if (!node.ok()) {
    log->error("{}", node.error().message);
    return 2;
  }
  log->info("{}; lockstep {}; waiting for colour frames on {}", dds.describe(), o.lockstep,
            t::kColor.name);
  while (!common::stop_requested()) (*node)->spin_once(std::chrono::milliseconds(50));
  (*node)->shut_down();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  return 0;
}

}  // namespace sage::detection
