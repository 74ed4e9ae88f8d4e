#include "components/trajectory/collision_check.h"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "components/mapping/testing/reference_voxel_map.h"
#include "components/trajectory/testing/lines.h"
#include "components/trajectory/testing/reference_maps.h"

namespace sage::trajectory {
namespace {

using Eigen::Vector3d;

using testing::line;

TEST(CollisionCheck, FindsAPlantedObstacleAtTheRightTime) {
  // Wall x in [5, 5.5]; fly +x at 1 m/s from x = 1. With the ESDF between voxel centres,
  // d(x) = 5.05 - x for centres left of the wall, so d < 0.3 first at x > 4.75: t > 3.75 s.
  const mapping::VoxelMap map =
      testing::make_box_map(Vector3d(0, -1, 1), Vector3d(8, 1, 2), {{{5.0, -1, 1}, {5.5, 1, 2}}});
  const PolyTrajectory traj = line(Vector3d(1.0, 0.05, 1.55), Vector3d(1.0, 0, 0), 6.0);
  const CollisionReport r = check_collision(traj, map);
  ASSERT_TRUE(r.collides);
  EXPECT_EQ(r.kind, CollisionKind::kTooClose);
  EXPECT_GT(r.time_s, 3.75 - 1e-9);
  EXPECT_LE(r.time_s, 3.75 + 0.02 + 1e-9);
  EXPECT_LT(r.distance_m, 0.3);
  EXPECT_NEAR(r.position.x(), 1.0 + r.time_s, 1e-12);
  EXPECT_GT(r.min_distance_m, 0.28);

  // Oracle: trilinear interpolation (written out here) of the brute-force ESDF, first
  // sample below the radius.
  const std::vector<float> esdf = mapping::testing::brute_force_esdf(map);
  auto oracle_distance = [&](const Vector3d& p) {
    const Vector3d g = (p - map.origin_m()) / map.resolution_m() - Vector3d::Constant(0.5);
    const Eigen::Vector3i i0 = g.array().floor().cast<int>();
    const Vector3d f = g - i0.cast<double>();
    double d = 0.0;
    for (int dz = 0; dz < 2; ++dz) {
      for (int dy = 0; dy < 2; ++dy) {
        for (int dx = 0; dx < 2; ++dx) {
          const double w =
              (dx ? f.x() : 1 - f.x()) * (dy ? f.y() : 1 - f.y()) * (dz ? f.z() : 1 - f.z());
          d += w * static_cast<double>(esdf[map.linear_index(i0 + Eigen::Vector3i(dx, dy, dz))]);
        }
      }
    }
    return d;
  };
  double oracle_t = -1.0;
  for (int k = 0; k <= 300; ++k) {
    const double t = k * 0.02;
    if (oracle_distance(traj.sample_at(t).position) < 0.3) {
      oracle_t = t;
      break;
    }
  }
  EXPECT_EQ(r.time_s, oracle_t);

  // Without the radius the first occupied voxel is hit at x = 5.0 (t = 4 s).
  CollisionCheckConfig c;
  c.safety_radius_m = 0.0;
  const CollisionReport occ = check_collision(traj, map, c);
  ASSERT_TRUE(occ.collides);
  EXPECT_EQ(occ.kind, CollisionKind::kOccupied);
  EXPECT_NEAR(occ.time_s, 4.0, 0.02 + 1e-9);

  // Horizon shorter than the time to the wall: clear; from_s shifts the window.
  c = CollisionCheckConfig{};
  c.horizon_s = 3.0;
  EXPECT_FALSE(check_collision(traj, map, c).collides);
  EXPECT_NEAR(check_collision(traj, map, c).checked_until_s, 3.0, 1e-12);
  EXPECT_TRUE(check_collision(traj, map, c, 1.0).collides);
}

TEST(CollisionCheck, OutsideUnknownAndNonFinite) {
  mapping::VoxelMap map = testing::make_box_map(Vector3d(0, -2, 0), Vector3d(8, 2, 3), {});
  // Leaves the box through x = 8 at t = 7 s.
  const PolyTrajectory out = line(Vector3d(1.0, 0, 1.5), Vector3d(1.0, 0, 0), 10.0);
  CollisionCheckConfig c;
  c.horizon_s = 10.0;
  const CollisionReport r = check_collision(out, map, c);
  ASSERT_TRUE(r.collides);
  EXPECT_EQ(r.kind, CollisionKind::kOutsideMap);
  EXPECT_NEAR(r.time_s, 7.0, 0.02 + 1e-9);
  // No obstacle at all: the ESDF reads its saturation distance everywhere.
  EXPECT_EQ(check_collision(line(Vector3d(1, 0, 1.5), Vector3d::Zero(), 1.0), map).min_distance_m,
            map.config().esdf_max_distance_m);

  // Unknown voxels: allowed by default, a collision when configured.
  mapping::VoxelBox unknown;
  unknown.min = map.voxel_of(Vector3d(3.0, -0.5, 1.0));
  unknown.max = map.voxel_of(Vector3d(3.5, 0.5, 2.0));
  map.set_state(unknown, mapping::VoxelState::kUnknown);
  map.update_esdf();
  const PolyTrajectory through = line(Vector3d(1.0, 0, 1.5), Vector3d(1.0, 0, 0), 4.0);
  EXPECT_FALSE(check_collision(through, map).collides);
  c = CollisionCheckConfig{};
  c.unknown_is_collision = true;
  const CollisionReport u = check_collision(through, map, c);
  ASSERT_TRUE(u.collides);
  EXPECT_EQ(u.kind, CollisionKind::kUnknown);
  EXPECT_NEAR(u.time_s, 2.0, 0.02 + 1e-9);

  PolyTrajectory nan = through;
  nan.segments[0].cy = {std::numeric_limits<double>::quiet_NaN()};
  const CollisionReport n = check_collision(nan, map);
  ASSERT_TRUE(n.collides);
  EXPECT_EQ(n.kind, CollisionKind::kNonFinite);
  EXPECT_EQ(n.time_s, 0.0);
  EXPECT_NE(n.describe().find("non-finite"), std::string::npos);
}

}  // namespace
}  // namespace sage::trajectory
