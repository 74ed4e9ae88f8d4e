#include "sim/scene/geometry.h"

#include <cmath>

#include <gtest/gtest.h>

namespace sage::sim {
namespace {

constexpr double kEps = 1e-9;

TEST(ThorToEnu, PositionsSwapYAndZ) {
  const Eigen::Vector3d p = thor_to_enu({1.0, 2.0, 3.0});
  EXPECT_NEAR(p.x(), 1.0, kEps);                                // x_enu = x_thor
  EXPECT_NEAR(p.y(), 3.0, kEps);                                // y_enu = z_thor
  EXPECT_NEAR(p.z(), 2.0, kEps);                                // z_enu = y_thor (up)
  const Eigen::Vector3d s = thor_size_to_enu({0.5, 0.9, 0.4});  // Unity x, y(up), z
  EXPECT_NEAR(s.x(), 0.5, kEps);
  EXPECT_NEAR(s.y(), 0.4, kEps);
  EXPECT_NEAR(s.z(), 0.9, kEps);
}

TEST(ThorToEnu, MappingIsAReflectionThatFixesHandedness) {
  // Unity's basis (x right, y up, z forward) is left-handed: the mapped axes satisfy
  // x' x z' = -y' ... i.e. the map has det -1, and the images of Unity's right/forward/up
  // (x, z, y) form the right-handed ENU triple (east, north, up).
  const Eigen::Vector3d ex = thor_to_enu(Eigen::Vector3d::UnitX());
  const Eigen::Vector3d ey = thor_to_enu(Eigen::Vector3d::UnitY());
  const Eigen::Vector3d ez = thor_to_enu(Eigen::Vector3d::UnitZ());
  EXPECT_NEAR(ex.cross(ey).dot(ez), -1.0, kEps);  // orientation flipped
  EXPECT_TRUE(ex.cross(ez).isApprox(ey));         // right x forward = up in ENU
}

TEST(ThorToEnu, UnityYawIsNegatedEnuYaw) {
  // Unity +90 deg about y turns forward (+z) toward right (+x). In ENU: forward = +y
  // (north), right = +x (east), so north -> east: a clockwise turn = ENU yaw -90 deg.
  const Eigen::Matrix3d r = thor_euler_deg_to_enu({0.0, 90.0, 0.0});
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  EXPECT_TRUE((r * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitX(), 1e-12));
  EXPECT_TRUE((r * Eigen::Vector3d::UnitX()).isApprox(-Eigen::Vector3d::UnitY(), 1e-12));
  EXPECT_TRUE((r * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  EXPECT_NEAR(yaw, -M_PI / 2, 1e-12);
  // General: ENU yaw = -Unity yaw.
  const Eigen::Matrix3d r30 = thor_euler_deg_to_enu({0.0, 30.0, 0.0});
  EXPECT_NEAR(std::atan2(r30(1, 0), r30(0, 0)), -M_PI / 6, 1e-12);
}

TEST(ThorToEnu, EulerOrderIsZThenXThenY) {
  // Unity applies z, then x, then y (extrinsic). With x = 90 and y = 90: Unity's +y (up)
  // first goes to +z (forward) under Rx(90), then Ry(90) turns forward to +x (right).
  const Eigen::Matrix3d r = thor_euler_deg_to_enu({90.0, 90.0, 0.0});
  // In ENU: up (+z_enu) -> right (+x_enu).
  EXPECT_TRUE((r * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitX(), 1e-12));
}

TEST(OrientedBox, OverlapAndDistance) {
  const OrientedBox a = OrientedBox::FromMinMax({0, 0, 0}, {1, 1, 1});
  const OrientedBox touching = OrientedBox::FromMinMax({1, 0, 0}, {2, 1, 1});
  const OrientedBox apart = OrientedBox::FromMinMax({1.1, 0, 0}, {2, 1, 1});
  EXPECT_FALSE(overlaps(a, touching, 1e-6));
  EXPECT_FALSE(overlaps(a, apart, 0.0));
  EXPECT_TRUE(overlaps(a, OrientedBox::FromMinMax({0.5, 0.5, 0.5}, {2, 2, 2})));
  // A 45-degree diamond whose corner pokes into the cube but whose AABB-face would not.
  const OrientedBox diamond =
      OrientedBox::FromCenterSizeYaw({1.6, 0.5, 0.5}, {1.0, 1.0, 1.0}, M_PI / 4);
  EXPECT_TRUE(overlaps(a, diamond));  // corner at x = 1.6 - 0.707 = 0.89 < 1
  const OrientedBox diamond2 =
      OrientedBox::FromCenterSizeYaw({1.8, 0.5, 0.5}, {1.0, 1.0, 1.0}, M_PI / 4);
  EXPECT_FALSE(overlaps(a, diamond2));  // corner at 1.09
  EXPECT_NEAR(distance(a, {0.5, 0.5, 0.5}), 0.0, kEps);
  EXPECT_NEAR(distance(a, {2.0, 0.5, 0.5}), 1.0, kEps);
  EXPECT_NEAR(distance(a, {2.0, 2.0, 0.5}), std::sqrt(2.0), kEps);
  EXPECT_NEAR(distance(diamond, {1.6, 0.5 + 0.5 * std::sqrt(2.0) + 0.3, 0.5}), 0.3, 1e-9);
}

TEST(OrientedBox, AabbOfRotatedBox) {
  const OrientedBox b = OrientedBox::FromCenterSizeYaw({1, 2, 3}, {2.0, 1.0, 0.5}, M_PI / 2);
  const AxisAlignedBox a = aabb_of(b);
  EXPECT_TRUE(a.min.isApprox(Eigen::Vector3d(0.5, 1.0, 2.75), 1e-12));
  EXPECT_TRUE(a.max.isApprox(Eigen::Vector3d(1.5, 3.0, 3.25), 1e-12));
}

std::vector<StructurePiece> sorted_by_u(std::vector<StructurePiece> p) {
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) {
    return std::make_pair(a.box.center.x(), a.box.center.z()) <
           std::make_pair(b.box.center.x(), b.box.center.z());
  });
  return p;
}

TEST(BuildWall, DoorSplitsWallIntoTwoColumnsAndAHeader) {
  WallSpec w;
  w.a = {0, 0};
  w.b = {4, 0};
  w.height = 2.5;
  w.thickness = 0.1;
  w.holes.push_back({1.0, 2.0, 0.0, 2.1, WallHole::Kind::kDoor});
  const auto p = sorted_by_u(build_wall(w));
  ASSERT_EQ(p.size(), 3u);
  // Column [0, 1] full height.
  EXPECT_TRUE(p[0].box.center.isApprox(Eigen::Vector3d(0.5, 0, 1.25), 1e-12));
  EXPECT_TRUE(p[0].box.half_extents.isApprox(Eigen::Vector3d(0.5, 0.05, 1.25), 1e-12));
  EXPECT_EQ(p[0].kind, SurfaceKind::kWall);
  // Header [1, 2] x [2.1, 2.5].
  EXPECT_TRUE(p[1].box.center.isApprox(Eigen::Vector3d(1.5, 0, 2.3), 1e-12));
  EXPECT_TRUE(p[1].box.half_extents.isApprox(Eigen::Vector3d(0.5, 0.05, 0.2), 1e-12));
  EXPECT_EQ(p[1].kind, SurfaceKind::kDoorFrame);
  // Column [2, 4].
  EXPECT_TRUE(p[2].box.center.isApprox(Eigen::Vector3d(3.0, 0, 1.25), 1e-12));
  EXPECT_TRUE(p[2].box.half_extents.isApprox(Eigen::Vector3d(1.0, 0.05, 1.25), 1e-12));
}

TEST(BuildWall, WindowGivesSillHeaderAndPane) {
  WallSpec w;
  w.a = {0, 0};
  w.b = {0, 3};  // along +y
  w.height = 2.5;
  w.thickness = 0.1;
  w.holes.push_back({1.0, 2.0, 0.9, 2.1, WallHole::Kind::kWindow});
  const auto p = build_wall(w);
  ASSERT_EQ(p.size(), 5u);
  int panes = 0;
  double solid_volume = 0;
  for (const auto& s : p) {
    const AxisAlignedBox a = aabb_of(s.box);
    EXPECT_NEAR(a.min.x(), s.kind == SurfaceKind::kWindow ? -0.01 : -0.05, 1e-12);
    if (s.kind == SurfaceKind::kWindow) {
      ++panes;
      EXPECT_NEAR(a.min.y(), 1.0, 1e-12);
      EXPECT_NEAR(a.max.y(), 2.0, 1e-12);
      EXPECT_NEAR(a.min.z(), 0.9, 1e-12);
    } else {
      solid_volume += s.box.volume();
    }
  }
  EXPECT_EQ(panes, 1);
  EXPECT_NEAR(solid_volume, 0.1 * (3.0 * 2.5 - 1.0 * 1.2), 1e-9);
}

TEST(BuildWall, OverlappingHolesAreMergedAndClipped) {
  WallSpec w;
  w.a = {0, 0};
  w.b = {4, 0};
  w.height = 2.5;
  w.holes.push_back({1.0, 2.0, 0.0, 2.0, WallHole::Kind::kDoor});
  w.holes.push_back({1.5, 5.0, 0.0, 2.2, WallHole::Kind::kDoor});  // clipped at 4
  const auto p = build_wall(w);
  ASSERT_EQ(p.size(), 2u);  // column [0, 1] + header [1, 4]
}

TEST(Polygon, RectilinearDecomposition) {
  // L shape: 4 x 2 plus 2 x 2 on top of the left half -> area 12.
  const std::vector<Eigen::Vector2d> l = {{0, 0}, {4, 0}, {4, 2}, {2, 2}, {2, 4}, {0, 4}};
  EXPECT_NEAR(polygon_area(l), 12.0, kEps);
  const auto rects = polygon_to_rectangles(l);
  double area = 0;
  for (const auto& [lo, hi] : rects) area += (hi - lo).prod();
  EXPECT_NEAR(area, 12.0, kEps);
  EXPECT_EQ(rects.size(), 2u);
  EXPECT_TRUE(point_in_polygon(l, {1, 3}));
  EXPECT_FALSE(point_in_polygon(l, {3, 3}));
}

}  // namespace
}  // namespace sage::sim
