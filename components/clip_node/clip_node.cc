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

// One colour frame on its way to the encoder.
struct Frame {
  Time stamp;
  std::string frame_id;
  common::Image rgb;
  std::optional<common::Image> instance;          // oracle
  std::optional<Eigen::Vector3d> camera_position_m;  // oracle
  SteadyClock::time_point received;
};

#ifdef SAGE_HAVE_ORACLE
// Ground truth -> oracle objects: the world-axis-aligned box around each oriented box.
std::vector<sim::oracle::OracleObject> oracle_objects(const sage_msgs_msg_dds__SimGroundTruth_& m) {
  std::vector<sim::oracle::OracleObject> out;
  for (const auto& o : transport::view(m.objects)) {
    sim::oracle::OracleObject x;
    x.instance_id = o.instance_id;
    x.category = std::string(view_string(o.category));
    const Eigen::Quaterniond q(o.pose.orientation.w, o.pose.orientation.x, o.pose.orientation.y,
                               o.pose.orientation.z);
    const Eigen::Matrix3d R = q.norm() > 0.5 ? q.normalized().toRotationMatrix()
                                             : Eigen::Matrix3d::Identity();
    const Eigen::Vector3d half(o.size.x / 2, o.size.y / 2, o.size.z / 2);
    x.box_center_m = {o.pose.position.x, o.pose.position.y, o.pose.position.z};
    x.box_size_m = 2.0 * (R.cwiseAbs() * half);
    out.push_back(std::move(x));
  }
  return out;
}
#endif

}  // namespace

int run_clip_node(const ClipNodeOptions& o, const transport::DomainOptions& dds) {
  auto log = common::logger(kNode);
  common::install_stop_handlers();  // idempotent (node_main installs them too)
  const ClipServerConfig& cfg = o.config;

  const auto t_load = SteadyClock::now();
  auto created = make_encoder(cfg);
  if (!created.ok()) {
    log->error("{}", created.error().message);
    return 2;
  }
  std::unique_ptr<Encoder> encoder = std::move(created.value());
  const bool oracle = encoder->needs_simulated_perception();
  log->info("encoder: backend {}, model {}, features {}, dim {} (loaded in {:.0f} ms)",
            encoder->backend(), encoder->model_id(), encoder->feature_type(), encoder->dim(),
            ms_since(t_load));
  log->info("configuration:\n{}", common::describe_config(cfg));

  transport::Participant p(dds);
  namespace t = transport::topics;
  const bool compressed = cfg.input == "compressed";
  std::optional<transport::Reader<sensor_msgs_msg_dds__Image_>> color_r;
  std::optional<transport::Reader<sensor_msgs_msg_dds__CompressedImage_>> jpeg_r;
  if (compressed) {
    jpeg_r.emplace(p, t::kColorCompressed);
  } else {
    color_r.emplace(p, t::kColor);
  }
  transport::Reader<sage_msgs_msg_dds__TextQuery_> query_r(p, t::kTextQuery);
  transport::Reader<sage_msgs_msg_dds__Heartbeat_> hb_r(p, t::kLockstepHeartbeat);
  std::optional<transport::Reader<sensor_msgs_msg_dds__Image_>> instance_r;
  std::optional<transport::Reader<sage_msgs_msg_dds__SimGroundTruth_>> gt_r;
  std::optional<transport::Reader<nav_msgs_msg_dds__Odometry_>> odom_r;
  if (oracle) {
    instance_r.emplace(p, t::kSimInstance);
    gt_r.emplace(p, t::kSimGroundTruth);
    odom_r.emplace(p, t::kOdometry);
  }
  transport::Writer<sage_msgs_msg_dds__PatchEmbeddings_> patches_w(p, t::kPatches);
  transport::Writer<sage_msgs_msg_dds__QueryEmbedding_> query_w(p, t::kQueryEmbedding);
  transport::Writer<sage_msgs_msg_dds__ComponentHealth_> health_w(p, t::kClipHealth);
  transport::Writer<sage_msgs_msg_dds__Heartbeat_> hb_w(p, t::kLockstepHeartbeat);
  transport::Writer<sage_msgs_msg_dds__Ack_> ack_w(p, t::kLockstepAck);
  transport::WaitSet ws(p);
  if (color_r) ws.attach(color_r->raw(), 0);
  if (jpeg_r) ws.attach(jpeg_r->raw(), 0);
  ws.attach(query_r.raw(), 0);
  ws.attach(hb_r.raw(), 0);
  if (oracle) {
    ws.attach(instance_r->raw(), 0);
    ws.attach(gt_r->raw(), 0);
    ws.attach(odom_r->raw(), 0);
  }
  common::RejectCounter color_rejects(log, "colour image");
  common::RejectCounter instance_rejects(log, "instance image");
  common::RejectCounter odom_rejects(log, "odometry");
  common::RejectCounter query_rejects(log, "text query");
  common::RejectCounter encode_rejects(log, "encoder");

  // Shared between the DDS thread and the encoder thread.
  std::mutex mu;  // guards everything below up to `worker`, and the encoder
  std::condition_variable cv;
  DropOldestQueue<Frame> queue(cfg.frames.queue_depth);
  ThroughputMeter meter(5.0);
  uint64_t dropped = 0;
  uint64_t failures = 0;
  std::string last_error;
  bool have_gt = false;

  // Encodes one frame and publishes it; whether it was written. Caller holds `mu`.
  auto encode_and_publish = [&](Frame& f) -> bool {
    SimulatedPerception sim;
    if (oracle) {
      sim.instance = f.instance ? &*f.instance : nullptr;
      sim.camera_position_m = f.camera_position_m;
    }
    auto r = encoder->encode_image(f.rgb, oracle ? &sim : nullptr);
    if (!r.ok()) {
      ++failures;
      last_error = r.error().message;
      encode_rejects.reject("encode failed", r.error().message);
      return false;
    }
    patches_w.write(transport::borrow_msg(*r, f.stamp, f.frame_id));
    meter.record(wall_time(), ms_since(f.received));
    return true;
  };

  auto answer_query = [&](const sage_msgs_msg_dds__TextQuery_& m) {
    auto query = transport::from_msg(m);
    if (!query.ok()) {
      query_rejects.reject(query.rejection.reason, query.rejection.detail);
      return;
    }
    const std::string& text = query.value->text;
    std::lock_guard lk(mu);
    auto r = encoder->encode_text(text);
    if (!r.ok()) {
      query_rejects.reject("cannot embed", r.error().message);
      return;
    }
    transport::QueryAnswer a{query.value->query_id, query.value->stamp, std::move(*r)};
    a.embedding.text = text;  // answered for the text as asked
    query_w.write(transport::borrow_msg(a));
    log->info("query {} '{}' embedded ({} values, model {})", a.query_id, text,
              a.embedding.embedding.size(), a.embedding.model_id);
  };

  auto publish_health = [&](const std::string& state, const std::string& message) {
    auto h = transport::zeroed<sage_msgs_msg_dds__ComponentHealth_>();
    const Time now = wall_time();
    h.header.stamp = transport::to_msg(now);
    h.header.frame_id = borrow(kEmpty);
    h.component = borrow(kComponent);
    const std::string backend(encoder->backend());
    h.backend = borrow(backend);
    h.model_id = borrow(encoder->model_id());
    h.state = borrow(state);
    h.rate_hz = static_cast<float>(meter.rate_hz(now));
    h.queue_depth = static_cast<uint32_t>(queue.size());
    h.latency_ms = static_cast<float>(meter.mean_latency_ms(now));
    h.processed = meter.total();
    h.dropped = dropped;
    h.message = borrow(message);
    health_w.write(h);
  };

  // Real time: one encoder thread.
  std::thread worker;
  if (!o.lockstep) {
    worker = std::thread([&] {
      std::unique_lock lk(mu);
      while (!common::stop_requested()) {
        cv.wait_for(lk, std::chrono::milliseconds(100), [&] { return !queue.empty() || common::stop_requested(); });
        if (auto f = queue.pop()) encode_and_publish(*f);
      }
    });
  }

  FrameSelector selector(cfg.frames);
  auto pose_buffer = mapping::PoseBuffer::create({2.0, 0.2, 10000});
  std::map<int64_t, Frame> pending;                        // oracle: colour frames awaiting instance
  std::map<int64_t, std::optional<common::Image>> instances;  // oracle: by stamp
  lockstep::LockstepClient lockstep_client;                 // lockstep: frames, registration
  std::map<int64_t, std::optional<Frame>> colour_q;          // lockstep: frames by stamp
  // Lockstep: the selection of a stamp, decided at its first sample (colour or instance).
  // Camera frames arrive in stamp order (the simulator sends a frame only after every Ack of
  // the previous one), so this is the order offer() must see, and unselected frames are
  // never converted (two ~1 MB copies per camera frame saved).
  std::map<int64_t, bool> selected;
  int64_t newest_decided_ns = std::numeric_limits<int64_t>::min();
  int64_t newest_odom_ns = std::numeric_limits<int64_t>::min();
  bool warned_no_pose = false;
  bool warned_no_gt = false;
  auto last_health = SteadyClock::now() - std::chrono::hours(1);
  std::string prev_state;

  auto camera_position = [&](Time stamp) -> std::optional<Eigen::Vector3d> {
    auto T = pose_buffer->lookup(stamp);
    if (!T.ok()) {
      if (!warned_no_pose) {
        log->warn("no pose at frame stamp {:.3f} s ({}); oracle frames go without distance falloff",
                  stamp.seconds(), T.error().message);
        warned_no_pose = true;
      }
      return std::nullopt;
    }
    return (*T) * cfg.oracle_camera_offset_m;
  };

  // A received colour frame: `make` converts (decodes) it, nullopt when that fails. Real
  // time: selection first, so unselected frames are never converted.
  auto select_lockstep = [&](int64_t ns) {
    if (auto it = selected.find(ns); it != selected.end()) return it->second;
    if (ns < newest_decided_ns) {
      log->warn("lockstep: camera frame {:.3f} s arrived after a newer one", ns * 1e-9);
    }
    newest_decided_ns = std::max(newest_decided_ns, ns);
    return selected[ns] = selector.offer(Time::from_nanoseconds(ns));
  };
  auto on_colour = [&](Time stamp, const std::function<std::optional<Frame>()>& make) {
    if (o.lockstep) {
      colour_q[stamp.nanoseconds()] =
          select_lockstep(stamp.nanoseconds()) ? make() : std::nullopt;
      return;
    }
    if (!selector.offer(stamp)) return;
    std::optional<Frame> f = make();
    if (!f) return;
    if (oracle) {
      pending[stamp.nanoseconds()] = std::move(*f);
      return;
    }
    std::lock_guard lk(mu);
    if (queue.push(std::move(*f))) ++dropped;
    cv.notify_one();
  };

  log->info("{}; lockstep {}; input {}; waiting for colour frames on {}", dds.describe(),
            o.lockstep, cfg.input, compressed ? t::kColorCompressed.name : t::kColor.name);
  while (!common::stop_requested()) {
    const bool colour_matched = color_r ? color_r->raw().matched_writers() > 0
                                        : jpeg_r->raw().matched_writers() > 0;
    const bool inputs_ready =
        colour_matched && hb_r.raw().matched_writers() > 0 &&
        (!oracle || (instance_r->raw().matched_writers() > 0 && have_gt &&
                     odom_r->raw().matched_writers() > 0));
    if (o.lockstep) {
      if (auto seq = lockstep_client.heartbeat_due(common::WallClock::steady_now(), inputs_ready)) {
        hb_w.write(transport::registration_msg(kNode, *seq, wall_time()));
      }
    }
    ws.wait(std::chrono::milliseconds(50));

    hb_r.take([&](const sage_msgs_msg_dds__Heartbeat_& m, const dds_sample_info_t&) {
      if (o.lockstep) {
        lockstep_client.on_heartbeat(view_string(m.node), m.sequence,
                                     transport::from_msg(m.header.stamp), m.has_camera,
                                     m.has_color);
      }
    });
    query_r.take([&](const sage_msgs_msg_dds__TextQuery_& m, const dds_sample_info_t&) {
      answer_query(m);
    });
    if (oracle) {
      gt_r->take([&](const sage_msgs_msg_dds__SimGroundTruth_& m, const dds_sample_info_t&) {
#ifdef SAGE_HAVE_ORACLE
        auto objs = oracle_objects(m);
        std::lock_guard lk(mu);
        auto* oe = dynamic_cast<sim::oracle::OracleEncoder*>(encoder.get());
        if (oe != nullptr) {
          if (auto s = oe->set_ground_truth(std::move(objs)); !s.ok()) {
            log->error("ground truth refused: {}", s.error().message);
            return;
          }
        }
        log->info("ground truth of '{}': {} objects", view_string(m.scene), transport::view(m.objects).size());
        have_gt = true;
#else
        (void)m;
#endif
      });
      odom_r->take([&](const nav_msgs_msg_dds__Odometry_& m, const dds_sample_info_t&) {
        auto c = transport::from_msg(m);
        if (!c.ok()) {
          odom_rejects.reject(c.rejection.reason, c.rejection.detail);
          newest_odom_ns = std::max(newest_odom_ns, transport::from_msg(m.header.stamp).nanoseconds());
          return;
        }
        if (auto s = pose_buffer->add(c.value->stamp, c.value->T_world_body); !s.ok()) {
          odom_rejects.reject("pose refused", s.error().message);
        }
        newest_odom_ns = std::max(newest_odom_ns, c.value->stamp.nanoseconds());
      }, 64);
      instance_r->take([&](const sensor_msgs_msg_dds__Image_& m, const dds_sample_info_t&) {
        const Time stamp = transport::from_msg(m.header.stamp);
        if (o.lockstep && !select_lockstep(stamp.nanoseconds())) {
          instances[stamp.nanoseconds()] = std::nullopt;  // not encoded: no copy
          return;
        }
        auto c = transport::from_msg(m);
        if (!c.ok()) {
          instance_rejects.reject(c.rejection.reason, c.rejection.detail);
          instances[stamp.nanoseconds()] = std::nullopt;
        } else if (c.value->encoding != common::Encoding::kInstance32SC1) {
          instance_rejects.reject("encoding", "instance image must be 32SC1");
          instances[stamp.nanoseconds()] = std::nullopt;
        } else {
          instances[stamp.nanoseconds()] = std::move(*c.value);
        }
      });
    }
    if (color_r) {
      color_r->take([&](const sensor_msgs_msg_dds__Image_& m, const dds_sample_info_t&) {
        const Time stamp = transport::from_msg(m.header.stamp);
        on_colour(stamp, [&]() -> std::optional<Frame> {
          auto c = transport::from_msg(m);
          if (!c.ok()) {
            color_rejects.reject(c.rejection.reason, c.rejection.detail);
            return std::nullopt;
          }
          if (c.value->encoding != common::Encoding::kRgb8 &&
              c.value->encoding != common::Encoding::kBgr8) {
            color_rejects.reject("encoding", "colour image must be rgb8 or bgr8, got " +
                                                 std::string(common::to_string(c.value->encoding)));
            return std::nullopt;
          }
          return Frame{stamp, std::string(view_string(m.header.frame_id)), std::move(*c.value),
                       std::nullopt, std::nullopt, SteadyClock::now()};
        });
      });
    }
    if (jpeg_r) {
      jpeg_r->take([&](const sensor_msgs_msg_dds__CompressedImage_& m, const dds_sample_info_t&) {
        const Time stamp = transport::from_msg(m.header.stamp);
        on_colour(stamp, [&]() -> std::optional<Frame> {
          const auto bytes = transport::view(m.data);
          auto img = codec::decode_color(view_string(m.format),
                                         std::span<const uint8_t>(bytes.data(), bytes.size()));
          if (!img.ok()) {
            color_rejects.reject("undecodable", img.error().message);
            return std::nullopt;
          }
          img->stamp = stamp;
          img->frame_id = std::string(view_string(m.header.frame_id));
          std::string frame_id = img->frame_id;
          return Frame{stamp, std::move(frame_id), std::move(*img), std::nullopt, std::nullopt,
                       SteadyClock::now()};
        });
      });
    }

    if (!o.lockstep && oracle) {
      // Pair selected colour frames with their instance images (same stamp).
      if (!have_gt && !pending.empty() && !warned_no_gt) {
        log->warn("no ground truth yet (rt/sage/sim/ground_truth): oracle frames wait");
        warned_no_gt = true;
      }
      for (auto it = pending.begin(); it != pending.end() && have_gt;) {
        auto in = instances.find(it->first);
        if (in == instances.end()) {
          ++it;
          continue;
        }
        Frame f = std::move(it->second);
        it = pending.erase(it);
        if (!in->second) {
          std::lock_guard lk(mu);
          ++dropped;
          continue;
        }
        f.instance = std::move(*in->second);
        f.camera_position_m = camera_position(f.stamp);
        std::lock_guard lk(mu);
        if (queue.push(std::move(f))) ++dropped;
        cv.notify_one();
      }
      // Bounded: frames whose partner did not come within 2 s are dropped.
      const int64_t newest = std::max(pending.empty() ? 0 : pending.rbegin()->first,
                                      instances.empty() ? 0 : instances.rbegin()->first);
      const int64_t horizon = newest - 2'000'000'000;
      for (auto it = pending.begin(); it != pending.end() && it->first < horizon;) {
        it = pending.erase(it);
        std::lock_guard lk(mu);
        ++dropped;
      }
      instances.erase(instances.begin(), instances.lower_bound(horizon));
      while (instances.size() > 16) instances.erase(instances.begin());
    }

    if (o.lockstep) {
      // Frames in stamp order, each once everything it needs is in.
      while (!common::stop_requested()) {
        const auto front = lockstep_client.front();
        if (!front) break;
        const int64_t ns = front->stamp.nanoseconds();
        const auto& info = *front;
        uint32_t frame_outputs = 0;
        if (info.has_color) {
          auto c = colour_q.find(ns);
          if (c == colour_q.end()) break;
          if (oracle && (instances.find(ns) == instances.end() || newest_odom_ns < ns)) break;
          std::optional<Frame> f = std::move(c->second);
          if (f && select_lockstep(ns)) {
            bool ok = true;
            if (oracle) {
              auto& in = instances[ns];
              ok = in.has_value();
              if (ok) {
                f->instance = std::move(*in);
                f->camera_position_m = camera_position(f->stamp);
              }
            }
            std::lock_guard lk(mu);
            if (ok && encode_and_publish(*f)) {
              frame_outputs = 1;
            } else if (!ok) {
              ++dropped;
            }
          }
          colour_q.erase(colour_q.begin(), std::next(colour_q.find(ns)));
          instances.erase(instances.begin(), instances.upper_bound(ns));
          selected.erase(selected.begin(), selected.upper_bound(ns));
        }
        // No trajectories or setpoints from this node: last_command_id 0.
        ack_w.write(transport::borrow_msg(lockstep_client.ack_front(0, frame_outputs), kNode));
      }
      // Inputs of frames never announced (a sim restarted, or frames before we registered).
      while (colour_q.size() > 64) colour_q.erase(colour_q.begin());
      while (instances.size() > 64) instances.erase(instances.begin());
    }

    if (SteadyClock::now() - last_health > std::chrono::duration<double>(1.0 / cfg.health_rate_hz)) {
      std::lock_guard lk(mu);
      std::string state = meter.total() == 0 ? "starting" : "ok";
      std::string message = std::to_string(meter.total()) + " frames encoded, " +
                            std::to_string(dropped) + " dropped";
      if (failures > 0) {
        state = "degraded";
        message += ", " + std::to_string(failures) + " failed (last: " + last_error + ")";
      }
      if (oracle && !have_gt) message += "; waiting for ground truth";
      if (o.lockstep && !lockstep_client.simulator_seen()) message += "; waiting for the simulator";
      publish_health(state, message);
      if (state != prev_state) log->info("health: {} ({})", state, message);
      prev_state = state;
      last_health = SteadyClock::now();
    }
  }
  cv.notify_all();
  if (worker.joinable()) worker.join();
  {
    std::lock_guard lk(mu);
    publish_health("stopped", std::to_string(meter.total()) + " frames encoded, " +
                                  std::to_string(dropped) + " dropped");
    log->info("stopped: {} frames encoded, {} dropped, {} failed", meter.total(), dropped, failures);
  }
  color_rejects.log_summary();
  instance_rejects.log_summary();
  odom_rejects.log_summary();
  query_rejects.log_summary();
  encode_rejects.log_summary();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  return 0;
}

}  // namespace sage::clip
