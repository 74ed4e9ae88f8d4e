#include "components/mapping/depth_integrator.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "components/common/frames.h"
#include "components/mapping/testing/reference_voxel_map.h"

namespace sage::mapping {
namespace {

using common::Duration;
using common::Time;
using Eigen::Isometry3d;
using Eigen::Vector3d;

Time t_s(double s) { return Time::from_seconds(s); }

common::PinholeIntrinsics small_K() {
  common::PinholeIntrinsics K;
  K.width = 64;
  K.height = 48;
  K.fx = K.fy = 32.0;
  K.cx = 31.5;
  K.cy = 23.5;
  return K;
}

VoxelMapConfig map_config() {
  VoxelMapConfig c;
  c.box_min_m = Vector3d(-1.0, -3.0, -0.5);
  c.box_max_m = Vector3d(5.0, 3.0, 2.5);
  return c;
}

VoxelMap make_map() { return std::move(VoxelMap::create(map_config())).value(); }

common::Pose body_pose(double x, double yaw) {
  common::Pose p;
  p.position = Vector3d(x, 0.1, 1.0);
  p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Vector3d::UnitZ()));
  return p;
}

// Odometry at 10.0, 10.1, 10.2 s; the body moves along +x and turns.
PoseBuffer poses() {
  PoseBuffer b = std::move(PoseBuffer::create({})).value();
  EXPECT_TRUE(b.add(t_s(10.0), body_pose(0.0, 0.0)).ok());
  EXPECT_TRUE(b.add(t_s(10.1), body_pose(0.2, 0.1)).ok());
  EXPECT_TRUE(b.add(t_s(10.2), body_pose(0.4, 0.2)).ok());
  return b;
}

// A wall at x = 3 seen from the body pose at t.
common::Image wall_depth(const DepthIntegrator& in, const PoseBuffer& b, Time t) {
  testing::Scene s;
  s.solids.push_back(testing::Box{Vector3d(3.0, -10, -10), Vector3d(4.0, 10, 10)});
  return testing::render_depth(s, small_K(), in.camera_pose(b, t).value());
}

std::vector<float> snapshot(const VoxelMap& m) {
  std::vector<float> v(m.weight_data(), m.weight_data() + m.voxel_count());
  v.insert(v.end(), m.tsdf_data(), m.tsdf_data() + m.voxel_count());
  return v;
}

DepthIntegrator make_integrator(DepthIntegratorConfig c = {}) {
  auto r = DepthIntegrator::create(c);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return std::move(r).value();
}

TEST(DepthIntegrator, ConfigAndExtrinsics) {
  DepthIntegratorConfig c;
  c.camera_position_body_m = Vector3d(0.1, 0.0, 0.05);
  c.camera_pitch_down_deg = 10.0;
  DepthIntegrator in = make_integrator(c);
  EXPECT_TRUE(in.T_body_camera().isApprox(
      common::T_body_optical(Vector3d(0.1, 0.0, 0.05), 10.0 * common::kPi / 180.0), 1e-12));
  c.stamp_tolerance_s = -1.0;
  EXPECT_FALSE(DepthIntegrator::create(c).ok());
  Isometry3d scaled = Isometry3d::Identity();
  scaled.linear() *= 2.0;
  auto r = DepthIntegrator::create(DepthIntegratorConfig{}, scaled);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("not a proper rotation"), std::string::npos);
  Isometry3d nan_T = Isometry3d::Identity();
  nan_T.translation().x() = std::nan("");
  EXPECT_FALSE(DepthIntegrator::create(DepthIntegratorConfig{}, nan_T).ok());
  EXPECT_TRUE(
      DepthIntegrator::create(DepthIntegratorConfig{}, common::T_body_optical(Vector3d::Zero()))
          .ok());
}

TEST(DepthIntegrator, IntegratesWithTheInterpolatedPose) {
  DepthIntegrator in = make_integrator();
  const PoseBuffer b = poses();
  const Time t = t_s(10.15);
  const common::Image d = wall_depth(in, b, t);
  VoxelMap a = make_map();
  VoxelMap ref = make_map();
  FrameRejection why = FrameRejection::kStampMismatch;
  auto box = in.integrate(a, d, t, small_K(), t, b, &why);
  ASSERT_TRUE(box.ok()) << box.error().message;
  EXPECT_EQ(why, FrameRejection::kNone);
  EXPECT_FALSE(box->empty());
  // Same as integrating directly with T_world_body(t) * T_body_camera, the body pose at
  // t being halfway between the samples at 10.1 and 10.2.
  Isometry3d T_wb = Isometry3d::Identity();
  T_wb.linear() = Eigen::AngleAxisd(0.15, Vector3d::UnitZ()).toRotationMatrix();
  T_wb.translation() = Vector3d(0.3, 0.1, 1.0);
  ASSERT_TRUE(
      ref.integrate_depth(d, small_K(), T_wb * common::T_body_optical(Vector3d::Zero())).ok());
  const auto sa = snapshot(a);
  const auto sr = snapshot(ref);
  ASSERT_EQ(sa.size(), sr.size());
  for (size_t i = 0; i < sa.size(); ++i) ASSERT_NEAR(sa[i], sr[i], 1e-5f) << i;
  int64_t occupied = 0;
  for (size_t i = 0; i < a.voxel_count(); ++i) {
    if (a.state_data()[i] != static_cast<uint8_t>(VoxelState::kOccupied)) continue;
    ++occupied;
    EXPECT_NEAR(a.center_of(a.voxel_of_index(i)).x(), 3.05, 0.11);  // the wall at x = 3
  }
  EXPECT_GT(occupied, 50);
  // A camera-info stamp within the tolerance is accepted.
  EXPECT_TRUE(in.integrate(a, d, t, small_K(), t + Duration::from_microseconds(900), b).ok());
}

TEST(DepthIntegrator, EveryRejectionLeavesTheMapUnchanged) {
  DepthIntegrator in = make_integrator();
  PoseBuffer b = poses();
  VoxelMap m = make_map();
  const common::Image d = wall_depth(in, b, t_s(10.05));
  ASSERT_TRUE(in.integrate(m, d, t_s(10.05), small_K(), t_s(10.05), b).ok());
  const auto before = snapshot(m);
  auto expect_reject = [&](FrameRejection kind, const std::string& text, const common::Image& img,
                           Time depth_t, const common::PinholeIntrinsics& K, Time K_t,
                           const PoseBuffer& buf) {
    FrameRejection why = FrameRejection::kNone;
    auto r = in.integrate(m, img, depth_t, K, K_t, buf, &why);
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_EQ(why, kind) << r.error().message;
    EXPECT_NE(r.error().message.find(text), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find(std::string(to_string(kind))), std::string::npos);
    EXPECT_EQ(snapshot(m), before) << text;
  };
  // Depth and camera info 2 ms apart (tolerance 1 ms).
  expect_reject(FrameRejection::kStampMismatch, "differs by 0.002", d, t_s(10.05), small_K(),
                t_s(10.052), b);
  // No odometry at all.
  const PoseBuffer empty = std::move(PoseBuffer::create({})).value();
  expect_reject(FrameRejection::kNoPose, "no odometry", d, t_s(10.05), small_K(), t_s(10.05),
                empty);
  // Older than the buffer.
  expect_reject(FrameRejection::kPoseTooOld, "older than the odometry buffer", d, t_s(9.9),
                small_K(), t_s(9.9), b);
  // Newer than the buffer: the caller may retry.
  expect_reject(FrameRejection::kPoseTooNew, "wait for newer odometry", d, t_s(10.25), small_K(),
                t_s(10.25), b);
  // The image does not match the intrinsics.
  common::PinholeIntrinsics K2 = small_K();
  K2.width = 32;
  K2.cx = 15.5;
  expect_reject(FrameRejection::kInvalidFrame, "does not match intrinsics", d, t_s(10.05), K2,
                t_s(10.05), b);
  // The too-new frame integrates once its odometry is there.
  ASSERT_TRUE(b.add(t_s(10.3), body_pose(0.6, 0.3)).ok());
  FrameRejection why = FrameRejection::kInvalidFrame;
  EXPECT_TRUE(in.integrate(m, d, t_s(10.25), small_K(), t_s(10.25), b, &why).ok());
  EXPECT_EQ(why, FrameRejection::kNone);
  EXPECT_NE(snapshot(m), before);
}

}  // namespace
}  // namespace sage::mapping
