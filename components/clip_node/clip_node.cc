#include "components/clip_node/clip_node.h"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "components/codec/image_codec.h"
#include "components/common/clock.h"
#include "components/common/config.h"
#include "components/common/log.h"
#include "components/common/stop_signal.h"
#include "components/lockstep/client.h"
#include "components/mapping/pose_buffer.h"
#include "components/transport/convert.h"
#include "components/transport/endpoint.h"
#include "components/transport/sequence.h"
#include "components/transport/topics.h"
#include "components/transport/waitset.h"

namespace sage::clip {

namespace {

namespace t = transport::topics;
using common::Time;
using transport::borrow;
using transport::view_string;
using SteadyClock = std::chrono::steady_clock;

const std::string kNode = "sage-clip-server";
const std::string kComponent = "clip_encoder";
const std::string kEmpty;

double ms_since(SteadyClock::time_point t0) {
  return std::chrono::duration<double, std::milli>(SteadyClock::now() - t0).count();
}

Time wall_time() { return common::WallClock().now(); }

#ifdef SAGE_HAVE_ORACLE
std::vector<sim::oracle::OracleObject> oracle_objects(const sage_msgs_msg_dds__SimGroundTruth_& m) {
  std::vector<sim::oracle::OracleObject> out;
  for (auto& o : transport::ground_truth_objects(m)) {
    out.push_back({o.instance_id, std::move(o.category), o.box_center_m, o.box_size_m});
  }
  return out;
}
#endif

}  // namespace

common::Result<std::unique_ptr<ClipNode>> ClipNode::create(const ClipNodeOptions& o,
                                                           const transport::Participant& p) {
  auto log = common::logger(kNode);
  const auto t_load = SteadyClock::now();
  auto created = make_encoder(o.config);
  if (!created.ok()) return created.error();
  std::unique_ptr<Encoder> encoder = std::move(created.value());
  log->info("encoder: backend {}, model {}, features {}, dim {} (loaded in {:.0f} ms)",
            encoder->backend(), encoder->model_id(), encoder->feature_type(), encoder->dim(),
            ms_since(t_load));
  log->info("configuration:\n{}", common::describe_config(o.config));
  return std::unique_ptr<ClipNode>(new ClipNode(o, p, std::move(encoder)));
}

ClipNode::ClipNode(const ClipNodeOptions& o, const transport::Participant& p,
                   std::unique_ptr<Encoder> encoder)
    : o_(o),
      log_(common::logger(kNode)),
      encoder_(std::move(encoder)),
      oracle_(encoder_->needs_simulated_perception()),
      compressed_(o.config.input == "compressed"),
      query_r_(p, t::kTextQuery),
      hb_r_(p, t::kLockstepHeartbeat),
      patches_w_(p, t::kPatches),
      query_w_(p, t::kQueryEmbedding),
      health_w_(p, t::kClipHealth),
      hb_w_(p, t::kLockstepHeartbeat),
      ack_w_(p, t::kLockstepAck),
      ws_(p),
      color_rejects_(log_, "colour image"),
      instance_rejects_(log_, "instance image"),
      odom_rejects_(log_, "odometry"),
      query_rejects_(log_, "text query"),
      encode_rejects_(log_, "encoder"),
      queue_(o.config.frames.queue_depth),
      meter_(5.0),
      sync_(o.config.frames, oracle_, o.lockstep),
      pose_buffer_(std::move(mapping::PoseBuffer::create({2.0, 0.2, 10000}).value())),
      last_health_(SteadyClock::now() - std::chrono::hours(1)) {
  if (compressed_) {
    jpeg_r_.emplace(p, t::kColorCompressed);
  } else {
    color_r_.emplace(p, t::kColor);
  }
  if (oracle_) {
    instance_r_.emplace(p, t::kSimInstance);
    gt_r_.emplace(p, t::kSimGroundTruth);
    odom_r_.emplace(p, t::kOdometry);
  }
  if (color_r_) ws_.attach(color_r_->raw(), 0);
  if (jpeg_r_) ws_.attach(jpeg_r_->raw(), 0);
  ws_.attach(query_r_.raw(), 0);
  ws_.attach(hb_r_.raw(), 0);
  if (oracle_) {
    ws_.attach(instance_r_->raw(), 0);
    ws_.attach(gt_r_->raw(), 0);
    ws_.attach(odom_r_->raw(), 0);
  }
  // Real time: one encoder thread.
  if (!o.lockstep) {
    worker_ = std::thread([this] {
      std::unique_lock lk(mu_);
      while (!stopping_ && !common::stop_requested()) {
        cv_.wait_for(lk, std::chrono::milliseconds(100),
                     [&] { return !queue_.empty() || stopping_ || common::stop_requested(); });
        if (auto f = queue_.pop()) encode_and_publish(*f);
      }
    });
  }
}

ClipNode::~ClipNode() { stop_worker(); }

void ClipNode::stop_worker() {
  {
    std::lock_guard lk(mu_);
    stopping_ = true;
  }
  cv_.notify_all();
  if (worker_.joinable()) worker_.join();
}

const std::string& ClipNode::input_topic() const {
  static const std::string raw(t::kColor.name), jpeg(t::kColorCompressed.name);
  return compressed_ ? jpeg : raw;
}

// Encodes one frame and publishes it; whether it was written. Caller holds mu_.
bool ClipNode::encode_and_publish(CameraFrame& f) {
  SimulatedPerception sim;
  if (oracle_) {
    sim.instance = f.instance ? &*f.instance : nullptr;
    sim.camera_position_m = f.camera_position_m;
  }
  auto r = encoder_->encode_image(f.rgb, oracle_ ? &sim : nullptr);
  if (!r.ok()) {
    ++failures_;
    last_error_ = r.error().message;
    encode_rejects_.reject("encode failed", r.error().message);
    return false;
  }
  patches_w_.write(transport::borrow_msg(*r, f.stamp, f.frame_id));
  meter_.record(wall_time(), ms_since(f.received));
  return true;
}

void ClipNode::queue_for_encoder(CameraFrame f) {
  std::lock_guard lk(mu_);
  if (queue_.push(std::move(f))) ++dropped_;
  cv_.notify_one();
}

std::optional<Eigen::Vector3d> ClipNode::camera_position(Time stamp) {
  auto T = pose_buffer_->lookup(stamp);
  if (!T.ok()) {
    if (!warned_no_pose_) {
      log_->warn("no pose at frame stamp {:.3f} s ({}); oracle frames go without distance falloff",
                 stamp.seconds(), T.error().message);
      warned_no_pose_ = true;
    }
    return std::nullopt;
  }
  return (*T) * o_.config.oracle_camera_offset_m;
}

void ClipNode::publish_health(const std::string& state, const std::string& message) {
  auto h = transport::zeroed<sage_msgs_msg_dds__ComponentHealth_>();
  const Time now = wall_time();
  h.header.stamp = transport::to_msg(now);
  h.header.frame_id = borrow(kEmpty);
  h.component = borrow(kComponent);
  const std::string backend(encoder_->backend());
  h.backend = borrow(backend);
  h.model_id = borrow(encoder_->model_id());
  h.state = borrow(state);
  h.rate_hz = static_cast<float>(meter_.rate_hz(now));
  h.queue_depth = static_cast<uint32_t>(queue_.size());
  h.latency_ms = static_cast<float>(meter_.mean_latency_ms(now));
  h.processed = meter_.total();
  h.dropped = dropped_;
  h.message = borrow(message);
  health_w_.write(h);
}

// ---- inputs ----

void ClipNode::on_heartbeat(const sage_msgs_msg_dds__Heartbeat_& m) {
  if (o_.lockstep) {
    lockstep_.on_heartbeat(view_string(m.node), m.sequence, transport::from_msg(m.header.stamp),
                           m.has_camera, m.has_color);
  }
}

void ClipNode::on_query(const sage_msgs_msg_dds__TextQuery_& m) {
  auto query = transport::from_msg(m);
  if (!query.ok()) {
    query_rejects_.reject(query.rejection.reason, query.rejection.detail);
    return;
  }
  const std::string& text = query.value->text;
  std::lock_guard lk(mu_);
  auto r = encoder_->encode_text(text);
  if (!r.ok()) {
    query_rejects_.reject("cannot embed", r.error().message);
    return;
  }
  transport::QueryAnswer a{query.value->query_id, query.value->stamp, std::move(*r)};
  a.embedding.text = text;  // answered for the text as asked
  query_w_.write(transport::borrow_msg(a));
  log_->info("query {} '{}' embedded ({} values, model {})", a.query_id, text,
             a.embedding.embedding.size(), a.embedding.model_id);
}

void ClipNode::on_ground_truth(const sage_msgs_msg_dds__SimGroundTruth_& m) {
#ifdef SAGE_HAVE_ORACLE
  auto objs = oracle_objects(m);
  std::lock_guard lk(mu_);
  auto* oe = dynamic_cast<sim::oracle::OracleEncoder*>(encoder_.get());
  if (oe != nullptr) {
    if (auto s = oe->set_ground_truth(std::move(objs)); !s.ok()) {
      log_->error("ground truth refused: {}", s.error().message);
      return;
    }
  }
  log_->info("ground truth of '{}': {} objects", view_string(m.scene),
             transport::view(m.objects).size());
  have_gt_ = true;
#else
  (void)m;
#endif
}

void ClipNode::on_odometry(const nav_msgs_msg_dds__Odometry_& m) {
  auto c = transport::from_msg(m);
  if (!c.ok()) {
    odom_rejects_.reject(c.rejection.reason, c.rejection.detail);
    sync_.on_odometry(transport::from_msg(m.header.stamp));
    return;
  }
  if (auto s = pose_buffer_->add(c.value->stamp, c.value->T_world_body); !s.ok()) {
    odom_rejects_.reject("pose refused", s.error().message);
  }
  sync_.on_odometry(c.value->stamp);
}

void ClipNode::on_instance(const sensor_msgs_msg_dds__Image_& m) {
  sync_.on_instance(transport::from_msg(m.header.stamp), [&]() -> std::optional<common::Image> {
    auto c = transport::instance_image_from_msg(m);
    if (!c.ok()) {
      instance_rejects_.reject(c.rejection.reason, c.rejection.detail);
      return std::nullopt;
    }
    return std::move(*c.value);
  });
}

void ClipNode::on_color(const sensor_msgs_msg_dds__Image_& m) {
  const Time stamp = transport::from_msg(m.header.stamp);
  auto f = sync_.on_colour(stamp, [&]() -> std::optional<CameraFrame> {
    auto c = transport::color_image_from_msg(m);
    if (!c.ok()) {
      color_rejects_.reject(c.rejection.reason, c.rejection.detail);
      return std::nullopt;
    }
    return CameraFrame{stamp,
                       std::string(view_string(m.header.frame_id)),
                       std::move(*c.value),
                       std::nullopt,
                       std::nullopt,
                       SteadyClock::now()};
  });
  if (f) queue_for_encoder(std::move(*f));
}

void ClipNode::on_compressed_color(const sensor_msgs_msg_dds__CompressedImage_& m) {
  const Time stamp = transport::from_msg(m.header.stamp);
  auto f = sync_.on_colour(stamp, [&]() -> std::optional<CameraFrame> {
    const auto bytes = transport::view(m.data);
    auto img = codec::decode_color(view_string(m.format),
                                   std::span<const uint8_t>(bytes.data(), bytes.size()));
    if (!img.ok()) {
      color_rejects_.reject("undecodable", img.error().message);
      return std::nullopt;
    }
    img->stamp = stamp;
    img->frame_id = std::string(view_string(m.header.frame_id));
    std::string frame_id = img->frame_id;
    return CameraFrame{stamp,        std::move(frame_id), std::move(*img),
                       std::nullopt, std::nullopt,        SteadyClock::now()};
  });
  if (f) queue_for_encoder(std::move(*f));
}

// ---- frames ----

void ClipNode::process_realtime_pairs() {
  // Pair selected colour frames with their instance images (same stamp).
  if (!have_gt_ && sync_.has_pending() && !warned_no_gt_) {
    log_->warn("no ground truth yet (rt/sage/sim/ground_truth): oracle frames wait");
    warned_no_gt_ = true;
  }
  uint64_t dropped = 0;
  for (CameraFrame& f : sync_.take_paired(have_gt_, dropped)) {
    f.camera_position_m = camera_position(f.stamp);
    queue_for_encoder(std::move(f));
  }
  std::lock_guard lk(mu_);
  dropped_ += dropped;
}

void ClipNode::process_lockstep() {
  // Frames in stamp order, each once everything it needs is in.
  while (!common::stop_requested()) {
    const auto frame = lockstep_.front();
    if (!frame) break;
    auto ready = sync_.take_lockstep(frame->stamp, frame->has_color);
    if (!ready) break;
    if (sync_.out_of_order() > out_of_order_reported_) {
      log_->warn("lockstep: camera frame {:.3f} s arrived after a newer one",
                 frame->stamp.seconds());
      out_of_order_reported_ = sync_.out_of_order();
    }
    uint32_t outputs = 0;
    if (ready->encode) {
      if (oracle_) ready->encode->camera_position_m = camera_position(ready->encode->stamp);
      std::lock_guard lk(mu_);
      if (encode_and_publish(*ready->encode)) outputs = 1;
    } else if (ready->dropped) {
      std::lock_guard lk(mu_);
      ++dropped_;
    }
    // No trajectories or setpoints from this node: last_command_id 0.
    ack_w_.write(transport::borrow_msg(lockstep_.ack_front(0, outputs), kNode));
  }
  // Inputs of frames never announced (a sim restarted, or frames before we registered).
  sync_.trim(64);
}

void ClipNode::health_timer() {
  if (SteadyClock::now() - last_health_ <=
      std::chrono::duration<double>(1.0 / o_.config.health_rate_hz)) {
    return;
  }
  std::lock_guard lk(mu_);
  std::string state = meter_.total() == 0 ? "starting" : "ok";
  std::string message =
      std::to_string(meter_.total()) + " frames encoded, " + std::to_string(dropped_) + " dropped";
  if (failures_ > 0) {
    state = "degraded";
    message += ", " + std::to_string(failures_) + " failed (last: " + last_error_ + ")";
  }
  if (oracle_ && !have_gt_) message += "; waiting for ground truth";
  if (o_.lockstep && !lockstep_.simulator_seen()) message += "; waiting for the simulator";
  publish_health(state, message);
  if (state != prev_state_) log_->info("health: {} ({})", state, message);
  prev_state_ = state;
  last_health_ = SteadyClock::now();
}

void ClipNode::spin_once(std::chrono::milliseconds wait) {
  if (o_.lockstep) {
    const bool colour_matched =
        color_r_ ? color_r_->raw().matched_writers() > 0 : jpeg_r_->raw().matched_writers() > 0;
    const bool inputs_ready = colour_matched && hb_r_.raw().matched_writers() > 0 &&
                              (!oracle_ || (instance_r_->raw().matched_writers() > 0 && have_gt_ &&
                                            odom_r_->raw().matched_writers() > 0));
    if (auto seq = lockstep_.heartbeat_due(common::WallClock::steady_now(), inputs_ready)) {
      hb_w_.write(transport::registration_msg(kNode, *seq, wall_time()));
    }
  }
  ws_.wait(wait);
  hb_r_.take([&](const auto& m, const dds_sample_info_t&) { on_heartbeat(m); });
  query_r_.take([&](const auto& m, const dds_sample_info_t&) { on_query(m); });
  if (oracle_) {
    gt_r_->take([&](const auto& m, const dds_sample_info_t&) { on_ground_truth(m); });
    odom_r_->take([&](const auto& m, const dds_sample_info_t&) { on_odometry(m); }, 64);
    instance_r_->take([&](const auto& m, const dds_sample_info_t&) { on_instance(m); });
  }
  if (color_r_) color_r_->take([&](const auto& m, const dds_sample_info_t&) { on_color(m); });
  if (jpeg_r_) {
    jpeg_r_->take([&](const auto& m, const dds_sample_info_t&) { on_compressed_color(m); });
  }
  if (!o_.lockstep && oracle_) process_realtime_pairs();
  if (o_.lockstep) process_lockstep();
  health_timer();
}

void ClipNode::shut_down() {
  stop_worker();
  {
    std::lock_guard lk(mu_);
    publish_health("stopped", std::to_string(meter_.total()) + " frames encoded, " +
                                  std::to_string(dropped_) + " dropped");
    log_->info("stopped: {} frames encoded, {} dropped, {} failed", meter_.total(), dropped_,
               failures_);
  }
  color_rejects_.log_summary();
  instance_rejects_.log_summary();
  odom_rejects_.log_summary();
  query_rejects_.log_summary();
  encode_rejects_.log_summary();
}

int run_clip_node(const ClipNodeOptions& o, const transport::DomainOptions& dds) {
  auto log = common::logger(kNode);
  common::install_stop_handlers();  // idempotent (node_main installs them too)
  transport::Participant p(dds);
  auto node = ClipNode::create(o, p);
  if (!node.ok()) {
    log->error("{}", node.error().message);
    return 2;
  }
  log->info("{}; lockstep {}; input {}; waiting for colour frames on {}", dds.describe(),
            o.lockstep, o.config.input, (*node)->input_topic());
  while (!common::stop_requested()) (*node)->spin_once(std::chrono::milliseconds(50));
  (*node)->shut_down();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  return 0;
}

}  // namespace sage::clip
