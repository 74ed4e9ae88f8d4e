// Bridge core: depth projection, colour conversion, trajectory conversion and forwarding,
// safety. Oracles: pointwise frame conversion of sampled trajectories, brute-force
// projection, OpenCV-independent YUV formula.
#include "platform/voxl/bridge_core.h"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "components/codec/image_codec.h"
#include "components/common/config.h"
#include "platform/voxl/voxl_frames.h"

namespace sage::voxl {
namespace {

using common::Duration;
using common::Time;
using trajectory::PolySegment;
using trajectory::PolyTrajectory;

constexpr double kPi = std::numbers::pi;

// World ENU -> VOXL local NED, pointwise (the oracle of the coefficient mapping).
Eigen::Vector3d ned_from_enu(const Eigen::Vector3d& p) { return {p.y(), p.x(), -p.z()}; }

PolyTrajectory random_trajectory(std::mt19937& rng, Time t0, int segments) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  PolyTrajectory t;
  t.t0 = t0;
  t.id = 7;
  for (int s = 0; s < segments; ++s) {
    PolySegment seg;
    seg.duration_s = 0.5 + 0.5 * (u(rng) + 1.0);
    for (int i = 0; i < 6; ++i) {
      seg.cx.push_back(u(rng) / (i + 1));
      seg.cy.push_back(u(rng) / (i + 1));
      seg.cz.push_back(1.0 + u(rng) / (i + 1));
    }
    seg.cyaw = {u(rng), 0.3 * u(rng), 0.1 * u(rng)};
    t.segments.push_back(seg);
  }
  return t;
}

// Samples a VOXL trajectory (NED, time from its start) the way vvhub evaluates it.
Eigen::Vector4d sample_voxl(const Trajectory& t, double time_s) {
  for (const auto& s : t.segments) {
    if (time_s <= s.duration_s || &s == &t.segments.back()) {
      Eigen::Vector4d out = Eigen::Vector4d::Zero();
      double p = 1.0;
      for (int i = 0; i < s.n_coef; ++i) {
        out += p * Eigen::Vector4d(s.cx[i], s.cy[i], s.cz[i], s.cyaw[i]);
        p *= time_s;
      }
      return out;
    }
    time_s -= s.duration_s;
  }
  return Eigen::Vector4d::Zero();
}

TEST(BridgeTrajectory, ShiftPolynomialIsExact) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<double> c(1 + trial % 12);
    for (auto& x : c) x = u(rng);
    const double s = u(rng);
    const auto q = shift_polynomial(c, s);
    for (double t : {-1.0, 0.0, 0.37, 1.5}) {
      double p = 0, pq = 0, ts = 1, tt = 1;
      for (size_t i = 0; i < c.size(); ++i) {
        p += c[i] * ts;
        pq += q[i] * tt;
        ts *= (t + s);
        tt *= t;
      }
      EXPECT_NEAR(pq, p, 1e-9 * (1 + std::abs(p)));
    }
  }
}

TEST(BridgeTrajectory, EnuToNedMatchesPointwiseConversionAndRoundTrips) {
  std::mt19937 rng(2);
  const Time t0 = Time::from_seconds(100);
  for (int trial = 0; trial < 20; ++trial) {
    const PolyTrajectory enu = random_trajectory(rng, t0, 1 + trial % 5);
    auto v = to_voxl_trajectory(enu, TrajCommand::kLoadAndStart, 40);
    ASSERT_TRUE(v.ok()) << v.error().message;
    EXPECT_EQ(v->segments.front().id, 40);
    // Through the encoder and decoder: the exact bytes vvhub reads.
    auto bytes = encode_trajectory(v.value());
    ASSERT_TRUE(bytes.ok());
    auto decoded = decode_trajectory(bytes.value());
    ASSERT_TRUE(decoded.ok());
    for (double t = 0.0; t < enu.duration_s(); t += 0.11) {
      const auto sp = enu.sample_at(t);
      const Eigen::Vector4d ned = sample_voxl(decoded->packet, t);
      const Eigen::Vector3d want = ned_from_enu(sp.position);
      EXPECT_NEAR(ned.x(), want.x(), 1e-9);
      EXPECT_NEAR(ned.y(), want.y(), 1e-9);
      EXPECT_NEAR(ned.z(), want.z(), 1e-9);
      EXPECT_NEAR(ned[3], yaw_ned_from_yaw_enu(sp.yaw_rad), 1e-9);
    }
    auto back = from_voxl_trajectory(decoded->packet, t0);
    ASSERT_TRUE(back.ok()) << back.error().message;
    for (double t = 0.0; t < enu.duration_s(); t += 0.13) {
      EXPECT_LT((back->sample_at(t).position - enu.sample_at(t).position).norm(), 1e-9);
      EXPECT_NEAR(back->sample_at(t).yaw_rad, enu.sample_at(t).yaw_rad, 1e-9);
    }
  }
}

TEST(BridgeTrajectory, KnownConversion) {
  // East at 1 m/s from (1, 2, 3) ENU, facing east (ENU yaw 0 = NED yaw +90 deg).
  PolyTrajectory t;
  t.t0 = Time::from_seconds(5);
  t.segments.push_back({2.0, {1.0, 1.0}, {2.0}, {3.0}, {0.0}});
  auto v = to_voxl_trajectory(t, TrajCommand::kLoadAndStart, 1);
  ASSERT_TRUE(v.ok());
  const auto& s = v->segments[0];
  EXPECT_EQ(s.n_coef, 2);
  EXPECT_DOUBLE_EQ(s.cx[0], 2.0);   // north = y_enu
  EXPECT_DOUBLE_EQ(s.cy[0], 1.0);   // east = x_enu
  EXPECT_DOUBLE_EQ(s.cy[1], 1.0);   // moving east
  EXPECT_DOUBLE_EQ(s.cz[0], -3.0);  // down
  EXPECT_DOUBLE_EQ(s.cyaw[0], kPi / 2);
  EXPECT_DOUBLE_EQ(s.duration_s, 2.0);
}

TEST(BridgeTrajectory, SetpointsInLocalNedThroughTheExactBytes) {
  trajectory::Setpoint sp;
  sp.position = {1.0, 2.0, 3.0};   // ENU: 1 m east, 2 m north, 3 m up
  sp.velocity = {0.5, 0.0, -0.2};  // east, descending
  sp.acceleration = {0.0, 0.1, 0.0};
  sp.yaw_rad = 0.0;         // facing east
  sp.yaw_rate_rad_s = 0.3;  // turning left (towards north)
  auto bytes = encode_setpoint_position(setpoint_from_enu(sp));
  auto d = decode_setpoint_position(bytes);
  ASSERT_TRUE(d.ok());
  const SetpointPosition& p = d->packet;
  EXPECT_EQ(p.coordinate_frame, 1);
  EXPECT_EQ(p.type_mask, 0);
  EXPECT_FLOAT_EQ(p.position[0], 2.0f);   // north
  EXPECT_FLOAT_EQ(p.position[1], 1.0f);   // east
  EXPECT_FLOAT_EQ(p.position[2], -3.0f);  // down
  EXPECT_FLOAT_EQ(p.velocity[1], 0.5f);
  EXPECT_FLOAT_EQ(p.velocity[2], 0.2f);
  EXPECT_FLOAT_EQ(p.acceleration[0], 0.1f);
  EXPECT_NEAR(p.yaw, kPi / 2, 1e-6);   // NED yaw of east = +90 deg
  EXPECT_FLOAT_EQ(p.yaw_rate, -0.3f);  // left turn = negative about down
  sp.yaw_rad = kPi;                    // facing west: NED yaw -90 deg (wrapped)
  EXPECT_NEAR(setpoint_from_enu(sp).yaw, -kPi / 2, 1e-6);
}

TEST(BridgeForwarder, LoadThenInsertAtTheSplitAndLateTrajectoriesAreCut) {
  std::mt19937 rng(3);
  TrajectoryForwarder f;
  const Time t0 = Time::from_seconds(10);
  PolyTrajectory a = random_trajectory(rng, t0, 3);
  // Sent 0.2 s late: the first 0.2 s are cut, the rest is unchanged in absolute time.
  auto p1 = f.forward(a, t0 + Duration::from_seconds(0.2));
  ASSERT_TRUE(p1.ok()) << p1.error().message;
  EXPECT_EQ(p1->command, TrajCommand::kLoadAndStart);
  EXPECT_NEAR(p1->segments[0].duration_s, a.segments[0].duration_s - 0.2, 1e-9);
  const auto expect_at = ned_from_enu(a.sample_at(0.5).position);
  EXPECT_NEAR(sample_voxl(p1.value(), 0.3).x(), expect_at.x(), 1e-9);
  EXPECT_EQ(f.stats().cut_late, 1u);
  EXPECT_TRUE(f.active(t0 + Duration::from_seconds(0.5)));

  // A replan starting 1.3 s into `a` (sent at 1.2 s): INSERT at the segment holding t = 1.3 s.
  PolyTrajectory b = random_trajectory(rng, t0 + Duration::from_seconds(1.3), 2);
  auto p2 = f.forward(b, t0 + Duration::from_seconds(1.2));
  ASSERT_TRUE(p2.ok());
  EXPECT_EQ(p2->command, TrajCommand::kInsert);
  double tau = 1.3 - 0.2;  // time since the LOAD_AND_START began
  int want_id = 0;
  double want_t = 0.0;
  for (const auto& s : p1->segments) {
    if (tau < s.duration_s) {
      want_id = s.id;
      want_t = tau;
      break;
    }
    tau -= s.duration_s;
  }
  EXPECT_EQ(p2->segment_split_id, want_id);
  EXPECT_NEAR(p2->segment_split_time_s, want_t, 1e-9);
  EXPECT_EQ(p2->segments.front().id, p1->segments.back().id + 1);           // ids never repeat
  EXPECT_NEAR(p2->segments[0].duration_s, b.segments[0].duration_s, 1e-9);  // not late

  // Sent while b runs but starting after b's end: no split point, so a LOAD_AND_START.
  {
    TrajectoryForwarder g;
    ASSERT_TRUE(g.forward(b, b.t0).ok());
    PolyTrajectory later = random_trajectory(rng, b.end_time() + Duration::from_seconds(0.5), 1);
    auto p = g.forward(later, b.t0 + Duration::from_seconds(0.1));
    ASSERT_TRUE(p.ok());
    EXPECT_EQ(p->command, TrajCommand::kLoadAndStart);
  }
  // After b has ended, the next one is a fresh LOAD_AND_START.
  const Time after = b.end_time() + Duration::from_seconds(1);
  EXPECT_FALSE(f.active(after));
  PolyTrajectory c = random_trajectory(rng, after, 1);
  auto p3 = f.forward(c, after);
  ASSERT_TRUE(p3.ok());
  EXPECT_EQ(p3->command, TrajCommand::kLoadAndStart);

  // A trajectory that ended before it could be sent is refused with a reason.
  auto old = f.forward(a, t0 + Duration::from_seconds(100));
  ASSERT_FALSE(old.ok());
  EXPECT_NE(old.error().message.find("before it could be sent"), std::string::npos);
}

TEST(BridgeForwarder, FeedbackEstopLatchesAndNackRestarts) {
  std::mt19937 rng(4);
  TrajectoryForwarder f;
  const Time t0 = Time::from_seconds(1);
  auto p = f.forward(random_trajectory(rng, t0, 2), t0);
  ASSERT_TRUE(p.ok());
  f.on_feedback({TrajProtocolType::kNack, p->segments[0].id, 0.0});
  EXPECT_FALSE(f.active(t0));  // not loaded
  EXPECT_EQ(f.stats().nacks, 1u);
  f.on_feedback({TrajProtocolType::kEstop, 0, 0.0});
  EXPECT_TRUE(f.estopped());
  auto refused = f.forward(random_trajectory(rng, t0, 1), t0);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.error().message.find("ESTOP"), std::string::npos);
  EXPECT_EQ(f.command(TrajCommand::kEstopReset).command, TrajCommand::kEstopReset);
  EXPECT_FALSE(f.estopped());
  EXPECT_TRUE(f.forward(random_trajectory(rng, t0, 1), t0).ok());
  EXPECT_TRUE(f.command(TrajCommand::kStop).segments.empty());
  EXPECT_FALSE(f.active(t0));
}

TEST(BridgeSafety, HoldOnBadOrStaleOdometryStopOnASilentPlannerOnce) {
  BridgeConfig c;
  c.odometry_timeout_s = 0.5;
  c.planner_timeout_s = 1.0;
  SafetyMonitor m(c);
  Time t = Time::from_seconds(100);
  EXPECT_EQ(m.tick(t, false).action, SafetyAction::kHold);  // no odometry yet
  m.on_odometry_ok(t);
  EXPECT_EQ(m.tick(t, false).action, SafetyAction::kNone);
  EXPECT_FALSE(m.holding());
  m.on_planner_message(t);
  t = t + Duration::from_seconds(0.4);
  m.on_odometry_ok(t);
  EXPECT_EQ(m.tick(t, true).action, SafetyAction::kNone);
  // VIO stops: HOLD once, reported in the status, not repeated.
  t = t + Duration::from_seconds(0.6);
  m.on_planner_message(t);
  const auto hold = m.tick(t, true);
  EXPECT_EQ(hold.action, SafetyAction::kHold);
  EXPECT_NE(hold.reason.find("stale"), std::string::npos) << hold.reason;
  EXPECT_EQ(m.tick(t, true).action, SafetyAction::kNone);
  EXPECT_TRUE(m.holding());
  EXPECT_NE(m.status().find("HOLD"), std::string::npos);
  // A FAILED VIO state is a HOLD too.
  m.on_odometry_ok(t);
  EXPECT_EQ(m.tick(t, true).action, SafetyAction::kNone);
  EXPECT_FALSE(m.holding());
  m.on_odometry_bad(t, "vio: state FAILED");
  const auto failed = m.tick(t, true);
  EXPECT_EQ(failed.action, SafetyAction::kHold);
  EXPECT_NE(failed.reason.find("FAILED"), std::string::npos);
  m.on_odometry_ok(t);
  m.tick(t, true);
  // The planner goes silent while flying: STOP once.
  t = t + Duration::from_seconds(1.1);
  m.on_odometry_ok(t);
  const auto stop = m.tick(t, true);
  EXPECT_EQ(stop.action, SafetyAction::kStop);
  EXPECT_NE(stop.reason.find("planner silent"), std::string::npos);
  EXPECT_EQ(m.tick(t, true).action, SafetyAction::kNone);
  // Not flying: no STOP for silence.
  SafetyMonitor idle(c);
  idle.on_odometry_ok(t);
  EXPECT_EQ(idle.tick(t + Duration::from_seconds(5), false).action, SafetyAction::kHold);
}

TEST(BridgeSafety, GeofenceRefusesTrajectoriesLeavingTheTaskBox) {
  BridgeConfig c;
  c.geofence_margin_m = 0.5;
  SafetyMonitor m(c);
  PolyTrajectory t;
  t.t0 = Time::from_seconds(1);
  t.segments.push_back({4.0, {0.0, 1.0}, {0.0}, {1.0}, {0.0}});  // x from 0 to 4 m
  EXPECT_TRUE(m.check_geofence(t).ok());                         // no fence yet
  m.set_geofence({-1, -1, 0}, {3.6, 1, 2});
  EXPECT_TRUE(m.check_geofence(t).ok());  // 4.0 <= 3.6 + 0.5
  m.set_geofence({-1, -1, 0}, {3.0, 1, 2});
  auto s = m.check_geofence(t);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("leaves the task box"), std::string::npos);
}

TEST(BridgeSafety, GeofenceRefusesTrajectoriesThroughAKeepOutZone) {
  SafetyMonitor m(BridgeConfig{});
  PolyTrajectory t;
  t.id = 7;
  t.t0 = Time::from_seconds(1);
  t.segments.push_back({4.0, {0.0, 1.0}, {0.0}, {1.0}, {0.0}});  // x from 0 to 4 m at z = 1
  m.set_geofence({-1, -1, 0}, {5, 1, 2});
  m.set_keep_out({Eigen::AlignedBox3d(Eigen::Vector3d(2, -0.5, 0), Eigen::Vector3d(2.5, 0.5, 2))});
  EXPECT_EQ(m.keep_out_zones(), 1u);
  auto s = m.check_geofence(t);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("keep-out: trajectory 7 crosses keep-out box 1 at t = 2.00 s"),
            std::string::npos)
      << s.error().message;
  // A zone beside the path, or none (the next START without zones): flown.
  m.set_keep_out({Eigen::AlignedBox3d(Eigen::Vector3d(2, 0.5, 0), Eigen::Vector3d(2.5, 1, 2))});
  EXPECT_TRUE(m.check_geofence(t).ok());
  m.set_keep_out({});
  EXPECT_TRUE(m.check_geofence(t).ok());
}

TEST(BridgeDepth, ProjectsIntoAVirtualCameraMatchingABruteForceProjection) {
  BridgeConfig c;
  c.depth_width_px = 64;
  c.depth_height_px = 48;
  c.depth_hfov_deg = 90;
  // ToF 10 cm forward, 5 cm up, pitched down 15 deg with a 2 deg roll.
  const double pitch = 15.0 * kPi / 180, roll = 2.0 * kPi / 180;
  Eigen::Isometry3d T_body_tof = common::T_body_optical({0.1, 0.0, 0.05}, pitch);
  T_body_tof.linear() = T_body_tof.linear() * Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ());
  auto p = DepthProjector::create(c, T_body_tof);
  ASSERT_TRUE(p.ok()) << p.error().message;
  EXPECT_NEAR(p->mount_pitch_down_deg(), 15.0, 1e-9);
  EXPECT_NEAR(p->mount_position_m().x(), 0.1, 1e-12);

  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1.5f, 1.5f), z(0.3f, 5.0f);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 3000; ++i) pts.emplace_back(u(rng), u(rng), z(rng));
  pts.emplace_back(NAN, 0.f, 1.f);
  pts.emplace_back(0.f, 0.f, 50.f);  // beyond depth_max_m
  const common::Image img = p->project(pts, Time::from_seconds(3));
  ASSERT_EQ(img.encoding, common::Encoding::kDepth32FC1);
  EXPECT_EQ(img.stamp, Time::from_seconds(3));
  // Brute force: every point through body -> virtual optical -> pinhole, min per pixel.
  const Eigen::Isometry3d T_v_tof = p->T_body_virtual().inverse() * T_body_tof;
  std::vector<float> want(64 * 48, 0.0f);
  for (const auto& q : pts) {
    if (!q.allFinite()) continue;
    const Eigen::Vector3d v = T_v_tof * q.cast<double>();
    if (v.z() < c.depth_min_m || v.z() > c.depth_max_m) continue;
    const double uu = p->intrinsics().fx * v.x() / v.z() + p->intrinsics().cx;
    const double vv = p->intrinsics().fy * v.y() / v.z() + p->intrinsics().cy;
    if (uu < -0.5 || uu >= 63.5 || vv < -0.5 || vv >= 47.5) continue;
    float& d =
        want[static_cast<size_t>(std::lround(vv)) * 64 + static_cast<size_t>(std::lround(uu))];
    const auto vz = static_cast<float>(v.z());
    if (d == 0.0f || vz < d) d = vz;
  }
  int hits = 0;
  for (uint32_t y = 0; y < 48; ++y) {
    for (uint32_t x = 0; x < 64; ++x) {
      const float got = img.row<float>(y)[x];
      EXPECT_FLOAT_EQ(got, want[y * 64 + x]) << x << "," << y;
      hits += got > 0;
    }
  }
  EXPECT_GT(hits, 500);
  EXPECT_GE(p->points_skipped(), 2u);

  // A sideways ToF cannot be described by the explorer's forward mount.
  Eigen::Isometry3d side = Eigen::Isometry3d::Identity();
  side.linear() = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                  common::T_body_optical({0, 0, 0}).linear();
  auto bad = DepthProjector::create(c, side);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("to the side"), std::string::npos);
}

TEST(BridgeColor, Nv12ToRgbMatchesTheBt601FormulaAndEncodesAsJpeg) {
  CameraFrame f;
  f.meta.width = 4;
  f.meta.height = 2;
  f.meta.stride = 6;  // padded rows
  f.meta.format = ImageFormat::kNv12;
  f.data.assign(6 * 3, 0);
  const uint8_t Y = 120, U = 90, V = 200;
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x) f.data[static_cast<size_t>(y * 6 + x)] = Y;
  for (int x = 0; x < 4; x += 2) {
    f.data[12 + static_cast<size_t>(x)] = U;
    f.data[13 + static_cast<size_t>(x)] = V;
  }
  auto rgb = color_to_rgb(f, Time::from_seconds(1));
  ASSERT_TRUE(rgb.ok()) << rgb.error().message;
  // BT.601 limited range (OpenCV's NV12 conversion).
  const double yy = 1.164 * (Y - 16), u = U - 128.0, v = V - 128.0;
  const double r = yy + 1.596 * v, g = yy - 0.391 * u - 0.813 * v, b = yy + 2.018 * u;
  const auto px = rgb->row<common::Rgb8>(1)[3];
  EXPECT_NEAR(px.r, std::clamp(r, 0.0, 255.0), 2.0);
  EXPECT_NEAR(px.g, std::clamp(g, 0.0, 255.0), 2.0);
  EXPECT_NEAR(px.b, std::clamp(b, 0.0, 255.0), 2.0);
  auto jpg = codec::encode(rgb.value(), codec::ImageFormat::kJpeg, 90);
  ASSERT_TRUE(jpg.ok());
  ASSERT_GT(jpg->size(), 100u);
  EXPECT_EQ((*jpg)[0], 0xFF);
  EXPECT_EQ((*jpg)[1], 0xD8);

  CameraFrame depth16;
  depth16.meta.width = 2;
  depth16.meta.height = 2;
  depth16.meta.format = ImageFormat::kRaw16;
  depth16.data.resize(8);
  auto bad = color_to_rgb(depth16, Time::from_seconds(1));
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("not a colour format"), std::string::npos);
}

TEST(BridgeConfig, ValidatesAndDerivesColourIntrinsics) {
  BridgeConfig c;
  auto K = color_intrinsics(c, 1024, 768);
  ASSERT_TRUE(K.ok());
  EXPECT_NEAR(K->fx, 512.0, 1e-9);  // 90 deg hfov
  c.color_fx_px = 700;
  EXPECT_FALSE(common::validate(c).ok());  // fx without fy, cx, cy
  c.color_fy_px = 700;
  c.color_cx_px = 512;
  c.color_cy_px = 384;
  EXPECT_TRUE(common::validate(c).ok());
  K = color_intrinsics(c, 1024, 768);
  ASSERT_TRUE(K.ok());
  EXPECT_DOUBLE_EQ(K->fx, 700);
  c.depth_pipe_format = "pcl";
  auto s = common::validate(c);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("depth_pipe_format"), std::string::npos);
}

}  // namespace
}  // namespace sage::voxl
