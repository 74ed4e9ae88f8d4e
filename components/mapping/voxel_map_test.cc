#include "components/mapping/voxel_map.h"

#include <cmath>
#include <iostream>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "components/common/config.h"
#include "components/common/frames.h"
#include "components/mapping/testing/reference_voxel_map.h"

namespace sage::mapping {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;
using Eigen::Vector3i;
using testing::Box;
using testing::Scene;

common::PinholeIntrinsics make_K(int w, int h, double f) {
  common::PinholeIntrinsics K;
  K.width = w;
  K.height = h;
  K.fx = f;
  K.fy = f;
  K.cx = (w - 1) / 2.0;
  K.cy = (h - 1) / 2.0;
  return K;
}

// Camera optical frame of a level body at `p` with heading `yaw` (and pitch down).
Isometry3d camera_pose(const Vector3d& p, double yaw, double pitch_down = 0.0) {
  Isometry3d T = Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix() *
               Eigen::AngleAxisd(pitch_down, Vector3d::UnitY()).toRotationMatrix() *
               common::R_body_from_optical();
  T.translation() = p;
  return T;
}

VoxelMap make_map(VoxelMapConfig cfg) {
  auto r = VoxelMap::create(cfg);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return std::move(r).value();
}

struct Snapshot {
  std::vector<float> tsdf, weight, esdf;
  std::vector<uint8_t> state;
  explicit Snapshot(const VoxelMap& m)
      : tsdf(m.tsdf_data(), m.tsdf_data() + m.voxel_count()),
        weight(m.weight_data(), m.weight_data() + m.voxel_count()),
        esdf(m.esdf_data(), m.esdf_data() + m.voxel_count()),
        state(m.state_data(), m.state_data() + m.voxel_count()) {}
  bool operator==(const Snapshot& o) const {
    return tsdf == o.tsdf && weight == o.weight && esdf == o.esdf && state == o.state;
  }
};

// Wall x = 2.03 facing a camera at (0.03, 0.02, 1.01) looking along +x: depth 2.0 m.
const Vector3d kWallCam(0.03, 0.02, 1.01);
Scene wall_scene(double wall_x) {
  Scene s;
  s.solids.push_back(Box{Vector3d(wall_x, -10, -10), Vector3d(wall_x + 1.0, 10, 10)});
  return s;
}
VoxelMapConfig wall_config() {
  VoxelMapConfig c;
  c.box_min_m = Vector3d(-0.5, -2.5, -1.0);
  c.box_max_m = Vector3d(9.0, 2.5, 3.0);
  return c;
}

Scene room_scene() {
  Scene s;
  s.room = Box{Vector3d(-3.97, -2.96, 0.01), Vector3d(4.02, 3.03, 2.71)};
  s.solids.push_back(Box{Vector3d(1.03, -0.52, 0.01), Vector3d(1.77, 0.61, 1.43)});
  s.solids.push_back(Box{Vector3d(-2.23, 1.18, 0.01), Vector3d(-1.41, 2.07, 2.71)});
  s.solids.push_back(Box{Vector3d(-1.0, -2.2, 0.81), Vector3d(0.2, -1.3, 1.2)});
  return s;
}
VoxelMapConfig room_config() {
  VoxelMapConfig c;
  c.box_min_m = Vector3d(-4.2, -3.2, -0.1);
  c.box_max_m = Vector3d(4.2, 3.2, 2.9);
  return c;
}

Isometry3d random_room_pose(std::mt19937& rng) {
  std::uniform_real_distribution<double> x(-3.3, -2.5), y(-2.3, 2.3), z(0.6, 2.2),
      yaw(-common::kPi, common::kPi), pitch(-0.4, 0.4);
  return camera_pose(Vector3d(x(rng), y(rng), z(rng)), yaw(rng), pitch(rng));
}

TEST(VoxelMapConfig, DefaultsFromFalconAndValidation) {
  VoxelMapConfig c;
  EXPECT_DOUBLE_EQ(c.resolution_m, 0.1);
  EXPECT_EQ(c.pixel_stride, 4);
  EXPECT_DOUBLE_EQ(c.max_ray_length_m, 5.0);
  EXPECT_DOUBLE_EQ(c.max_weight, 1e4);
  EXPECT_TRUE(common::validate(c).ok());
  EXPECT_NE(common::describe_config(c).find("resolution_m"), std::string::npos);
  c.box_max_m.x() = c.box_min_m.x() - 1.0;
  auto r = VoxelMap::create(c);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("box_min_m must be < box_max_m"), std::string::npos);
  auto y = common::load_config_from_string<VoxelMapConfig>("pixel_strid: 2\n");
  EXPECT_FALSE(y.ok());
}

TEST(VoxelMap, IndexConversions) {
  VoxelMap m = make_map(wall_config());
  EXPECT_EQ(m.dims(), Vector3i(95, 50, 40));
  EXPECT_EQ(m.voxel_count(), 95u * 50u * 40u);
  const Vector3i v(7, 11, 13);
  EXPECT_EQ(m.voxel_of(m.center_of(v)), v);
  EXPECT_EQ(m.voxel_of_index(m.linear_index(v)), v);
  EXPECT_TRUE(m.is_in_box(Vector3d(0, 0, 0)));
  EXPECT_FALSE(m.is_in_box(Vector3d(-0.6, 0, 0)));
  EXPECT_FALSE(m.is_in_box(Vector3d(std::nan(""), 0, 0)));
  EXPECT_EQ(m.state(Vector3i(-1, 0, 0)), VoxelState::kUnknown);
  EXPECT_DOUBLE_EQ(m.explored_m3(), 0.0);
}

TEST(VoxelMap, WallFreeBeforeOccupiedAtUnknownBehind) {
  VoxelMapConfig cfg = wall_config();
  VoxelMap m = make_map(cfg);
  const auto K = make_K(640, 480, 320.0);
  const Isometry3d T = camera_pose(kWallCam, 0.0);
  common::Image depth = testing::render_depth(wall_scene(2.03), K, T);
  EXPECT_FLOAT_EQ(depth.at<float>(320, 240), 2.0f);
  auto box = m.integrate_depth(depth, K, T);
  ASSERT_TRUE(box.ok()) << box.error().message;
  EXPECT_FALSE(box->empty());
  for (double x = 0.15; x < 1.9; x += 0.1) {
    EXPECT_EQ(m.state_at(Vector3d(x, 0.05, 1.05)), VoxelState::kFree) << x;
  }
  EXPECT_EQ(m.state_at(Vector3d(2.05, 0.05, 1.05)), VoxelState::kOccupied);
  EXPECT_EQ(m.state_at(Vector3d(2.05, 1.0, 0.3)), VoxelState::kOccupied);
  for (double x = 2.35; x < 8.9; x += 0.1) {
    EXPECT_EQ(m.state_at(Vector3d(x, 0.05, 1.05)), VoxelState::kUnknown) << x;
  }
  EXPECT_GT(m.explored_m3(), 1.0);
}

TEST(VoxelMapKeepOut, LockedVoxelsStayOccupiedThroughIntegration) {
  VoxelMap m = make_map(wall_config());
  // A keep-out box in the free space between the camera and the wall.
  const Eigen::AlignedBox3d zone(Vector3d(0.8, -0.3, 0.7), Vector3d(1.2, 0.3, 1.3));
  auto n = m.set_keep_out({zone});
  ASSERT_TRUE(n.ok()) << n.error().message;
  EXPECT_EQ(*n, 4 * 6 * 6);  // the overlapped cells of the 0.1 m grid
  EXPECT_EQ(m.locked_voxel_count(), *n);
  EXPECT_EQ(m.state_at(Vector3d(1.0, 0.0, 1.0)), VoxelState::kOccupied);
  const auto K = make_K(640, 480, 320.0);
  const Isometry3d T = camera_pose(kWallCam, 0.0);
  const common::Image depth = testing::render_depth(wall_scene(2.03), K, T);
  ASSERT_TRUE(m.integrate_depth(depth, K, T).ok());
  m.update_esdf();
  // Rays pass through (the wall behind is mapped) but do not clear the zone.
  EXPECT_EQ(m.state_at(Vector3d(2.05, 0.05, 1.05)), VoxelState::kOccupied);
  for (double x = 0.85; x < 1.2; x += 0.1) {
    EXPECT_EQ(m.state_at(Vector3d(x, 0.05, 1.05)), VoxelState::kOccupied) << x;
    EXPECT_TRUE(m.is_locked(m.voxel_of(Vector3d(x, 0.05, 1.05))));
  }
  EXPECT_EQ(m.state_at(Vector3d(0.65, 0.05, 1.05)), VoxelState::kFree);  // beside it: free
  EXPECT_EQ(m.state_at(Vector3d(1.35, 0.05, 1.05)), VoxelState::kFree);
  EXPECT_FALSE(m.is_locked(m.voxel_of(Vector3d(0.65, 0.05, 1.05))));
  // Nor do direct writes (the explorer's free start bubble) clear it.
  m.set_state(
      mapping::VoxelBox{m.voxel_of(Vector3d(0.5, -0.5, 0.5)), m.voxel_of(Vector3d(1.5, 0.5, 1.5))},
      VoxelState::kFree);
  EXPECT_EQ(m.state_at(Vector3d(1.05, 0.05, 1.05)), VoxelState::kOccupied);
  EXPECT_EQ(m.state_at(Vector3d(1.45, 0.05, 1.05)), VoxelState::kFree);
  m.update_esdf();
  // The ESDF sees the zone as an obstacle.
  EXPECT_NEAR(*m.distance(Vector3d(0.55, 0.05, 1.05)), 0.3, 1e-6);
  // Replacing the set unlocks: the next frame clears the old zone.
  ASSERT_TRUE(m.set_keep_out({}).ok());
  EXPECT_EQ(m.locked_voxel_count(), 0);
  ASSERT_TRUE(m.integrate_depth(depth, K, T).ok());
  EXPECT_EQ(m.state_at(Vector3d(1.05, 0.05, 1.05)), VoxelState::kFree);
}

TEST(VoxelMapKeepOut, BadBoxesAreRefusedAndChangeNothing) {
  VoxelMap m = make_map(wall_config());
  const Eigen::AlignedBox3d good(Vector3d(0.8, -0.3, 0.7), Vector3d(1.2, 0.3, 1.3));
  ASSERT_TRUE(m.set_keep_out({good}).ok());
  const int64_t locked = m.locked_voxel_count();
  Eigen::AlignedBox3d inverted(Vector3d(1, 1, 1), Vector3d(0, 2, 2));
  auto r = m.set_keep_out({good, inverted});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("keep-out box 1"), std::string::npos);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(m.set_keep_out({Eigen::AlignedBox3d(Vector3d(nan, 0, 0), Vector3d(1, 1, 1))}).ok());
  EXPECT_EQ(m.locked_voxel_count(), locked);
  // Outside the grid: nothing to lock.
  auto out = m.set_keep_out({Eigen::AlignedBox3d(Vector3d(20, 20, 20), Vector3d(21, 21, 21))});
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(*out, 0);
}

TEST(VoxelMap, CameraOutsideTheTaskBoxIntegratesTheInsidePart) {
  VoxelMap m = make_map(wall_config());  // box starts at x = -0.5
  const auto K = make_K(65, 49, 32.0);
  const Isometry3d T = camera_pose(Vector3d(-1.47, 0.02, 1.01), 0.0);
  ASSERT_TRUE(m.integrate_depth(testing::render_depth(wall_scene(2.03), K, T), K, T).ok());
  for (double x = -0.45; x < 1.9; x += 0.1) {
    EXPECT_EQ(m.state_at(Vector3d(x, 0.05, 1.05)), VoxelState::kFree) << x;
  }
  EXPECT_EQ(m.state_at(Vector3d(2.05, 0.05, 1.05)), VoxelState::kOccupied);
  EXPECT_EQ(m.state_at(Vector3d(2.45, 0.05, 1.05)), VoxelState::kUnknown);
}

TEST(VoxelMap, ClippedRaysClearFreeSpaceButWriteNoSurface) {
  VoxelMap m = make_map(wall_config());
  const auto K = make_K(65, 49, 32.0);
  const Isometry3d T = camera_pose(kWallCam, 0.0);
  common::Image depth = testing::render_depth(wall_scene(7.03), K, T);  // 7 m > 5 m
  ASSERT_TRUE(m.integrate_depth(depth, K, T).ok());
  for (double x = 0.15; x < 4.9; x += 0.1) {
    EXPECT_EQ(m.state_at(Vector3d(x, 0.05, 1.05)), VoxelState::kFree) << x;
  }
  for (double x = 5.25; x < 8.9; x += 0.1) {
    EXPECT_EQ(m.state_at(Vector3d(x, 0.05, 1.05)), VoxelState::kUnknown) << x;
  }
  for (size_t i = 0; i < m.voxel_count(); ++i) {
    ASSERT_NE(m.state_data()[i], static_cast<uint8_t>(VoxelState::kOccupied));
  }
  EXPECT_GT(m.explored_m3(), 0.5);
}

TEST(VoxelMap, NoReturnPixelsAreSkipped) {
  VoxelMap m = make_map(wall_config());
  const auto K = make_K(64, 48, 32.0);
  common::Image d16 = common::Image::create(64, 48, common::Encoding::kDepth16UC1);
  common::Image d32 = common::Image::create(64, 48, common::Encoding::kDepth32FC1);
  for (uint32_t v = 0; v < 48; ++v) {
    for (uint32_t u = 0; u < 64; ++u) {
      d32.set<float>(u, v, (u + v) % 2 ? std::numeric_limits<float>::quiet_NaN() : 0.0f);
    }
  }
  auto b1 = m.integrate_depth(d16, K, camera_pose(kWallCam, 0.0));
  auto b2 = m.integrate_depth(d32, K, camera_pose(kWallCam, 0.0));
  ASSERT_TRUE(b1.ok() && b2.ok());
  // Shorter than min_ray_length_m (0.1 m): ignored.
  common::Image near = common::Image::create(64, 48, common::Encoding::kDepth16UC1);
  for (uint32_t v = 0; v < 48; ++v) {
    for (uint32_t u = 0; u < 64; ++u) near.set<uint16_t>(u, v, 50);
  }
  auto b3 = m.integrate_depth(near, K, camera_pose(kWallCam, 0.0));
  ASSERT_TRUE(b3.ok());
  EXPECT_TRUE(b3->empty());
  EXPECT_TRUE(b1->empty());
  EXPECT_TRUE(b2->empty());
  EXPECT_DOUBLE_EQ(m.explored_m3(), 0.0);
}

TEST(VoxelMap, Depth16And32GiveTheSameMap) {
  VoxelMapConfig cfg = wall_config();
  cfg.pixel_stride = 1;
  VoxelMap a = make_map(cfg);
  VoxelMap b = make_map(cfg);
  const auto K = make_K(80, 60, 40.0);
  // Depths exactly representable both in mm and as float; a pattern of no-returns.
  const double depths[2] = {2.5, 3.125};
  const Vector3d cams[2] = {kWallCam, Vector3d(0.41, -0.33, 0.77)};
  for (int f = 0; f < 2; ++f) {
    common::Image d16 = common::Image::create(80, 60, common::Encoding::kDepth16UC1);
    common::Image d32 = common::Image::create(80, 60, common::Encoding::kDepth32FC1);
    for (uint32_t v = 0; v < 60; ++v) {
      for (uint32_t u = 0; u < 80; ++u) {
        const bool hole = (u * 7 + v * 3) % 11 == 0;
        d16.set<uint16_t>(u, v, hole ? 0 : static_cast<uint16_t>(depths[f] * 1000.0));
        d32.set<float>(
            u, v, hole ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(depths[f]));
      }
    }
    const Isometry3d T = camera_pose(cams[f], 0.0);
    ASSERT_TRUE(a.integrate_depth(d16, K, T).ok());
    ASSERT_TRUE(b.integrate_depth(d32, K, T).ok());
  }
  EXPECT_TRUE(Snapshot(a) == Snapshot(b));
  EXPECT_EQ(a.known_voxel_count(), b.known_voxel_count());
  EXPECT_GT(a.known_voxel_count(), 0);
}

TEST(VoxelMap, StrideFourIsASubsetOfStrideOne) {
  // Without early termination the known set is the union of the rays' voxels, so stride 4
  // (a subset of the rays) knows a subset; with it, almost a subset.
  for (const bool early : {false, true}) {
    VoxelMapConfig c1 = room_config();
    c1.pixel_stride = 1;
    c1.early_ray_termination = early;
    VoxelMapConfig c4 = c1;
    c4.pixel_stride = 4;
    VoxelMap m1 = make_map(c1);
    VoxelMap m4 = make_map(c4);
    const auto K = make_K(320, 240, 160.0);
    std::mt19937 rng(3);
    for (int f = 0; f < 3; ++f) {
      const Isometry3d T = random_room_pose(rng);
      const common::Image d = testing::render_depth(room_scene(), K, T);
      ASSERT_TRUE(m1.integrate_depth(d, K, T).ok());
      ASSERT_TRUE(m4.integrate_depth(d, K, T).ok());
    }
    EXPECT_LT(m4.explored_m3(), m1.explored_m3());
    int64_t known4 = 0;
    int64_t both = 0;
    int64_t agree = 0;
    for (size_t i = 0; i < m1.voxel_count(); ++i) {
      const auto s1 = static_cast<VoxelState>(m1.state_data()[i]);
      const auto s4 = static_cast<VoxelState>(m4.state_data()[i]);
      if (s4 == VoxelState::kUnknown) continue;
      ++known4;
      if (!early) {
        ASSERT_NE(s1, VoxelState::kUnknown) << "voxel known at stride 4 but not at stride 1";
      }
      if (s1 == VoxelState::kUnknown) continue;
      ++both;
      agree += s1 == s4;
    }
    ASSERT_GT(both, 1000);
    EXPECT_GE(static_cast<double>(both), 0.995 * static_cast<double>(known4)) << early;
    EXPECT_GT(static_cast<double>(agree) / static_cast<double>(both), 0.97) << early;
  }
}

TEST(VoxelMap, OneObservationPerVoxelPerFrame) {
  // A fronto-parallel wall: every pixel has depth 2.0 m, so every ray weighs 1/4. Each voxel
  // takes one observation per frame, whatever the number of rays crossing it.
  VoxelMapConfig cfg = wall_config();
  cfg.pixel_stride = 1;
  VoxelMap m = make_map(cfg);
  const auto K = make_K(160, 120, 80.0);
  const Isometry3d T = camera_pose(kWallCam, 0.0);
  const common::Image depth = testing::render_depth(wall_scene(2.03), K, T);
  common::Image nothing = common::Image::create(160, 120, common::Encoding::kDepth32FC1);
  // The wall at frames 1, 2, 128 and 255, frames without returns in between: the per-frame
  // tags wrap every 127 frames, and a stale tag must not pass for "observed this frame".
  int walls = 0;
  for (int frame = 1; frame <= 255; ++frame) {
    const bool wall = frame == 1 || frame == 2 || frame == 128 || frame == 255;
    ASSERT_TRUE(m.integrate_depth(wall ? depth : nothing, K, T).ok());
    if (!wall) continue;
    ++walls;
    int64_t free_voxels = 0;
    const float per_frame = 0.25f * static_cast<float>(walls);
    for (size_t i = 0; i < m.voxel_count(); ++i) {
      const float w = m.weight_data()[i];
      ASSERT_LE(w, per_frame) << i << " frame " << frame;
      // Free voxels (tsdf = truncation up to the rounding of the running average).
      if (w > 0.0f && m.tsdf_data()[i] > static_cast<float>(m.truncation_m()) - 1e-6f) {
        ASSERT_EQ(w, per_frame) << i << " frame " << frame;
        ++free_voxels;
      }
    }
    EXPECT_GT(free_voxels, 5000);
  }
  EXPECT_EQ(m.state_at(Vector3d(2.05, 0.05, 1.05)), VoxelState::kOccupied);
  EXPECT_EQ(m.state_at(Vector3d(1.85, 0.05, 1.05)), VoxelState::kFree);
}

TEST(VoxelMap, BandObservationReplacesFreeOneOfTheSameFrame) {
  // Two rays 0.005 rad apart cross the voxel V = [2.0, 2.1) x [0, 0.1) x [1.0, 1.1): one
  // ends 4 m away (V is free space for it), the other ends 1 cm beyond V's centre (V is in
  // its band). Pixel (0, 0) is integrated first. Whatever the order, V ends OCCUPIED with
  // the band ray's observation; a voxel in front of V keeps the first ray's free weight.
  common::PinholeIntrinsics K;
  K.width = 2;
  K.height = 1;
  K.fx = K.fy = 200.0;
  K.cx = 0.5;
  K.cy = 0.0;
  const Isometry3d T = camera_pose(Vector3d(0.0, 0.05, 1.05), 0.0);
  const double norm = std::sqrt(1.0 + 0.0025 * 0.0025);
  const float z_near = static_cast<float>(2.06 / norm);
  const float z_far = static_cast<float>(4.0 / norm);
  for (const bool near_first : {true, false}) {
    VoxelMapConfig cfg = wall_config();
    cfg.pixel_stride = 1;
    VoxelMap m = make_map(cfg);
    common::Image d = common::Image::create(2, 1, common::Encoding::kDepth32FC1);
    d.set<float>(0, 0, near_first ? z_near : z_far);
    d.set<float>(1, 0, near_first ? z_far : z_near);
    ASSERT_TRUE(m.integrate_depth(d, K, T).ok());
    const Vector3i V = m.voxel_of(Vector3d(2.05, 0.05, 1.05));
    const size_t iv = m.linear_index(V);
    EXPECT_EQ(m.state(V), VoxelState::kOccupied) << near_first;
    EXPECT_FLOAT_EQ(m.weight_data()[iv], 1.0f / (z_near * z_near)) << near_first;
    EXPECT_NEAR(m.tsdf_data()[iv], 0.01, 1e-4) << near_first;
    const size_t ifront = m.linear_index(m.voxel_of(Vector3d(1.05, 0.05, 1.05)));
    const float z_first = near_first ? z_near : z_far;
    EXPECT_EQ(m.state_data()[ifront], static_cast<uint8_t>(VoxelState::kFree));
    EXPECT_FLOAT_EQ(m.weight_data()[ifront], 1.0f / (z_first * z_first)) << near_first;
  }
}

TEST(VoxelMap, EarlyTerminationKeepsEverySurfaceAndAlmostAllFreeSpace) {
  // EPEE camera in the room, one frame into fresh maps. Early termination only shortens
  // free parts, so every voxel with a band observation is bit-identical; free space loses
  // well under 2 %.
  const auto K = make_K(640, 480, 320.0);
  std::mt19937 rng(17);
  for (const int stride : {1, 4}) {
    for (int f = 0; f < 2; ++f) {
      VoxelMapConfig cfg = room_config();
      cfg.pixel_stride = stride;
      VoxelMap early = make_map(cfg);
      cfg.early_ray_termination = false;
      VoxelMap full = make_map(cfg);
      const Isometry3d T = random_room_pose(rng);
      const common::Image d = testing::render_depth(room_scene(), K, T);
      ASSERT_TRUE(early.integrate_depth(d, K, T).ok());
      ASSERT_TRUE(full.integrate_depth(d, K, T).ok());
      // (s w) / w may round 1 ulp below s: a free voxel's tsdf is truncation within 1e-6.
      const float band_below = static_cast<float>(full.truncation_m()) - 1e-5f;
      int64_t band = 0;
      for (size_t i = 0; i < full.voxel_count(); ++i) {
        if (early.weight_data()[i] > 0.0f) {
          ASSERT_GT(full.weight_data()[i], 0.0f) << "early termination added a voxel";
        }
        if (full.weight_data()[i] > 0.0f && full.tsdf_data()[i] < band_below) {
          ++band;
          ASSERT_EQ(early.tsdf_data()[i], full.tsdf_data()[i]) << i;
          ASSERT_EQ(early.weight_data()[i], full.weight_data()[i]) << i;
        }
      }
      EXPECT_GT(band, 1000);
      EXPECT_GE(static_cast<double>(early.known_voxel_count()),
                0.98 * static_cast<double>(full.known_voxel_count()))
          << "stride " << stride << " frame " << f;
    }
  }
}

// Voxel-by-voxel comparison of a map with the brute-force reference.
struct RefComparison {
  int64_t touched = 0;           // voxels with weight > 0 in either
  int64_t touched_mismatch = 0;  // observed by one only
  int64_t value_mismatch = 0;    // both observed, tsdf or weight differ beyond float noise
  int64_t state_mismatch = 0;    // both observed, different state
};

RefComparison compare_with_reference(const VoxelMap& m, const testing::ReferenceMap& ref) {
  RefComparison c;
  for (size_t i = 0; i < m.voxel_count(); ++i) {
    const float w = m.weight_data()[i];
    const float rw = ref.weight[i];
    const bool a = w > 0.0f;
    const bool b = rw > 0.0f;
    if (!a && !b) continue;
    ++c.touched;
    if (a != b) {
      ++c.touched_mismatch;
      continue;
    }
    // Float traversal vs double reference: the projective sdf differs by ~1e-5 m, which the
    // weight drop-off behind the surface turns into a weight error of ~1e-4 x 1/z^2.
    const double dw = std::abs(static_cast<double>(w) - static_cast<double>(rw));
    const double dt =
        std::abs(static_cast<double>(m.tsdf_data()[i]) - static_cast<double>(ref.tsdf[i]));
    c.value_mismatch += dw > 2e-4 * static_cast<double>(rw) + 2e-5 || dt > 1e-4;
    c.state_mismatch += m.state_data()[i] != static_cast<uint8_t>(m.classify(ref.tsdf[i], rw));
  }
  return c;
}

TEST(VoxelMap, MatchesBruteForceReferenceIntegration) {
  for (const bool early : {true, false}) {
    for (const int stride : {1, 3}) {
      VoxelMapConfig cfg = room_config();
      cfg.pixel_stride = stride;
      cfg.early_ray_termination = early;
      VoxelMap m = make_map(cfg);
      testing::ReferenceMap ref(m);
      const auto K = make_K(48, 36, 24.0);
      std::mt19937 rng(11 + stride);
      for (int f = 0; f < 3; ++f) {
        const Isometry3d T = random_room_pose(rng);
        const common::Image d = testing::render_depth(room_scene(), K, T);
        ASSERT_TRUE(m.integrate_depth(d, K, T).ok());
        ref.integrate(d, K, T);
      }
      for (size_t i = 0; i < m.voxel_count(); ++i) {
        ASSERT_EQ(static_cast<int>(m.state_data()[i]),
                  static_cast<int>(m.classify(m.tsdf_data()[i], m.weight_data()[i])));
      }
      const RefComparison c = compare_with_reference(m, ref);
      const std::string what =
          "early " + std::to_string(early) + " stride " + std::to_string(stride) + ": " +
          std::to_string(c.touched_mismatch) + " / " + std::to_string(c.value_mismatch) + " / " +
          std::to_string(c.state_mismatch) + " of " + std::to_string(c.touched);
      ASSERT_GT(c.touched, 1000) << what;
      // Only rays grazing a voxel edge or corner may differ (and what they change later).
      EXPECT_LE(c.touched_mismatch, c.touched / 2000) << what;
      EXPECT_LE(c.value_mismatch, c.touched / 2000) << what;
      EXPECT_LE(c.state_mismatch, c.touched / 2000) << what;
      std::cout << what << "\n";
    }
  }
}

TEST(VoxelMap, ExploredIsMonotoneAndStatesAreConsistent) {
  VoxelMap m = make_map(room_config());
  const auto K = make_K(160, 120, 80.0);
  std::mt19937 rng(5);
  std::vector<uint8_t> prev(m.voxel_count(), 0);
  double explored = 0.0;
  for (int f = 0; f < 12; ++f) {
    const Isometry3d T = random_room_pose(rng);
    common::Image d = testing::render_depth(room_scene(), K, T);
    if (f % 2) d = testing::to_16uc1(d);
    ASSERT_TRUE(m.integrate_depth(d, K, T).ok());
    EXPECT_GE(m.explored_m3(), explored);
    explored = m.explored_m3();
    int64_t known = 0;
    for (size_t i = 0; i < m.voxel_count(); ++i) {
      const uint8_t s = m.state_data()[i];
      ASSERT_LE(s, 2);
      ASSERT_EQ(s, static_cast<uint8_t>(m.classify(m.tsdf_data()[i], m.weight_data()[i])));
      if (prev[i] != 0) {
        ASSERT_NE(s, 0) << "a known voxel became unknown";
      }
      known += s != 0;
      prev[i] = s;
    }
    EXPECT_EQ(known, m.known_voxel_count());
    EXPECT_DOUBLE_EQ(m.explored_m3(), static_cast<double>(known) * 1e-3);
  }
  EXPECT_GT(explored, 10.0);
}

TEST(VoxelMap, UpdateBoxContainsEveryChangedVoxel) {
  VoxelMap m = make_map(room_config());
  const auto K = make_K(160, 120, 80.0);
  std::mt19937 rng(9);
  VoxelBox all;
  for (int f = 0; f < 6; ++f) {
    const Snapshot before(m);
    const Isometry3d T = random_room_pose(rng);
    auto box = m.integrate_depth(testing::render_depth(room_scene(), K, T), K, T);
    ASSERT_TRUE(box.ok());
    all.expand(*box);
    const Snapshot after(m);
    int64_t changed = 0;
    for (size_t i = 0; i < m.voxel_count(); ++i) {
      if (before.tsdf[i] != after.tsdf[i] || before.weight[i] != after.weight[i] ||
          before.state[i] != after.state[i]) {
        ++changed;
        ASSERT_TRUE(box->contains(m.voxel_of_index(i))) << f << " " << i;
      }
    }
    EXPECT_GT(changed, 0);
    EXPECT_LE(changed, box->voxel_count());
  }
  EXPECT_EQ(m.accumulated_update_box().min, all.min);
  EXPECT_EQ(m.accumulated_update_box().max, all.max);
  m.clear_accumulated_update_box();
  EXPECT_TRUE(m.accumulated_update_box().empty());
}

TEST(VoxelMap, EsdfEqualsBruteForceAfterEachIncrementalUpdate) {
  VoxelMapConfig cfg = room_config();
  cfg.box_min_m = Vector3d(-4.0, -3.0, 0.0);
  cfg.box_max_m = Vector3d(0.0, 1.0, 2.8);
  cfg.esdf_max_distance_m = 0.75;
  VoxelMap m = make_map(cfg);
  const auto K = make_K(80, 60, 40.0);
  std::mt19937 rng(21);
  for (int f = 0; f < 5; ++f) {
    const Isometry3d T = random_room_pose(rng);
    ASSERT_TRUE(m.integrate_depth(testing::render_depth(room_scene(), K, T), K, T).ok());
    if (f == 1) continue;  // two frames pending at once
    const VoxelBox pending = m.esdf_pending_box();
    const VoxelBox done = m.update_esdf();
    EXPECT_TRUE(m.esdf_pending_box().empty());
    if (!pending.empty()) {
      EXPECT_TRUE(done.contains(pending.min) && done.contains(pending.max));
    }
    const std::vector<float> bf = testing::brute_force_esdf(m);
    double max_err = 0.0;
    for (size_t i = 0; i < m.voxel_count(); ++i) {
      max_err = std::max(max_err, static_cast<double>(std::abs(bf[i] - m.esdf_data()[i])));
    }
    EXPECT_LE(max_err, 1e-4) << "frame " << f;
  }
  int64_t occupied = 0;
  for (size_t i = 0; i < m.voxel_count(); ++i) occupied += m.state_data()[i] == 2;
  EXPECT_GT(occupied, 100);
  EXPECT_TRUE(m.update_esdf().empty());
}

TEST(VoxelMap, EsdfTrilinearDistanceAndGradientOnAPlane) {
  VoxelMap m = make_map(wall_config());
  const auto K = make_K(640, 480, 320.0);
  const Isometry3d T = camera_pose(kWallCam, 0.0);
  ASSERT_TRUE(m.integrate_depth(testing::render_depth(wall_scene(2.03), K, T), K, T).ok());
  m.update_esdf();
  // The first occupied layer has centres at x = 2.05.
  for (double x = 1.0; x <= 2.0; x += 0.0371) {
    for (const Vector3d& yz :
         {Vector3d(0, 0.05, 1.05), Vector3d(0, 0.013, 1.087), Vector3d(0, -0.31, 0.72)}) {
      const Vector3d p(x, yz.y(), yz.z());
      auto dg = m.distance_and_gradient(p);
      ASSERT_TRUE(dg.has_value());
      EXPECT_NEAR(dg->distance_m, 2.05 - x, 1e-4) << p.transpose();
      EXPECT_NEAR(*m.distance(p), dg->distance_m, 1e-12);
      EXPECT_LT((dg->gradient - Vector3d(-1, 0, 0)).norm(), 1e-3) << p.transpose();
    }
  }
  EXPECT_FALSE(m.distance(Vector3d(-5, 0, 0)).has_value());
  // Far from the wall the ESDF saturates.
  EXPECT_NEAR(m.esdf_at(m.voxel_of(Vector3d(-0.45, 0.05, 1.05))), 2.0, 1e-6);
}

TEST(VoxelMap, BadInputsAreRejectedAndLeaveTheMapUnchanged) {
  VoxelMap m = make_map(wall_config());
  const auto K = make_K(64, 48, 32.0);
  const Isometry3d T = camera_pose(kWallCam, 0.0);
  const common::Image good = testing::render_depth(wall_scene(2.03), K, T);
  ASSERT_TRUE(m.integrate_depth(good, K, T).ok());
  const Snapshot before(m);
  const double explored = m.explored_m3();
  auto expect_error = [&](const common::Image& img, const common::PinholeIntrinsics& k,
                          const Isometry3d& pose, const std::string& what) {
    auto r = m.integrate_depth(img, k, pose);
    ASSERT_FALSE(r.ok()) << what;
    EXPECT_NE(r.error().message.find(what), std::string::npos) << r.error().message;
  };
  expect_error(common::Image::create(64, 48, common::Encoding::kMono8), K, T,
               "unsupported encoding 'mono8'");
  expect_error(good, make_K(32, 24, 16.0), T, "does not match intrinsics 32x24");
  Isometry3d nan_pose = T;
  nan_pose.translation().x() = std::nan("");
  expect_error(good, K, nan_pose, "not finite");
  Isometry3d scaled = T;
  scaled.linear() *= 1.5;
  expect_error(good, K, scaled, "not a proper rotation");
  common::PinholeIntrinsics bad_k = K;
  bad_k.fx = -1.0;
  expect_error(good, bad_k, T, "invalid intrinsics");
  common::Image truncated = good;
  truncated.data.resize(10);
  expect_error(truncated, K, T, "invalid image");
  EXPECT_TRUE(Snapshot(m) == before);
  EXPECT_DOUBLE_EQ(m.explored_m3(), explored);
}

}  // namespace
}  // namespace sage::mapping

namespace sage::mapping {
namespace {

TEST(VoxelMapSetState, HandBuiltVoxelsKeepCountsBoxesAndEsdfConsistent) {
  VoxelMapConfig cfg;
  cfg.box_min_m = Eigen::Vector3d(0, 0, 0);
  cfg.box_max_m = Eigen::Vector3d(2, 2, 1);
  VoxelMap map = std::move(VoxelMap::create(cfg)).value();
  VoxelBox all;
  all.expand(Eigen::Vector3i(0, 0, 0));
  all.expand(map.dims() - Eigen::Vector3i::Ones());
  map.set_state(all, VoxelState::kFree);
  EXPECT_EQ(map.known_voxel_count(), all.voxel_count());
  map.set_state(Eigen::Vector3i(10, 10, 5), VoxelState::kOccupied);
  map.set_state(Eigen::Vector3i(0, 0, 0), VoxelState::kUnknown);
  EXPECT_EQ(map.known_voxel_count(), all.voxel_count() - 1);
  EXPECT_EQ(map.state(Eigen::Vector3i(10, 10, 5)), VoxelState::kOccupied);
  EXPECT_EQ(map.state(Eigen::Vector3i(0, 0, 0)), VoxelState::kUnknown);
  EXPECT_EQ(map.state(Eigen::Vector3i(3, 3, 3)), VoxelState::kFree);
  EXPECT_TRUE(map.accumulated_update_box().contains(Eigen::Vector3i(19, 19, 9)));
  map.update_esdf();
  EXPECT_FLOAT_EQ(map.esdf_at(Eigen::Vector3i(10, 10, 5)), 0.0f);
  EXPECT_NEAR(map.esdf_at(Eigen::Vector3i(13, 14, 5)), 0.5, 1e-6);
}

}  // namespace
}  // namespace sage::mapping

namespace sage::mapping {
namespace {

// With esdf_box_faces_are_obstacles the ESDF is min(exact voxel ESDF, distance to the box
// faces), before any update and after updates; off, the faces do not count.
TEST(VoxelMapEsdf, BoxFacesAsObstacles) {
  VoxelMapConfig c;
  c.box_min_m = Eigen::Vector3d(0, 0, 0);
  c.box_max_m = Eigen::Vector3d(4, 4, 3);
  c.esdf_max_distance_m = 1.0;
  VoxelMapConfig off = c;
  c.esdf_box_faces_are_obstacles = true;
  auto on_map = std::move(VoxelMap::create(c)).value();
  auto off_map = std::move(VoxelMap::create(off)).value();
  const Eigen::Vector3i near_wall(2, 20, 15);  // centre x = 0.25 m: 0.25 m from the x-min face
  EXPECT_FLOAT_EQ(on_map.esdf_at(near_wall), 0.25f);
  EXPECT_FLOAT_EQ(off_map.esdf_at(near_wall), 1.0f);
  EXPECT_FLOAT_EQ(on_map.esdf_at({20, 20, 15}), 1.0f);  // > 1 m from every face: saturated
  for (VoxelMap* m : {&on_map, &off_map}) {
    m->set_state(Eigen::Vector3i(6, 20, 15), VoxelState::kOccupied);  // x = 0.65 m
    m->update_esdf();
  }
  // Obstacle at 0.4 m, face at 0.25 m: the face wins; further in, the obstacle.
  EXPECT_FLOAT_EQ(on_map.esdf_at(near_wall), 0.25f);
  EXPECT_FLOAT_EQ(off_map.esdf_at(near_wall), 0.4f);
  EXPECT_NEAR(on_map.esdf_at({9, 20, 15}), 0.3f, 1e-6);
  EXPECT_NEAR(off_map.esdf_at({9, 20, 15}), 0.3f, 1e-6);
  // Every voxel: on = min(off, face distance).
  for (int k = 0; k < on_map.dims().z(); k += 3) {
    for (int j = 0; j < on_map.dims().y(); j += 3) {
      for (int i = 0; i < on_map.dims().x(); i += 3) {
        const Eigen::Vector3i v(i, j, k);
        const Eigen::Vector3d p = on_map.center_of(v);
        const double face = std::min((p - c.box_min_m).minCoeff(), (c.box_max_m - p).minCoeff());
        EXPECT_NEAR(on_map.esdf_at(v), std::min<double>(off_map.esdf_at(v), face), 1e-6) << v;
      }
    }
  }
}

// Save / resume: the layers come back exactly; another layout or a truncated record is
// refused and changes nothing; keep-out voxels stay locked.
TEST(VoxelMapLayers, SavedAndRestoredTheMapIsTheSame) {
  VoxelMapConfig cfg;
  cfg.resolution_m = 0.1;
  cfg.box_min_m = Eigen::Vector3d(0, 0, 0);
  cfg.box_max_m = Eigen::Vector3d(2, 1, 1);
  auto a = std::move(VoxelMap::create(cfg)).value();
  VoxelBox free_box;
  free_box.expand(Eigen::Vector3i(0, 0, 0));
  free_box.expand(Eigen::Vector3i(12, 9, 9));
  a.set_state(free_box, VoxelState::kFree);
  a.set_voxel(Eigen::Vector3i(5, 5, 5), 0.01f, 3.0f);
  common::ByteWriter w;
  a.save_layers(w);
  auto b = std::move(VoxelMap::create(cfg)).value();
  ASSERT_TRUE(
      b.set_keep_out({Eigen::AlignedBox3d(Eigen::Vector3d(1.5, 0, 0), Eigen::Vector3d(2, 1, 1))})
          .ok());
  common::ByteReader r(w.data());
  ASSERT_TRUE(b.restore_layers(r).ok());
  for (int z = 0; z < a.dims().z(); ++z) {
    for (int y = 0; y < a.dims().y(); ++y) {
      for (int x = 0; x < 15; ++x) {
        ASSERT_EQ(a.state({x, y, z}), b.state({x, y, z})) << x << " " << y << " " << z;
      }
    }
  }
  EXPECT_EQ(b.state({18, 5, 5}), VoxelState::kOccupied) << "keep-out stays locked";
  EXPECT_EQ(b.accumulated_update_box().max, b.dims() - Eigen::Vector3i::Ones());
  VoxelMapConfig other = cfg;
  other.box_max_m = Eigen::Vector3d(3, 1, 1);
  auto c = std::move(VoxelMap::create(other)).value();
  common::ByteReader r2(w.data());
  const auto s = c.restore_layers(r2);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("another layout"), std::string::npos) << s.error().message;
  auto d = std::move(VoxelMap::create(cfg)).value();
  common::ByteReader r3(std::string_view(w.data()).substr(0, w.data().size() - 5));
  EXPECT_FALSE(d.restore_layers(r3).ok());
  EXPECT_EQ(d.state({0, 0, 0}), VoxelState::kUnknown);
}

}  // namespace
}  // namespace sage::mapping
