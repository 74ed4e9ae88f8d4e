#include "platform/voxl_node/bridge_node.h"

#include <poll.h>

#include <atomic>
#include <csignal>
#include <cstring>
#include <map>
#include <memory>
#include <optional>
#include <vector>

#include "components/codec/image_codec.h"
#include "components/common/clock.h"
#include "components/common/config.h"
#include "components/common/log.h"
#include "components/common/stop_signal.h"
#include "components/transport/convert.h"
#include "components/transport/endpoint.h"
#include "components/transport/sequence.h"
#include "components/transport/topics.h"
#include "platform/voxl/mpa_pipe.h"
#include "platform/voxl/voxl_frames.h"

namespace sage::voxl {
namespace {

using common::Duration;
using common::Time;
using transport::borrow;

namespace t = transport::topics;
const std::string kNode = "sage-voxl-bridge";
const std::string kDepthFrame = "depth_optical";
const std::string kColorFrame = "color_optical";
const std::string kPlumbBob = "plumb_bob";
constexpr double kHealthPeriodS = 1.0;

// The info "type" each input must have (libmodal_pipe type strings).
std::string expected_type(const std::string& format) {
  if (format == "point_cloud") return "point_cloud_metadata_t";
  if (format == "tof2") return "tof2_data_t";
  if (format == "pose_vel_6dof") return "pose_vel_6dof_t";
  if (format == "vio") return "vio_data_t";
  return "camera_image_metadata_t";
}

// Logs (rate-limited by RejectCounter) the framing errors a stream found since last time.
void report_stream_errors(const PacketStreamStats& st, BridgeInput& in,
                          common::RejectCounter& rejects) {
  const uint64_t errors = st.decode_errors + st.resyncs;
  if (errors > in.stream_errors_seen) {
    rejects.reject("bad packet", st.last_error);
    in.stream_errors_seen = errors;
  }
}

}  // namespace

common::Result<std::unique_ptr<BridgeNode>> BridgeNode::create(const BridgeNodeOptions& o,
                                                               const transport::Participant& p) {
  auto log = common::logger(kNode);
  const BridgeConfig& c = o.config;
  log->info("configuration:\n{}", common::describe_config(c));
  log->info("MPA root {}", o.mpa_root);

  // Extrinsics: the ToF and colour cameras (VOXL camera frame = optical) and the IMU.
  auto ext = Extrinsics::load(c.extrinsics_file);
  if (!ext.ok()) return common::Error{"extrinsics: " + ext.error().message};
  auto T_frd_tof = ext->lookup(c.body_frame, c.tof_frame);
  if (!T_frd_tof.ok()) return common::Error{"extrinsics: " + T_frd_tof.error().message};
  auto projector = DepthProjector::create(c, T_flu_optical_from_T_frd_camera(T_frd_tof.value()));
  if (!projector.ok()) return projector.error();
  const Eigen::Vector3d& mount = projector->mount_position_m();
  log->info(
      "depth: virtual camera {}x{} px, hfov {:.1f} deg, at body FLU ({:.3f}, {:.3f}, {:.3f}) m, "
      "pitched down {:.2f} deg; the explorer must use integrator.camera_position_body_m: "
      "[{:.3f}, {:.3f}, {:.3f}] and integrator.camera_pitch_down_deg: {:.2f}",
      c.depth_width_px, c.depth_height_px, c.depth_hfov_deg, mount.x(), mount.y(), mount.z(),
      projector->mount_pitch_down_deg(), mount.x(), mount.y(), mount.z(),
      projector->mount_pitch_down_deg());
  // The colour camera's mount for the explorer's patch projection (its model: position and
  // pitch of a forward-looking camera, as for depth).
  if (auto T_frd_color = ext->lookup(c.body_frame, c.color_frame); !T_frd_color.ok()) {
    log->warn(
        "extrinsics: no colour camera '{}' ({}): the explorer takes colour and depth as "
        "one camera",
        c.color_frame, T_frd_color.error().message);
  } else {
    const Eigen::Isometry3d T = T_flu_optical_from_T_frd_camera(T_frd_color.value());
    const Eigen::Vector3d z = T.linear().col(2);  // optical axis in body FLU
    const double side_deg = std::atan2(z.y(), z.x()) * 180.0 / M_PI;
    const double pitch_deg = std::atan2(-z.z(), std::hypot(z.x(), z.y())) * 180.0 / M_PI;
    const Eigen::Isometry3d model =
        common::T_body_optical(T.translation(), pitch_deg * M_PI / 180.0);
    const double off_deg =
        Eigen::AngleAxisd(model.linear().transpose() * T.linear()).angle() * 180.0 / M_PI;
    const Eigen::Vector3d pos = T.translation();
    log->info(
        "colour: camera '{}' at body FLU ({:.3f}, {:.3f}, {:.3f}) m, pitched down {:.2f} deg; "
        "the explorer must use color_camera_same_as_depth: false, "
        "color_camera_position_body_m: [{:.3f}, {:.3f}, {:.3f}] and "
        "color_camera_pitch_down_deg: {:.2f}",
        c.color_frame, pos.x(), pos.y(), pos.z(), pitch_deg, pos.x(), pos.y(), pos.z(), pitch_deg);
    if (off_deg > 2.0) {
      log->warn(
          "colour: the camera is {:.1f} deg (yaw {:.1f} deg) off the explorer's mount model "
          "(a forward-looking camera with pitch only): patches will be projected that far "
          "off",
          off_deg, side_deg);
    }
  }
  VioConversion vio_conv;
  if (c.odometry_pipe_format == "vio") {
    auto T_body_imu = ext->lookup(c.body_frame, c.imu_frame);
    if (!T_body_imu.ok()) return common::Error{"extrinsics: " + T_body_imu.error().message};
    vio_conv.T_body_imu = T_body_imu.value();
  }

  // Pipes: a present pipe of the wrong type is a configuration error; a missing one is
  // waited for (the MPA services may start after the bridge).
  std::vector<BridgeInput> inputs;
  auto add_input = [&](const std::string& role, const std::string& pipe,
                       const std::string& format) -> common::Status {
    if (pipe.empty()) return {};
    auto info = read_pipe_info(o.mpa_root, pipe);
    if (info.ok()) {
      const std::string type = (*info)["type"].get<std::string>();
      if (type != expected_type(format)) {
        return common::Error{"pipe '" + pipe + "' (" + role + ") has type '" + type +
                             "', expected '" + expected_type(format) + "' for " + role +
                             " (config " + role + "_pipe_format)"};
      }
      log->info("pipe '{}' ({}): type {}, server {}", pipe, role, type,
                info->value("server_name", std::string("?")));
    } else {
      log->warn("pipe '{}' ({}) is not available yet: {}; connecting when it appears", pipe, role,
                info.error().message);
    }
    PipeClientOptions po;
    po.mpa_root = o.mpa_root;
    po.pipe = pipe;
    po.client_name = c.client_name;
    po.name_seed = std::hash<std::string>{}(role);
    inputs.push_back({role, std::make_unique<PipeClient>(po), {}, 0, 0, 0, false});
    return {};
  };
  for (auto s : {add_input("depth", c.depth_pipe, c.depth_pipe_format),
                 add_input("colour", c.color_pipe, "camera"),
                 add_input("odometry", c.odometry_pipe, c.odometry_pipe_format)}) {
    if (!s.ok()) return s.error();
  }

  // The vehicle-side pipe: plan_msgs (trajectory mode) or the setpoint pipe.
  const bool setpoint_mode = c.command_mode == "setpoint";
  PipeServerOptions so;
  so.mpa_root = o.mpa_root;
  so.name = setpoint_mode ? c.setpoint_pipe : c.plan_pipe;
  so.type = setpoint_mode ? "setpoint_position_t" : "trajectory_t";
  so.server_name = kNode;
  so.with_control = true;
  so.pipe_size_bytes = 256 * 1024;
  auto server = PipeServer::create(so);
  if (!server.ok()) return server.error();
  log->info("serving '{}' ({}) for voxl-vision-hub", so.name, so.type);
  return std::unique_ptr<BridgeNode>(new BridgeNode(o, p, std::move(projector.value()), vio_conv,
                                                    std::move(inputs), std::move(server.value()),
                                                    so.name));
}

BridgeNode::BridgeNode(const BridgeNodeOptions& o, const transport::Participant& p,
                       DepthProjector projector, VioConversion vio_conv,
                       std::vector<BridgeInput> inputs, std::unique_ptr<PipeServer> server,
                       std::string server_pipe)
    : o_(o),
      c_(o_.config),
      log_(common::logger(kNode)),
      projector_(std::move(projector)),
      vio_conv_(vio_conv),
      inputs_(std::move(inputs)),
      server_(std::move(server)),
      server_pipe_(std::move(server_pipe)),
      setpoint_mode_(c_.command_mode == "setpoint"),
      cloud_stream_(make_point_cloud_stream()),
      tof2_stream_(make_tof2_stream()),
      color_stream_(make_camera_stream()),
      pose_stream_(make_pose_vel_6dof_stream()),
      vio_stream_(make_vio_stream()),
      feedback_stream_(make_traj_protocol_stream()),
      depth_w_(p, t::kDepth),
      depth_info_w_(p, t::kDepthInfo),
      color_info_w_(p, t::kColorInfo),
      odom_w_(p, t::kOdometry),
      health_w_(p, t::kVoxlHealth),
      traj_r_(p, t::kTrajectory),
      command_r_(p, t::kMissionCommand),
      status_r_(p, t::kMissionStatus),
      depth_rejects_(log_, "depth"),
      color_rejects_(log_, "colour"),
      odom_rejects_(log_, "odometry"),
      traj_rejects_(log_, "trajectory"),
      cmd_rejects_(log_, "mission command"),
      safety_(c_),
      jpeg_format_(codec::format_string(codec::ImageFormat::kJpeg)) {
  if (c_.color_jpeg) {
    jpeg_w_.emplace(p, t::kColorCompressed);
  } else {
    color_w_.emplace(p, t::kColor);
  }
  depth_info_w_.write(transport::camera_info_msg(projector_.intrinsics(), kDepthFrame, kPlumbBob));
  // VOXL stamps are CLOCK_MONOTONIC (steady_clock on Linux); SAGE's are wall time.
  stamp_offset_ = wall_.now() - common::WallClock::steady_now();
  vio_conv_.stamp_offset = stamp_offset_;
  log_->info("VOXL monotonic -> wall clock offset {:.6f} s", stamp_offset_.seconds());
  started_ = wall_.now();
}

// ---- the vehicle side ----

void BridgeNode::send(const std::vector<uint8_t>& bytes, const std::string& what) {
  const int n = server_->write_packet(bytes);
  if (n == 0 && !warned_no_vehicle_) {
    log_->warn("{}: no client on '{}' (is voxl-vision-hub in offboard_mode trajectory?)", what,
               server_pipe_);
    warned_no_vehicle_ = true;
  } else if (n > 0) {
    warned_no_vehicle_ = false;
  }
}

void BridgeNode::send_command(TrajCommand cmd, const std::string& why) {
  if (setpoint_mode_) {
    setpoint_traj_.reset();  // setpoints stop: vvhub holds the last one
    return;
  }
  auto bytes = encode_trajectory(forwarder_.command(cmd));
  if (bytes.ok()) send(bytes.value(), why);
}

void BridgeNode::on_vehicle() {
  for (const auto& name : server_->accept_clients()) {
    log_->info("'{}' client connected: {}", server_pipe_, name);
  }
  for (const auto& chunk : server_->read_control()) {
    for (const auto& fb : feedback_stream_.push(chunk)) {
      forwarder_.on_feedback(fb);
      if (fb.type == TrajProtocolType::kNack) {
        log_->warn("voxl-vision-hub NACK: {}", forwarder_.stats().last_feedback);
      } else if (fb.type == TrajProtocolType::kEstop) {
        log_->error("voxl-vision-hub ESTOP: trajectories refused until the bridge restarts");
      }
    }
  }
}

// ---- MPA inputs ----

void BridgeNode::on_depth_bytes(BridgeInput& in) {
  std::vector<std::vector<Eigen::Vector3f>> clouds;
  std::vector<int64_t> stamps;
  if (c_.depth_pipe_format == "point_cloud") {
    for (auto& pc : cloud_stream_.push(in.bytes)) {
      stamps.push_back(pc.timestamp_ns);
      clouds.push_back(std::move(pc.xyz));
    }
  } else {
    for (auto& f : tof2_stream_.push(in.bytes)) {
      stamps.push_back(f.timestamp_ns);
      clouds.push_back(std::move(f.points));
    }
  }
  for (size_t i = 0; i < clouds.size(); ++i) {
    const Time stamp = Time::from_nanoseconds(stamps[i]) + stamp_offset_;
    const common::Image img = projector_.project(clouds[i], stamp);
    depth_w_.write(transport::borrow_msg(img));
    ++depth_frames_;
    ++in.packets;
  }
  const auto& st =
      c_.depth_pipe_format == "point_cloud" ? cloud_stream_.stats() : tof2_stream_.stats();
  report_stream_errors(st, in, depth_rejects_);
}

void BridgeNode::on_colour_bytes(BridgeInput& in) {
  auto frames = color_stream_.push(in.bytes);
  report_stream_errors(color_stream_.stats(), in, color_rejects_);
  for (auto& f : frames) {
    ++in.packets;
    if ((color_frames_++ % static_cast<uint64_t>(c_.color_every_n_frames)) != 0) continue;
    const Time stamp = Time::from_nanoseconds(f.meta.timestamp_ns) + stamp_offset_;
    auto rgb = color_to_rgb(f, stamp);
    if (!rgb.ok()) {
      color_rejects_.reject("conversion", rgb.error().message);
      continue;
    }
    if (!color_K_ || color_K_->width != f.meta.width || color_K_->height != f.meta.height) {
      auto K = color_intrinsics(c_, f.meta.width, f.meta.height);
      if (!K.ok()) {
        color_rejects_.reject("intrinsics", K.error().message);
        continue;
      }
      color_K_ = K.value();
      color_info_w_.write(transport::camera_info_msg(*color_K_, kColorFrame, kPlumbBob));
      log_->info("colour: {}x{} px, fx {:.1f} px; every {} frame(s) sent as {}", f.meta.width,
                 f.meta.height, color_K_->fx, c_.color_every_n_frames,
                 c_.color_jpeg ? "JPEG" : "rgb8");
    }
    rgb.value().frame_id = kColorFrame;
    if (jpeg_w_) {
      auto jpg = codec::encode(rgb.value(), codec::ImageFormat::kJpeg, c_.color_jpeg_quality);
      if (!jpg.ok()) {
        color_rejects_.reject("jpeg", jpg.error().message);
        continue;
      }
      auto m = transport::zeroed<sensor_msgs_msg_dds__CompressedImage_>();
      m.header.stamp = transport::to_msg(stamp);
      m.header.frame_id = borrow(kColorFrame);
      m.format = borrow(jpeg_format_);
      transport::borrow(m.data, jpg->data(), jpg->size());
      jpeg_w_->write(m);
    } else {
      color_w_->write(transport::borrow_msg(rgb.value()));
    }
  }
}

void BridgeNode::on_odometry_bytes(BridgeInput& in, Time now) {
  std::vector<common::Result<common::Odometry>> odoms;
  if (c_.odometry_pipe_format == "pose_vel_6dof") {
    for (const auto& pk : pose_stream_.push(in.bytes)) {
      odoms.push_back(odometry_from_pose_vel_6dof(pk, stamp_offset_));
    }
  } else {
    for (const auto& v : vio_stream_.push(in.bytes))
      odoms.push_back(odometry_from_vio(v, vio_conv_));
  }
  report_stream_errors(
      c_.odometry_pipe_format == "pose_vel_6dof" ? pose_stream_.stats() : vio_stream_.stats(), in,
      odom_rejects_);
  for (auto& od : odoms) {
    ++in.packets;
    if (!od.ok()) {
      safety_.on_odometry_bad(now, od.error().message);
      odom_rejects_.reject("invalid", od.error().message);
      continue;
    }
    safety_.on_odometry_ok(now);
    odom_w_.write(transport::borrow_msg(od.value()));
    ++odometry_msgs_;
  }
}

void BridgeNode::poll_mpa(Time& now) {
  std::vector<pollfd> fds;
  for (auto& in : inputs_) {
    if (in.client->poll_connect(now) && !in.was_connected) {
      log_->info("connected to '{}' as {}", in.client->options().pipe, in.client->channel_name());
    }
    if (in.client->connected()) fds.push_back({in.client->fd(), POLLIN, 0});
  }
  fds.push_back({server_->request_fd(), POLLIN, 0});
  fds.push_back({server_->control_fd(), POLLIN, 0});
  ::poll(fds.data(), fds.size(), 5);
  now = wall_.now();

  for (auto& in : inputs_) {
    in.bytes.clear();
    in.client->read_available(in.bytes, now);
    if (in.was_connected && !in.client->connected()) {
      log_->warn("lost '{}': {}; reconnecting every 0.5 s", in.client->options().pipe,
                 in.client->stats().last_error);
      // A new connection is a new byte stream.
      in.stream_errors_seen = 0;
      if (in.role == "depth") {
        cloud_stream_ = make_point_cloud_stream();
        tof2_stream_ = make_tof2_stream();
      } else if (in.role == "colour") {
        color_stream_ = make_camera_stream();
      } else {
        pose_stream_ = make_pose_vel_6dof_stream();
        vio_stream_ = make_vio_stream();
      }
    }
    in.was_connected = in.client->connected();
    if (in.bytes.empty()) continue;
    if (in.role == "depth") {
      on_depth_bytes(in);
    } else if (in.role == "colour") {
      on_colour_bytes(in);
    } else {
      on_odometry_bytes(in, now);
    }
  }
}

// ---- DDS inputs: the mission box (geofence), planner liveness, trajectories ----

void BridgeNode::on_command(const sage_msgs_msg_dds__MissionCommand_& m) {
  auto c = transport::from_msg(m);
  if (!c.ok()) {
    cmd_rejects_.reject(c.rejection.reason, c.rejection.detail);
    return;
  }
  if (c.value->command != mission::Command::kStart) return;
  std::vector<Eigen::AlignedBox3d> zones;
  for (const auto& b : c.value->keep_out) zones.emplace_back(b.min_m, b.max_m);
  if (!zones.empty() || safety_.keep_out_zones() > 0) {
    log_->info("keep-out: {} zones from mission '{}'", zones.size(), c.value->mission_id);
  }
  safety_.set_keep_out(std::move(zones));
  if (!c.value->box) return;
  const Eigen::Vector3d lo = c.value->box->min_m, hi = c.value->box->max_m;
  safety_.set_geofence(lo, hi);
  log_->info("geofence: task box [{:.2f}, {:.2f}, {:.2f}] - [{:.2f}, {:.2f}, {:.2f}] m + {} m",
             lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z(), c_.geofence_margin_m);
}

void BridgeNode::on_status(const sage_msgs_msg_dds__MissionStatus_&, Time now) {
  safety_.on_planner_message(now);
}

void BridgeNode::on_trajectory(const sage_msgs_msg_dds__PolyTrajectory_& m, Time now) {
  safety_.on_planner_message(now);
  auto traj = transport::from_msg(m);
  if (!traj.ok()) {
    traj_rejects_.reject(traj.rejection.reason, traj.rejection.detail);
    return;
  }
  if (safety_.holding()) {
    traj_rejects_.reject("holding", safety_.status());
    return;
  }
  if (auto s = safety_.check_geofence(*traj.value); !s.ok()) {
    log_->error("{}: STOP", s.error().message);
    send_command(TrajCommand::kStop, "geofence STOP");
    return;
  }
  ++trajectories_;
  if (setpoint_mode_) {
    setpoint_traj_ = *traj.value;
    return;
  }
  auto packet = forwarder_.forward(*traj.value, now);
  if (!packet.ok()) {
    traj_rejects_.reject("not forwarded", packet.error().message);
    return;
  }
  auto bytes = encode_trajectory(packet.value());
  if (!bytes.ok()) {
    traj_rejects_.reject("encoding", bytes.error().message);
    return;
  }
  send(bytes.value(), "trajectory");
  log_->debug("trajectory {} forwarded as {}: {} segments, runs {:.2f} s more", m.trajectory_id,
              packet->command == TrajCommand::kInsert ? "INSERT" : "LOAD_AND_START",
              packet->segments.size(), (traj.value->end_time() - now).seconds());
}

// ---- timers ----

void BridgeNode::setpoint_timer(Time now) {
  if (!setpoint_mode_ || !setpoint_traj_ || now < next_setpoint_) return;
  next_setpoint_ = now + Duration::from_seconds(1.0 / c_.setpoint_rate_hz);
  const SetpointPosition out = setpoint_from_enu(setpoint_traj_->sample(now));
  send(encode_setpoint_position(out), "setpoint");
  if (now > setpoint_traj_->end_time() + Duration::from_seconds(1.0)) setpoint_traj_.reset();
}

void BridgeNode::safety_timer(Time now) {
  const bool flying = setpoint_mode_ ? setpoint_traj_.has_value() : forwarder_.active(now);
  const SafetyEvent ev = safety_.tick(now, flying);
  if (ev.action == SafetyAction::kHold) {
    log_->error("HOLD: {}", ev.reason);
    if (flying) send_command(TrajCommand::kPause, "HOLD");
  } else if (ev.action == SafetyAction::kStop) {
    log_->error("STOP: {}", ev.reason);
    send_command(TrajCommand::kStop, "STOP");
  }
  if (safety_.status() != last_safety_) {
    if (safety_.status() == "ok") log_->info("safety: ok ({})", last_safety_ + " cleared");
    last_safety_ = safety_.status();
    next_health_ = now;  // report the change at once
  }
}

void BridgeNode::health_timer(Time now) {
  if (now < next_health_) return;
  next_health_ = now + Duration::from_seconds(kHealthPeriodS);
  std::string msg = "safety " + safety_.status();
  bool all_connected = true;
  for (auto& in : inputs_) {
    const double rate =
        static_cast<double>(in.packets - in.packets_at_last_health) / kHealthPeriodS;
    in.packets_at_last_health = in.packets;
    msg += "; " + in.client->options().pipe + (in.client->connected() ? " " : " DISCONNECTED ") +
           std::to_string(static_cast<int>(rate + 0.5)) + " Hz";
    all_connected = all_connected && in.client->connected();
  }
  msg += "; vehicle clients " + std::to_string(server_->client_count()) + "; trajectories " +
         std::to_string(trajectories_) + " (" + std::to_string(forwarder_.stats().acks) + " ACK, " +
         std::to_string(forwarder_.stats().nacks) + " NACK)";
  const std::string state = forwarder_.estopped() || !safety_.status().starts_with("ok") ? "error"
                            : all_connected                                              ? "ok"
                                            : "degraded";
  auto h = transport::zeroed<sage_msgs_msg_dds__ComponentHealth_>();
  h.header.stamp = transport::to_msg(now);
  const std::string component = "voxl_bridge", backend = "mpa", model;
  h.component = borrow(component);
  h.backend = borrow(backend);
  h.model_id = borrow(model);
  h.state = borrow(state);
  h.rate_hz = static_cast<float>(depth_frames_) /
              static_cast<float>(std::max(1e-3, (now - started_).seconds()));
  h.processed = depth_frames_ + odometry_msgs_;
  h.dropped = depth_rejects_.total() + color_rejects_.total() + odom_rejects_.total() +
              traj_rejects_.total();
  h.message = borrow(msg);
  health_w_.write(h);
  log_->debug("{}", msg);
}

bool BridgeNode::spin_once() {
  Time now = wall_.now();
  if (o_.run_for_s > 0 && (now - started_).seconds() >= o_.run_for_s) return false;
  poll_mpa(now);  // waits up to 5 ms for MPA data; `now` is after the wait
  on_vehicle();
  command_r_.take([&](const auto& m, const dds_sample_info_t&) { on_command(m); });
  status_r_.take([&](const auto& m, const dds_sample_info_t&) { on_status(m, now); });
  traj_r_.take([&](const auto& m, const dds_sample_info_t&) { on_trajectory(m, now); });
  setpoint_timer(now);
  safety_timer(now);
  health_timer(now);
  return true;
}

void BridgeNode::log_summaries() {
  log_->info("stopping: {} depth frames, {} colour frames, {} odometry, {} trajectories",
             depth_frames_, color_frames_, odometry_msgs_, trajectories_);
  depth_rejects_.log_summary();
  color_rejects_.log_summary();
  odom_rejects_.log_summary();
  traj_rejects_.log_summary();
  cmd_rejects_.log_summary();
}

int run_bridge_node(const BridgeNodeOptions& o, const transport::DomainOptions& dds) {
  auto log = common::logger(kNode);
  common::install_stop_handlers();  // idempotent (node_main installs them too)
  transport::Participant p(dds);
  auto node = BridgeNode::create(o, p);
  if (!node.ok()) {
    log->critical("{}", node.error().message);
    return 2;
  }
  while (!common::stop_requested() && (*node)->spin_once()) {
  }
  (*node)->log_summaries();
  return 0;
}

}  // namespace sage::voxl
