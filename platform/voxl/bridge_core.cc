#include "platform/voxl/bridge_core.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "components/common/config.h"
#include "components/trajectory/keep_out.h"

namespace sage::voxl {
namespace {

using common::Error;
using common::Result;
using common::Status;

constexpr double kDeg = std::numbers::pi / 180.0;

}  // namespace

void declare_config(BridgeConfig& c, common::ConfigDeclarer& d) {
  d.name("BridgeConfig");
  d.field("depth_pipe", c.depth_pipe).non_empty();
  d.field("depth_pipe_format", c.depth_pipe_format).one_of({"point_cloud", "tof2"});
  d.field("color_pipe", c.color_pipe);
  d.field("odometry_pipe", c.odometry_pipe).non_empty();
  d.field("odometry_pipe_format", c.odometry_pipe_format).one_of({"pose_vel_6dof", "vio"});
  d.field("plan_pipe", c.plan_pipe).non_empty();
  d.field("client_name", c.client_name).non_empty();
  d.field("extrinsics_file", c.extrinsics_file).non_empty();
  d.field("body_frame", c.body_frame).non_empty();
  d.field("tof_frame", c.tof_frame).non_empty();
  d.field("color_frame", c.color_frame).non_empty();
  d.field("imu_frame", c.imu_frame).non_empty();
  d.field("depth_width_px", c.depth_width_px, "px").in_range(8, 4096);
  d.field("depth_height_px", c.depth_height_px, "px").in_range(8, 4096);
  d.field("depth_hfov_deg", c.depth_hfov_deg, "deg").in_range(10.0, 170.0);
  d.field("depth_min_m", c.depth_min_m, "m").at_least(0.0);
  d.field("depth_max_m", c.depth_max_m, "m").greater_than(0.0);
  d.field("color_every_n_frames", c.color_every_n_frames, "frames").in_range(1, 1000);
  d.field("color_jpeg", c.color_jpeg);
  d.field("color_jpeg_quality", c.color_jpeg_quality, "%").in_range(1, 100);
  d.field("color_fx_px", c.color_fx_px, "px").at_least(0.0);
  d.field("color_fy_px", c.color_fy_px, "px").at_least(0.0);
  d.field("color_cx_px", c.color_cx_px, "px").at_least(0.0);
  d.field("color_cy_px", c.color_cy_px, "px").at_least(0.0);
  d.field("color_hfov_deg", c.color_hfov_deg, "deg").in_range(10.0, 170.0);
  d.field("odometry_timeout_s", c.odometry_timeout_s, "s").greater_than(0.0);
  d.field("planner_timeout_s", c.planner_timeout_s, "s").greater_than(0.0);
  d.field("geofence_margin_m", c.geofence_margin_m, "m").at_least(0.0);
  d.field("geofence_sample_s", c.geofence_sample_s, "s").in_range(0.001, 1.0);
  d.field("command_mode", c.command_mode).one_of({"trajectory", "setpoint"});
  d.field("setpoint_rate_hz", c.setpoint_rate_hz, "Hz").in_range(2.0, 500.0);
  d.field("setpoint_pipe", c.setpoint_pipe).non_empty();
  d.check(c.depth_min_m < c.depth_max_m, "depth_min_m must be < depth_max_m");
  const bool any_k =
      c.color_fx_px > 0 || c.color_fy_px > 0 || c.color_cx_px > 0 || c.color_cy_px > 0;
  const bool all_k =
      c.color_fx_px > 0 && c.color_fy_px > 0 && c.color_cx_px > 0 && c.color_cy_px > 0;
  d.check(!any_k || all_k,
          "color_fx_px, color_fy_px, color_cx_px, color_cy_px: set all four or none");
}

// ---------------------------------------------------------------- depth

Result<DepthProjector> DepthProjector::create(const BridgeConfig& config,
                                              const Eigen::Isometry3d& T_body_tof) {
  auto K = common::PinholeIntrinsics::from_horizontal_fov(
      config.depth_width_px, config.depth_height_px, config.depth_hfov_deg * kDeg);
  if (!K.ok()) return Error{"depth camera: " + K.error().message};
  const Eigen::Vector3d z = T_body_tof.linear().col(2);  // optical axis in body FLU
  if (!T_body_tof.matrix().allFinite()) return Error{"depth camera: non-finite ToF extrinsics"};
  const double side_deg = std::atan2(z.y(), z.x()) / kDeg;
  if (z.x() <= 0.0 || std::abs(side_deg) > 10.0) {
    return Error{"depth camera: the ToF optical axis points " + std::to_string(side_deg) +
                 " deg to the side of body x (axis in body FLU: " + std::to_string(z.x()) + ", " +
                 std::to_string(z.y()) + ", " + std::to_string(z.z()) +
                 "); the explorer's mount model is a forward-looking camera (check " +
                 config.tof_frame + " in the extrinsics)"};
  }
  DepthProjector p;
  p.K_ = K.value();
  p.min_m_ = config.depth_min_m;
  p.max_m_ = config.depth_max_m;
  p.mount_position_m_ = T_body_tof.translation();
  const double pitch = std::atan2(-z.z(), std::hypot(z.x(), z.y()));
  p.pitch_down_deg_ = pitch / kDeg;
  p.T_body_virtual_ = common::T_body_optical(p.mount_position_m_, pitch);
  p.T_virtual_tof_ = p.T_body_virtual_.inverse() * T_body_tof;
  return p;
}

common::Image DepthProjector::project(const std::vector<Eigen::Vector3f>& points,
                                      common::Time stamp) const {
  common::Image img =
      common::Image::create(static_cast<uint32_t>(K_.width), static_cast<uint32_t>(K_.height),
                            common::Encoding::kDepth32FC1, stamp, "depth_optical");
  std::vector<float> depth(img.pixel_count(), 0.0f);
  for (const Eigen::Vector3f& pf : points) {
    if (!pf.allFinite()) {
      ++skipped_;
      continue;
    }
    const Eigen::Vector3d q = T_virtual_tof_ * pf.cast<double>();
    if (!(q.z() >= min_m_ && q.z() <= max_m_)) {
      ++skipped_;
      continue;
    }
    const auto uv = K_.project(q);
    if (!uv) {
      ++skipped_;
      continue;
    }
    const int u = std::clamp(static_cast<int>(std::lround(uv->x())), 0, K_.width - 1);
    const int v = std::clamp(static_cast<int>(std::lround(uv->y())), 0, K_.height - 1);
    float& d =
        depth[static_cast<size_t>(v) * static_cast<size_t>(K_.width) + static_cast<size_t>(u)];
    const auto z = static_cast<float>(q.z());
    if (d == 0.0f || z < d) d = z;
  }
  for (uint32_t y = 0; y < img.height; ++y) {
    std::memcpy(img.row_bytes(y).data(), depth.data() + static_cast<size_t>(y) * img.width,
                img.width * sizeof(float));
  }
  return img;
}

// ---------------------------------------------------------------- colour

Result<common::Image> color_to_rgb(const CameraFrame& f, common::Time stamp) {
  const int w = f.meta.width, h = f.meta.height;
  const int bpp = bytes_per_pixel_row(f.meta.format);
  const size_t pitch = f.meta.stride != 0 ? static_cast<size_t>(f.meta.stride)
                                          : static_cast<size_t>(w) * static_cast<size_t>(bpp);
  auto* data = const_cast<uint8_t*>(f.data.data());  // OpenCV headers are read-only here
  cv::Mat rgb;
  switch (f.meta.format) {
    case ImageFormat::kNv12:
    case ImageFormat::kNv21: {
      if (f.data.size() < pitch * static_cast<size_t>(h) * 3 / 2) {
        return Error{"colour: NV12/NV21 frame too short"};
      }
      cv::Mat yuv(h * 3 / 2, w, CV_8UC1, data, pitch);
      cv::cvtColor(
          yuv, rgb,
          f.meta.format == ImageFormat::kNv12 ? cv::COLOR_YUV2RGB_NV12 : cv::COLOR_YUV2RGB_NV21);
      break;
    }
    case ImageFormat::kRgb: {
      if (f.data.size() < pitch * static_cast<size_t>(h))
        return Error{"colour: RGB frame too short"};
      rgb = cv::Mat(h, w, CV_8UC3, data, pitch);
      break;
    }
    case ImageFormat::kRaw8: {
      if (f.data.size() < pitch * static_cast<size_t>(h))
        return Error{"colour: RAW8 frame too short"};
      cv::Mat mono(h, w, CV_8UC1, data, pitch);
      cv::cvtColor(mono, rgb, cv::COLOR_GRAY2RGB);
      break;
    }
    default:
      return Error{"colour: format " + std::to_string(static_cast<int>(f.meta.format)) +
                   " is not a colour format the bridge converts (NV12, NV21, RGB, RAW8)"};
  }
  common::Image out = common::Image::create(static_cast<uint32_t>(w), static_cast<uint32_t>(h),
                                            common::Encoding::kRgb8, stamp, "color_optical");
  for (int y = 0; y < h; ++y) {
    std::memcpy(out.row_bytes(static_cast<uint32_t>(y)).data(), rgb.ptr(y),
                static_cast<size_t>(w) * 3);
  }
  return out;
}

Result<common::PinholeIntrinsics> color_intrinsics(const BridgeConfig& c, int width, int height) {
  if (c.color_fx_px > 0.0) {
    common::PinholeIntrinsics K{width,         height,        c.color_fx_px,
                                c.color_fy_px, c.color_cx_px, c.color_cy_px};
    if (auto s = K.validate(); !s.ok()) return Error{"colour intrinsics: " + s.error().message};
    return K;
  }
  return common::PinholeIntrinsics::from_horizontal_fov(width, height, c.color_hfov_deg * kDeg);
}

// ---------------------------------------------------------------- trajectories

std::vector<double> shift_polynomial(const std::vector<double>& c, double s) {
  const size_t n = c.size();
  std::vector<double> q(n, 0.0);
  // q_k = sum_{i >= k} c_i * C(i, k) * s^(i - k)
  for (size_t k = 0; k < n; ++k) {
    double binom = 1.0;  // C(k, k)
    double power = 1.0;  // s^0
    for (size_t i = k; i < n; ++i) {
      q[k] += c[i] * binom * power;
      binom = binom * static_cast<double>(i + 1) / static_cast<double>(i + 1 - k);
      power *= s;
    }
  }
  return q;
}

namespace {

std::array<double, 12> padded(const std::vector<double>& c, double scale, double add0) {
  std::array<double, 12> out{};
  for (size_t i = 0; i < c.size() && i < out.size(); ++i) out[i] = scale * c[i];
  out[0] += add0;
  return out;
}

// `traj` without its first `cut_s` seconds (whole segments dropped, the next one shifted).
Result<trajectory::PolyTrajectory> cut_front(const trajectory::PolyTrajectory& traj, double cut_s) {
  if (cut_s <= 0.0) return traj;
  trajectory::PolyTrajectory out;
  out.id = traj.id;
  out.t0 = traj.t0 + common::Duration::from_seconds(cut_s);
  double t = 0.0;
  for (const auto& seg : traj.segments) {
    const double end = t + seg.duration_s;
    if (end <= cut_s + 1e-9) {
      t = end;
      continue;
    }
    if (t < cut_s) {
      const double s = cut_s - t;
      trajectory::PolySegment shifted;
      shifted.duration_s = seg.duration_s - s;
      shifted.cx = shift_polynomial(seg.cx, s);
      shifted.cy = shift_polynomial(seg.cy, s);
      shifted.cz = shift_polynomial(seg.cz, s);
      shifted.cyaw = shift_polynomial(seg.cyaw, s);
      out.segments.push_back(std::move(shifted));
    } else {
      out.segments.push_back(seg);
    }
    t = end;
  }
  if (out.segments.empty()) {
    return Error{"trajectory " + std::to_string(traj.id) + " ended " +
                 std::to_string(cut_s - traj.duration_s()) + " s before it could be sent"};
  }
  return out;
}

}  // namespace

Result<Trajectory> to_voxl_trajectory(const trajectory::PolyTrajectory& traj, TrajCommand command,
                                      int32_t first_id) {
  if (auto s = traj.validate(); !s.ok()) return Error{"trajectory: " + s.error().message};
  Trajectory out;
  out.command = command;
  int32_t id = first_id;
  for (const auto& seg : traj.segments) {
    PolySegment p;
    p.id = id++;
    p.duration_s = seg.duration_s;
    const size_t n = std::max({seg.cx.size(), seg.cy.size(), seg.cz.size(), seg.cyaw.size()});
    p.n_coef = static_cast<int32_t>(n);
    p.cx = padded(seg.cy, 1.0, 0.0);   // x_ned = y_enu
    p.cy = padded(seg.cx, 1.0, 0.0);   // y_ned = x_enu
    p.cz = padded(seg.cz, -1.0, 0.0);  // z_ned = -z_enu
    p.cyaw = padded(seg.cyaw.empty() ? std::vector<double>{0.0} : seg.cyaw, -1.0,
                    std::numbers::pi / 2);  // yaw_ned = pi/2 - yaw_enu
    out.segments.push_back(p);
  }
  return out;
}

Result<trajectory::PolyTrajectory> from_voxl_trajectory(const Trajectory& traj, common::Time t0) {
  trajectory::PolyTrajectory out;
  out.t0 = t0;
  for (const auto& p : traj.segments) {
    if (p.n_coef < 1 || p.n_coef > 12) {
      return Error{"trajectory_t: segment " + std::to_string(p.id) + " has n_coef " +
                   std::to_string(p.n_coef)};
    }
    const auto n = static_cast<size_t>(p.n_coef);
    trajectory::PolySegment s;
    s.duration_s = p.duration_s;
    for (size_t i = 0; i < n; ++i) {
      s.cx.push_back(p.cy[i]);
      s.cy.push_back(p.cx[i]);
      s.cz.push_back(-p.cz[i]);
      s.cyaw.push_back(-p.cyaw[i]);
    }
    s.cyaw[0] += std::numbers::pi / 2;
    out.segments.push_back(std::move(s));
  }
  if (auto s = out.validate(); !s.ok()) return Error{"trajectory_t: " + s.error().message};
  return out;
}

SetpointPosition setpoint_from_enu(const trajectory::Setpoint& sp) {
  SetpointPosition out;
  out.coordinate_frame = 1;  // MAV_FRAME_LOCAL_NED
  out.type_mask = 0;
  const Eigen::Vector3d pos = common::ned_from_enu(sp.position);
  const Eigen::Vector3d vel = common::ned_from_enu(sp.velocity);
  const Eigen::Vector3d acc = common::ned_from_enu(sp.acceleration);
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<size_t>(i);
    out.position[k] = static_cast<float>(pos[i]);
    out.velocity[k] = static_cast<float>(vel[i]);
    out.acceleration[k] = static_cast<float>(acc[i]);
  }
  out.yaw =
      static_cast<float>(std::remainder(std::numbers::pi / 2 - sp.yaw_rad, 2 * std::numbers::pi));
  out.yaw_rate = static_cast<float>(-sp.yaw_rate_rad_s);  // about down instead of up
  return out;
}

Result<Trajectory> TrajectoryForwarder::forward(const trajectory::PolyTrajectory& traj,
                                                common::Time now) {
  if (estopped_) {
    stats_.refused++;
    return Error{"voxl-vision-hub reported ESTOP: trajectories are refused until reset"};
  }
  if (auto s = traj.validate(); !s.ok()) {
    stats_.refused++;
    return Error{"trajectory " + std::to_string(traj.id) + ": " + s.error().message};
  }
  const double late_s = (now - traj.t0).seconds();
  auto cut = cut_front(traj, late_s);
  if (!cut.ok()) {
    stats_.refused++;
    return cut.error();
  }
  if (late_s > 0.0) stats_.cut_late++;
  const common::Time start = std::max(now, traj.t0);
  // INSERT needs a split point inside the running trajectory; a trajectory that starts
  // after the running one has ended is loaded afresh.
  std::optional<std::pair<int32_t, double>> split;
  if (active(now)) {
    double tau = (start - running_->start).seconds();
    for (const auto& [id, duration] : running_->segments) {
      if (tau < duration) {
        split = std::make_pair(id, std::max(0.0, tau));
        break;
      }
      tau -= duration;
    }
  }
  const bool insert = split.has_value();
  auto packet = to_voxl_trajectory(
      cut.value(), insert ? TrajCommand::kInsert : TrajCommand::kLoadAndStart, next_id_);
  if (!packet.ok()) {
    stats_.refused++;
    return packet.error();
  }
  if (insert) {
    packet.value().segment_split_id = split->first;
    packet.value().segment_split_time_s = split->second;
    stats_.inserts++;
  } else {
    stats_.loads++;
  }
  Running r;
  r.start = insert ? start : now;
  for (const auto& seg : packet.value().segments) r.segments.emplace_back(seg.id, seg.duration_s);
  running_ = std::move(r);
  next_id_ += static_cast<int32_t>(packet.value().segments.size());
  stats_.sent++;
  return packet;
}

Trajectory TrajectoryForwarder::command(TrajCommand c) {
  Trajectory t;
  t.command = c;
  if (c == TrajCommand::kStop || c == TrajCommand::kEstop || c == TrajCommand::kPause) {
    running_.reset();
  }
  if (c == TrajCommand::kEstopReset) estopped_ = false;
  return t;
}

void TrajectoryForwarder::on_feedback(const TrajProtocol& msg) {
  const char* names[] = {"ACK", "NACK", "EVALUATED", "ESTOP"};
  const auto type = static_cast<uint32_t>(msg.type);
  stats_.last_feedback = std::string(type < 4 ? names[type] : "?") + " segment " +
                         std::to_string(msg.segment_id) + " t " + std::to_string(msg.segment_t_s);
  switch (msg.type) {
    case TrajProtocolType::kAck:
      stats_.acks++;
      break;
    case TrajProtocolType::kNack:
      stats_.nacks++;
      // The trajectory holding that segment was not loaded: the next one starts afresh.
      if (running_ && std::any_of(running_->segments.begin(), running_->segments.end(),
                                  [&](const auto& s) { return s.first == msg.segment_id; })) {
        running_.reset();
      }
      break;
    case TrajProtocolType::kEvaluated:
      stats_.evaluated++;
      break;
    case TrajProtocolType::kEstop:
      stats_.estops++;
      estopped_ = true;
      running_.reset();
      break;
  }
}

bool TrajectoryForwarder::active(common::Time now) const {
  if (!running_) return false;
  double total = 0.0;
  for (const auto& s : running_->segments) total += s.second;
  return now < running_->start + common::Duration::from_seconds(total);
}

// ---------------------------------------------------------------- safety

const char* to_string(SafetyAction a) {
  switch (a) {
    case SafetyAction::kNone:
      return "none";
    case SafetyAction::kHold:
      return "HOLD";
    case SafetyAction::kStop:
      return "STOP";
  }
  return "?";
}

void SafetyMonitor::on_odometry_bad(common::Time, const std::string& why) {
  odometry_error_ = why;
  last_odometry_ok_.reset();
}

void SafetyMonitor::set_geofence(const Eigen::Vector3d& box_min_m,
                                 const Eigen::Vector3d& box_max_m) {
  const Eigen::Vector3d m = Eigen::Vector3d::Constant(config_.geofence_margin_m);
  fence_ = std::make_pair(box_min_m - m, box_max_m + m);
}

Status SafetyMonitor::check_geofence(const trajectory::PolyTrajectory& traj) const {
  if (auto e = trajectory::first_keep_out_entry(traj, keep_out_, config_.geofence_sample_s)) {
    return Error{"keep-out: trajectory " + std::to_string(traj.id) + " " + e->describe()};
  }
  if (!fence_) return common::ok_status();
  const double T = traj.duration_s();
  const int n = std::max(1, static_cast<int>(std::ceil(T / config_.geofence_sample_s)));
  for (int i = 0; i <= n; ++i) {
    const double t = std::min(T, i * config_.geofence_sample_s);
    const Eigen::Vector3d p = traj.sample_at(t).position;
    if (!p.allFinite() || (p.array() < fence_->first.array()).any() ||
        (p.array() > fence_->second.array()).any()) {
      return Error{"geofence: trajectory " + std::to_string(traj.id) + " leaves the task box + " +
                   std::to_string(config_.geofence_margin_m) + " m at t = " + std::to_string(t) +
                   " s, position (" + std::to_string(p.x()) + ", " + std::to_string(p.y()) + ", " +
                   std::to_string(p.z()) + ") m"};
    }
  }
  return common::ok_status();
}

SafetyEvent SafetyMonitor::tick(common::Time now, bool flying) {
  std::string odom_problem;
  if (!odometry_error_.empty() && !last_odometry_ok_) {
    odom_problem = "odometry not OK: " + odometry_error_;
  } else if (!last_odometry_ok_) {
    odom_problem = "no odometry yet";
  } else if ((now - *last_odometry_ok_).seconds() > config_.odometry_timeout_s) {
    odom_problem = "odometry stale: last OK sample " +
                   std::to_string((now - *last_odometry_ok_).seconds()) + " s ago (limit " +
                   std::to_string(config_.odometry_timeout_s) + " s)";
  }
  SafetyEvent ev;
  if (!odom_problem.empty()) {
    if (!holding_) {
      holding_ = true;
      ev = {SafetyAction::kHold, odom_problem};
    }
    status_ = "HOLD: " + odom_problem;
  } else if (holding_) {
    holding_ = false;
    status_ = "ok";
    odometry_error_.clear();
  }

  const bool silent =
      flying && (!last_planner_ || (now - *last_planner_).seconds() > config_.planner_timeout_s);
  if (silent && !planner_lost_) {
    planner_lost_ = true;
    const std::string why =
        last_planner_ ? "planner silent for " + std::to_string((now - *last_planner_).seconds()) +
                            " s (limit " + std::to_string(config_.planner_timeout_s) + " s)"
                      : "flying with no planner message";
    status_ = "STOP: " + why;
    if (ev.action == SafetyAction::kNone) ev = {SafetyAction::kStop, why};
  } else if (!silent && planner_lost_ && last_planner_ &&
             (now - *last_planner_).seconds() <= config_.planner_timeout_s) {
    planner_lost_ = false;
    if (!holding_) status_ = "ok";
  }
  return ev;
}

}  // namespace sage::voxl
