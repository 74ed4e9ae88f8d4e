// FTU's gains against hand-computed rays on a hand-built map, the yaw window, the time model.
#include "components/ftu/gains.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "components/common/config.h"
#include "components/planning/testing/hand_built_maps.h"

namespace sage::ftu {
namespace {

using mapping::VoxelState;
using planning::testing::fill;
using planning::testing::fill_free;
using planning::testing::make_map;
constexpr double kPi = std::numbers::pi;

// Object voxels: those of an object box; every other occupied voxel is background.
struct BoxDistances : ObservationDistances {
  const mapping::VoxelMap* map;
  Eigen::Vector3d object_lo, object_hi;
  double object_dmin = 4.0;
  std::optional<double> background_dmin = 5.0;
  std::optional<double> object_min_distance(const Eigen::Vector3i& v) const override {
    const Eigen::Vector3d c = map->center_of(v);
    if ((c.array() >= object_lo.array()).all() && (c.array() < object_hi.array()).all())
      return object_dmin;
    return std::nullopt;
  }
  std::optional<double> background_min_distance(const Eigen::Vector3i&) const override {
    return background_dmin;
  }
};

// One row at elevation 0: the camera's vfov equals the two margins.
GainConfig flat() {
  GainConfig c;
  c.elevation_rays = 1;
  return c;
}
constexpr double kFlatVfov = 20.0 * kPi / 180.0;

struct Room {
  mapping::VoxelMap map = make_map({0, 0, 0}, {12, 12, 3});
  BoxDistances d;
  // Samples fall on voxel centres: x = 2.15, 2.25, ... along +x.
  Eigen::Vector3d p{2.05, 6.05, 1.55};
  Room() {
    fill_free(map);
    fill(map, {4, 0, 0}, {5, 12, 3}, VoxelState::kUnknown);     // 10 voxels thick
    fill(map, {5, 0, 0}, {5.1, 12, 3}, VoxelState::kOccupied);  // a wall across +x
    fill(map, {0, 9, 0}, {4, 9.1, 3}, VoxelState::kOccupied);   // a wall across +y
    d.map = &map;
    d.object_lo = {5, 5, 0};
    d.object_hi = {5.1, 7, 3};  // the +x wall in front of p is an object there
  }
};

TEST(FtuGains, EntropyCountsUnknownSamplesOverTheSteps) {
  Room room;
  const auto img = cast_ray_image(room.map, room.d, room.p, kFlatVfov, {}, flat());
  ASSERT_EQ(img.rows, 1);
  ASSERT_EQ(img.cols, 36);
  EXPECT_NEAR(img.elevations_rad[0], 0.0, 1e-12);
  // (10 - 0.1) / 0.1 = 99 steps; 10 of them in the unknown slab before the wall.
  EXPECT_NEAR(img.at(img.entropy, 0, 0), 10.0 / 99.0, 1e-12);
  EXPECT_NEAR(img.at(img.entropy, 0, 18), 0.0, 1e-12);  // -x: free space, then the box face
  // An all-unknown map: every sample unknown, E = 1 (the 70 deg ray stays in the box).
  auto unknown = make_map({0, 0, 0}, {24, 24, 3});
  BoxDistances none;
  none.map = &unknown;
  const auto u = cast_ray_image(unknown, none, {12.05, 12.05, 1.55}, kFlatVfov, {}, flat());
  EXPECT_NEAR(u.at(u.entropy, 0, 7), 1.0, 1e-12);
}

TEST(FtuGains, ObjectAndBackgroundDistanceGains) {
  Room room;
  const auto img = cast_ray_image(room.map, room.d, room.p, kFlatVfov, {}, flat());
  // +x: the object wall at d_exp = 5.05 - 2.05 = 3 m, d_min 4 m > d* 1 m:
  //   O = (4 - max(3, 1)) / 10 = 0.1.
  EXPECT_NEAR(img.at(img.object, 0, 0), 0.1, 1e-9);
  EXPECT_NEAR(img.at(img.background, 0, 0), 0.0, 1e-12);
  // +y: background wall at 9.05 - 6.05 = 3 m, d_min 5 m > d* 3 m: B = (5 - max(3, 3)) / 10.
  EXPECT_NEAR(img.at(img.background, 0, 9), 0.2, 1e-9);
  EXPECT_NEAR(img.at(img.object, 0, 9), 0.0, 1e-12);
  // G = 0.34 E + 0.33 O + 0.33 B.
  EXPECT_NEAR(img.at(img.gain, 0, 0), 0.34 * 10.0 / 99.0 + 0.33 * 0.1, 1e-9);
  EXPECT_NEAR(img.at(img.gain, 0, 9), 0.33 * 0.2, 1e-9);
  // Seen closer than d* (or closer than now): no gain.
  room.d.background_dmin = 2.5;
  room.d.object_dmin = 2.0;  // d_exp 3 > d_min 2
  const auto seen = cast_ray_image(room.map, room.d, room.p, kFlatVfov, {}, flat());
  EXPECT_EQ(seen.at(seen.object, 0, 0), 0.0);
  EXPECT_EQ(seen.at(seen.background, 0, 9), 0.0);
  room.d.background_dmin.reset();  // never observed: no background gain either
  EXPECT_EQ(
      cast_ray_image(room.map, room.d, room.p, kFlatVfov, {}, flat()).at(seen.background, 0, 9),
      0.0);
}

TEST(FtuGains, ThePoseHistoryMaskZeroesRays) {
  Room room;
  RayMask mask(36, false);
  mask[0] = true;
  const auto img = cast_ray_image(room.map, room.d, room.p, kFlatVfov, mask, flat());
  EXPECT_EQ(img.at(img.entropy, 0, 0), 0.0);
  EXPECT_EQ(img.at(img.object, 0, 0), 0.0);
  EXPECT_EQ(img.at(img.gain, 0, 0), 0.0);
  EXPECT_GT(img.at(img.background, 0, 9), 0.0);
}

TEST(FtuGains, ElevationRowsSpanTheVerticalFovLessTheMargins) {
  Room room;
  GainConfig c;                            // 10 rows
  const double vfov = 60.0 * kPi / 180.0;  // usable 40 deg: rows at +18, +14, ..., -18 deg
  const auto img = cast_ray_image(room.map, room.d, room.p, vfov, {}, c);
  ASSERT_EQ(img.elevations_rad.size(), 10u);
  EXPECT_NEAR(img.elevations_rad.front(), 18.0 * kPi / 180.0, 1e-12);
  EXPECT_NEAR(img.elevations_rad.back(), -18.0 * kPi / 180.0, 1e-12);
}

RayImage synthetic(std::initializer_list<int> hot) {
  RayImage img;
  img.rows = 2;
  img.cols = 36;
  img.azimuth_step_rad = 2 * kPi / 36;
  img.gain.assign(72, 0.1);
  for (int c : hot) img.gain[c] = img.gain[36 + c] = 1.0;
  return img;
}

TEST(FtuYaw, TheWindowWithTheLargestMeanGainAndItsCentre) {
  // hfov 90 deg -> round(0.25 * 36) = 9 columns.
  auto img = synthetic({10, 11, 12, 13, 14, 15, 16, 17, 18});
  auto y = best_yaw(img, kPi / 2);
  EXPECT_EQ(y.first_column, 10);
  EXPECT_NEAR(y.gain, 1.0, 1e-12);
  EXPECT_NEAR(y.yaw_rad, 14 * 10.0 * kPi / 180.0, 1e-12);
  // Around the seam: columns 32..35, 0..4 -> centre column 36 = 0 rad.
  img = synthetic({32, 33, 34, 35, 0, 1, 2, 3, 4});
  y = best_yaw(img, kPi / 2);
  EXPECT_EQ(y.first_column, 32);
  EXPECT_NEAR(y.yaw_rad, 0.0, 1e-12);
  // An even window (hfov 80 deg -> 8 columns) centres between columns.
  img = synthetic({10, 11, 12, 13, 14, 15, 16, 17});
  y = best_yaw(img, 80.0 * kPi / 180.0);
  EXPECT_EQ(y.first_column, 10);
  EXPECT_NEAR(y.yaw_rad, 13.5 * 10.0 * kPi / 180.0, 1e-12);
  // Part of the window hot: mean over the window.
  img = synthetic({20});
  y = best_yaw(img, kPi / 2);
  EXPECT_NEAR(y.gain, (1.0 + 8 * 0.1) / 9.0, 1e-12);
}

TEST(FtuUtility, GainOverTheLongerOfFlightAndTurn) {
  const GainConfig c;  // 1.5 m/s, 0.75 rad/s
  EXPECT_NEAR(travel_time_s(3.0, 0.0, c), 2.0, 1e-12);
  EXPECT_NEAR(travel_time_s(3.0, kPi, c), kPi / 0.75, 1e-12);
  EXPECT_NEAR(travel_time_s(0.0, 1.5 * kPi, c), 0.5 * kPi / 0.75, 1e-12);  // wraps to -pi/2
  EXPECT_NEAR(utility(1.0, 3.0, kPi, c), 0.75 / kPi, 1e-12);
  EXPECT_NEAR(utility(0.5, 0.0, 0.0, c), 500.0, 1e-9);  // rotate in place: T floored
  EXPECT_NEAR(binary_entropy(0.5), 1.0, 1e-12);
  EXPECT_EQ(binary_entropy(0.0), 0.0);
  EXPECT_TRUE(common::validate(c).ok());
  GainConfig bad;
  bad.near_m = 20.0;
  EXPECT_FALSE(common::validate(bad).ok());
}

}  // namespace
}  // namespace sage::ftu
