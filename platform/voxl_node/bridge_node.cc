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

// One input pipe: its client, its framing and a rate counter.
struct Input {
  std::string role;  // "depth", "colour", "odometry"
  std::unique_ptr<PipeClient> client;
  std::vector<uint8_t> bytes;
  uint64_t packets = 0, packets_at_last_health = 0;
  uint64_t stream_errors_seen = 0;  // decode errors + resyncs already reported
  bool was_connected = false;
};

// Logs (rate-limited by RejectCounter) the framing errors a stream found since last time.
void report_stream_errors(const PacketStreamStats& st, Input& in, common::RejectCounter& rejects) {
  const uint64_t errors = st.decode_errors + st.resyncs;
  if (errors > in.stream_errors_seen) {
    rejects.reject("bad packet", st.last_error);
    in.stream_errors_seen = errors;
  }
}

}  // namespace

int run_bridge_node(const BridgeNodeOptions& o, const transport::DomainOptions& dds) {
  auto log = common::logger(kNode);
  common::install_stop_handlers();  // idempotent (node_main installs them too)
  const BridgeConfig& c = o.config;
  log->info("configuration:\n{}", common::describe_config(c));
  log->info("MPA root {}", o.mpa_root);

  // Extrinsics: the ToF and colour cameras (VOXL camera frame = optical) and the IMU.
  auto ext = Extrinsics::load(c.extrinsics_file);
  if (!ext.ok()) {
    log->critical("extrinsics: {}", ext.error().message);
    return 2;
  }
  auto T_frd_tof = ext->lookup(c.body_frame, c.tof_frame);
  if (!T_frd_tof.ok()) {
    log->critical("extrinsics: {}", T_frd_tof.error().message);
    return 2;
  }
  auto projector = DepthProjector::create(c, T_flu_optical_from_T_frd_camera(T_frd_tof.value()));
  if (!projector.ok()) {
    log->critical("{}", projector.error().message);
    return 2;
  }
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
    const Eigen::Vector3d p = T.translation();
    log->info(
        "colour: camera '{}' at body FLU ({:.3f}, {:.3f}, {:.3f}) m, pitched down {:.2f} deg; "
        "the explorer must use color_camera_same_as_depth: false, "
        "color_camera_position_body_m: [{:.3f}, {:.3f}, {:.3f}] and "
        "color_camera_pitch_down_deg: {:.2f}",
        c.color_frame, p.x(), p.y(), p.z(), pitch_deg, p.x(), p.y(), p.z(), pitch_deg);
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
    if (!T_body_imu.ok()) {
      log->critical("extrinsics: {}", T_body_imu.error().message);
      return 2;
    }
    vio_conv.T_body_imu = T_body_imu.value();
  }

  // Pipes: a present pipe of the wrong type is a configuration error; a missing one is
  // waited for (the MPA services may start after the bridge).
  std::vector<Input> inputs;
  auto add_input = [&](const std::string& role, const std::string& pipe,
                       const std::string& format) -> bool {
    if (pipe.empty()) return true;
    auto info = read_pipe_info(o.mpa_root, pipe);
    if (info.ok()) {
      const std::string type = (*info)["type"].get<std::string>();
      if (type != expected_type(format)) {
        log->critical("pipe '{}' ({}) has type '{}', expected '{}' for {} (config {}_pipe_format)",
                      pipe, role, type, expected_type(format), role, role);
        return false;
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
    return true;
  };
  if (!add_input("depth", c.depth_pipe, c.depth_pipe_format) ||
      !add_input("colour", c.color_pipe, "camera") ||
      !add_input("odometry", c.odometry_pipe, c.odometry_pipe_format)) {
    return 2;
  }
  auto cloud_stream = make_point_cloud_stream();
  auto tof2_stream = make_tof2_stream();
  auto color_stream = make_camera_stream();
  auto pose_stream = make_pose_vel_6dof_stream();
  auto vio_stream = make_vio_stream();
  auto feedback_stream = make_traj_protocol_stream();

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
  if (!server.ok()) {
    log->critical("{}", server.error().message);
    return 2;
  }
  log->info("serving '{}' ({}) for voxl-vision-hub", so.name, so.type);

  transport::Participant p(dds);
  namespace t = transport::topics;
  transport::Writer<sensor_msgs_msg_dds__Image_> depth_w(p, t::kDepth);
  transport::Writer<sensor_msgs_msg_dds__CameraInfo_> depth_info_w(p, t::kDepthInfo);
  std::optional<transport::Writer<sensor_msgs_msg_dds__Image_>> color_w;
  std::optional<transport::Writer<sensor_msgs_msg_dds__CompressedImage_>> jpeg_w;
  if (c.color_jpeg) {
    jpeg_w.emplace(p, t::kColorCompressed);
  } else {
    color_w.emplace(p, t::kColor);
  }
  transport::Writer<sensor_msgs_msg_dds__CameraInfo_> color_info_w(p, t::kColorInfo);
  transport::Writer<nav_msgs_msg_dds__Odometry_> odom_w(p, t::kOdometry);
  transport::Writer<sage_msgs_msg_dds__ComponentHealth_> health_w(p, t::kVoxlHealth);
  transport::Reader<sage_msgs_msg_dds__PolyTrajectory_> traj_r(p, t::kTrajectory);
  transport::Reader<sage_msgs_msg_dds__MissionCommand_> command_r(p, t::kMissionCommand);
  transport::Reader<sage_msgs_msg_dds__MissionStatus_> status_r(p, t::kMissionStatus);
  depth_info_w.write(transport::camera_info_msg(projector->intrinsics(), kDepthFrame, kPlumbBob));

  common::RejectCounter depth_rejects(log, "depth");
  common::RejectCounter color_rejects(log, "colour");
  common::RejectCounter odom_rejects(log, "odometry");
  common::RejectCounter traj_rejects(log, "trajectory");
  common::WallClock wall;
  // VOXL stamps are CLOCK_MONOTONIC (steady_clock on Linux); SAGE's are wall time.
  const Duration stamp_offset = wall.now() - common::WallClock::steady_now();
  vio_conv.stamp_offset = stamp_offset;
  log->info("VOXL monotonic -> wall clock offset {:.6f} s", stamp_offset.seconds());

  TrajectoryForwarder forwarder;
  SafetyMonitor safety(c);
  std::optional<common::PinholeIntrinsics> color_K;
  uint64_t color_frames = 0, depth_frames = 0, odometry_msgs = 0, trajectories = 0;
  std::optional<trajectory::PolyTrajectory> setpoint_traj;
  Time next_setpoint, next_health;
  std::string last_safety = "ok";
  bool warned_no_vehicle = false;
  const Time started = wall.now();
  const std::string jpeg_format(codec::format_string(codec::ImageFormat::kJpeg));

  auto send = [&](const std::vector<uint8_t>& bytes, const std::string& what) {
    const int n = server.value()->write_packet(bytes);
    if (n == 0 && !warned_no_vehicle) {
      log->warn("{}: no client on '{}' (is voxl-vision-hub in offboard_mode trajectory?)", what,
                so.name);
      warned_no_vehicle = true;
    } else if (n > 0) {
      warned_no_vehicle = false;
    }
  };
  auto send_command = [&](TrajCommand cmd, const std::string& why) {
    if (setpoint_mode) {
      setpoint_traj.reset();  // setpoints stop: vvhub holds the last one
      return;
    }
    auto bytes = encode_trajectory(forwarder.command(cmd));
    if (bytes.ok()) send(bytes.value(), why);
  };

  while (!common::stop_requested()) {
    Time now = wall.now();
    if (o.run_for_s > 0 && (now - started).seconds() >= o.run_for_s) break;

    // ---- MPA inputs
    std::vector<pollfd> fds;
    for (auto& in : inputs) {
      if (in.client->poll_connect(now) && !in.was_connected) {
        log->info("connected to '{}' as {}", in.client->options().pipe, in.client->channel_name());
      }
      if (in.client->connected()) fds.push_back({in.client->fd(), POLLIN, 0});
    }
    fds.push_back({server.value()->request_fd(), POLLIN, 0});
    fds.push_back({server.value()->control_fd(), POLLIN, 0});
    ::poll(fds.data(), fds.size(), 5);
    now = wall.now();

    for (auto& in : inputs) {
      in.bytes.clear();
      in.client->read_available(in.bytes, now);
      if (in.was_connected && !in.client->connected()) {
        log->warn("lost '{}': {}; reconnecting every 0.5 s", in.client->options().pipe,
                  in.client->stats().last_error);
        // A new connection is a new byte stream.
        in.stream_errors_seen = 0;
        if (in.role == "depth") {
          cloud_stream = make_point_cloud_stream();
          tof2_stream = make_tof2_stream();
        } else if (in.role == "colour") {
          color_stream = make_camera_stream();
        } else {
          pose_stream = make_pose_vel_6dof_stream();
          vio_stream = make_vio_stream();
        }
      }
      in.was_connected = in.client->connected();
      if (in.bytes.empty()) continue;

      if (in.role == "depth") {
        std::vector<std::vector<Eigen::Vector3f>> clouds;
        std::vector<int64_t> stamps;
        if (c.depth_pipe_format == "point_cloud") {
          for (auto& pc : cloud_stream.push(in.bytes)) {
            stamps.push_back(pc.timestamp_ns);
            clouds.push_back(std::move(pc.xyz));
          }
        } else {
          for (auto& f : tof2_stream.push(in.bytes)) {
            stamps.push_back(f.timestamp_ns);
            clouds.push_back(std::move(f.points));
          }
        }
        for (size_t i = 0; i < clouds.size(); ++i) {
          const Time stamp = Time::from_nanoseconds(stamps[i]) + stamp_offset;
          const common::Image img = projector->project(clouds[i], stamp);
          depth_w.write(transport::borrow_msg(img));
          ++depth_frames;
          ++in.packets;
        }
        const auto& st =
            c.depth_pipe_format == "point_cloud" ? cloud_stream.stats() : tof2_stream.stats();
        report_stream_errors(st, in, depth_rejects);
      } else if (in.role == "colour") {
        auto frames = color_stream.push(in.bytes);
        report_stream_errors(color_stream.stats(), in, color_rejects);
        for (auto& f : frames) {
          ++in.packets;
          if ((color_frames++ % static_cast<uint64_t>(c.color_every_n_frames)) != 0) continue;
          const Time stamp = Time::from_nanoseconds(f.meta.timestamp_ns) + stamp_offset;
          auto rgb = color_to_rgb(f, stamp);
          if (!rgb.ok()) {
            color_rejects.reject("conversion", rgb.error().message);
            continue;
          }
          if (!color_K || color_K->width != f.meta.width || color_K->height != f.meta.height) {
            auto K = color_intrinsics(c, f.meta.width, f.meta.height);
            if (!K.ok()) {
              color_rejects.reject("intrinsics", K.error().message);
              continue;
            }
            color_K = K.value();
            color_info_w.write(transport::camera_info_msg(*color_K, kColorFrame, kPlumbBob));
            log->info("colour: {}x{} px, fx {:.1f} px; every {} frame(s) sent as {}", f.meta.width,
                      f.meta.height, color_K->fx, c.color_every_n_frames,
                      c.color_jpeg ? "JPEG" : "rgb8");
          }
          rgb.value().frame_id = kColorFrame;
          if (jpeg_w) {
            auto jpg = codec::encode(rgb.value(), codec::ImageFormat::kJpeg, c.color_jpeg_quality);
            if (!jpg.ok()) {
              color_rejects.reject("jpeg", jpg.error().message);
              continue;
            }
            auto m = transport::zeroed<sensor_msgs_msg_dds__CompressedImage_>();
            m.header.stamp = transport::to_msg(stamp);
            m.header.frame_id = borrow(kColorFrame);
            m.format = borrow(jpeg_format);
            transport::borrow(m.data, jpg->data(), jpg->size());
            jpeg_w->write(m);
          } else {
            color_w->write(transport::borrow_msg(rgb.value()));
          }
        }
      } else {  // odometry
        std::vector<common::Result<common::Odometry>> odoms;
        if (c.odometry_pipe_format == "pose_vel_6dof") {
          for (const auto& pk : pose_stream.push(in.bytes)) {
            odoms.push_back(odometry_from_pose_vel_6dof(pk, stamp_offset));
          }
        } else {
          for (const auto& v : vio_stream.push(in.bytes))
            odoms.push_back(odometry_from_vio(v, vio_conv));
        }
        report_stream_errors(
            c.odometry_pipe_format == "pose_vel_6dof" ? pose_stream.stats() : vio_stream.stats(),
            in, odom_rejects);
        for (auto& od : odoms) {
          ++in.packets;
          if (!od.ok()) {
            safety.on_odometry_bad(now, od.error().message);
            odom_rejects.reject("invalid", od.error().message);
            continue;
          }
          safety.on_odometry_ok(now);
          odom_w.write(transport::borrow_msg(od.value()));
          ++odometry_msgs;
        }
      }
    }

    // ---- vehicle side: clients and feedback
    for (const auto& name : server.value()->accept_clients()) {
      log->info("'{}' client connected: {}", so.name, name);
    }
    for (const auto& chunk : server.value()->read_control()) {
      for (const auto& fb : feedback_stream.push(chunk)) {
        forwarder.on_feedback(fb);
        if (fb.type == TrajProtocolType::kNack) {
          log->warn("voxl-vision-hub NACK: {}", forwarder.stats().last_feedback);
        } else if (fb.type == TrajProtocolType::kEstop) {
          log->error("voxl-vision-hub ESTOP: trajectories refused until the bridge restarts");
        }
      }
    }

    // ---- DDS: mission box (geofence), planner liveness, trajectories
    command_r.take([&](const sage_msgs_msg_dds__MissionCommand_& m, const dds_sample_info_t&) {
      if (m.command == sage_msgs_msg_dds__MissionCommand_Constants_START) {
        const Eigen::Vector3d lo(m.task_box_min.x, m.task_box_min.y, m.task_box_min.z);
        const Eigen::Vector3d hi(m.task_box_max.x, m.task_box_max.y, m.task_box_max.z);
        if (lo.allFinite() && hi.allFinite() && (lo.array() < hi.array()).all()) {
          safety.set_geofence(lo, hi);
          log->info(
              "geofence: task box [{:.2f}, {:.2f}, {:.2f}] - [{:.2f}, {:.2f}, {:.2f}] m + {} m",
              lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z(), c.geofence_margin_m);
        }
      }
    });
    status_r.take([&](const sage_msgs_msg_dds__MissionStatus_&, const dds_sample_info_t&) {
      safety.on_planner_message(now);
    });
    traj_r.take([&](const sage_msgs_msg_dds__PolyTrajectory_& m, const dds_sample_info_t&) {
      safety.on_planner_message(now);
      auto traj = transport::from_msg(m);
      if (!traj.ok()) {
        traj_rejects.reject(traj.rejection.reason, traj.rejection.detail);
        return;
      }
      if (safety.holding()) {
        traj_rejects.reject("holding", safety.status());
        return;
      }
      if (auto s = safety.check_geofence(*traj.value); !s.ok()) {
        log->error("{}: STOP", s.error().message);
        send_command(TrajCommand::kStop, "geofence STOP");
        return;
      }
      ++trajectories;
      if (setpoint_mode) {
        setpoint_traj = *traj.value;
        return;
      }
      auto packet = forwarder.forward(*traj.value, now);
      if (!packet.ok()) {
        traj_rejects.reject("not forwarded", packet.error().message);
        return;
      }
      auto bytes = encode_trajectory(packet.value());
      if (!bytes.ok()) {
        traj_rejects.reject("encoding", bytes.error().message);
        return;
      }
      send(bytes.value(), "trajectory");
      log->debug("trajectory {} forwarded as {}: {} segments, runs {:.2f} s more", m.trajectory_id,
                 packet->command == TrajCommand::kInsert ? "INSERT" : "LOAD_AND_START",
                 packet->segments.size(), (traj.value->end_time() - now).seconds());
    });

    // ---- setpoints (command_mode setpoint)
    if (setpoint_mode && setpoint_traj && now >= next_setpoint) {
      next_setpoint = now + Duration::from_seconds(1.0 / c.setpoint_rate_hz);
      const SetpointPosition out = setpoint_from_enu(setpoint_traj->sample(now));
      send(encode_setpoint_position(out), "setpoint");
      if (now > setpoint_traj->end_time() + Duration::from_seconds(1.0)) setpoint_traj.reset();
    }

    // ---- safety
    const bool flying = setpoint_mode ? setpoint_traj.has_value() : forwarder.active(now);
    const SafetyEvent ev = safety.tick(now, flying);
    if (ev.action == SafetyAction::kHold) {
      log->error("HOLD: {}", ev.reason);
      if (flying) send_command(TrajCommand::kPause, "HOLD");
    } else if (ev.action == SafetyAction::kStop) {
      log->error("STOP: {}", ev.reason);
      send_command(TrajCommand::kStop, "STOP");
    }
    if (safety.status() != last_safety) {
      if (safety.status() == "ok") log->info("safety: ok ({})", last_safety + " cleared");
      last_safety = safety.status();
      next_health = now;  // report the change at once
    }

    // ---- health
    if (now >= next_health) {
      next_health = now + Duration::from_seconds(kHealthPeriodS);
      std::string msg = "safety " + safety.status();
      bool all_connected = true;
      for (auto& in : inputs) {
        const double rate =
            static_cast<double>(in.packets - in.packets_at_last_health) / kHealthPeriodS;
        in.packets_at_last_health = in.packets;
        msg += "; " + in.client->options().pipe +
               (in.client->connected() ? " " : " DISCONNECTED ") +
               std::to_string(static_cast<int>(rate + 0.5)) + " Hz";
        all_connected = all_connected && in.client->connected();
      }
      msg += "; vehicle clients " + std::to_string(server.value()->client_count()) +
             "; trajectories " + std::to_string(trajectories) + " (" +
             std::to_string(forwarder.stats().acks) + " ACK, " +
             std::to_string(forwarder.stats().nacks) + " NACK)";
      const std::string state = forwarder.estopped() || !safety.status().starts_with("ok") ? "error"
                                : all_connected                                            ? "ok"
                                                : "degraded";
      auto h = transport::zeroed<sage_msgs_msg_dds__ComponentHealth_>();
      h.header.stamp = transport::to_msg(now);
      const std::string component = "voxl_bridge", backend = "mpa", model;
      h.component = borrow(component);
      h.backend = borrow(backend);
      h.model_id = borrow(model);
      h.state = borrow(state);
      h.rate_hz = static_cast<float>(depth_frames) /
                  static_cast<float>(std::max(1e-3, (now - started).seconds()));
      h.processed = depth_frames + odometry_msgs;
      h.dropped = depth_rejects.total() + color_rejects.total() + odom_rejects.total() +
                  traj_rejects.total();
      h.message = borrow(msg);
      health_w.write(h);
      log->debug("{}", msg);
    }
  }
  log->info("stopping: {} depth frames, {} colour frames, {} odometry, {} trajectories",
            depth_frames, color_frames, odometry_msgs, trajectories);
  depth_rejects.log_summary();
  color_rejects.log_summary();
  odom_rejects.log_summary();
  traj_rejects.log_summary();
  return 0;
}

}  // namespace sage::voxl
