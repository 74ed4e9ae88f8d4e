#include "sim/vehicle/scene_collider.h"

#include <cmath>
#include <cstdint>

#include <gtest/gtest.h>

#include "sim/scene/mesh_loader.h"

namespace sage::sim {
namespace {

using common::Vec3;

// One 0.1 m wall: x in [3, 3.1], y in [-5, 5], z in [0, 3].
Scene wall_scene() {
  Scene s;
  s.structure.push_back(OrientedBox::FromMinMax({3.0, -5.0, 0.0}, {3.1, 5.0, 3.0}));
  s.structure_kind.push_back(SurfaceKind::kWall);
  return s;
}

TEST(SceneCollider, EmptySceneNeverCollides) {
  const SceneCollider c(Scene{});
  EXPECT_EQ(c.num_boxes(), 0u);
  EXPECT_FALSE(c.check_sphere(Vec3::Zero(), 1.0));
  EXPECT_FALSE(c.sweep(Vec3::Zero(), Vec3(100, 0, 0), 1.0));
  EXPECT_EQ(c.distance(Vec3::Zero(), 2.0), 2.0);
}

TEST(SceneCollider, SphereAgainstWall) {
  const SceneCollider c(wall_scene());
  EXPECT_FALSE(c.check_sphere(Vec3(2.85 - 1e-6, 0, 1), 0.15));
  const auto touch = c.check_sphere(Vec3(2.85, 0, 1), 0.15);  // touching counts
  ASSERT_TRUE(touch);
  EXPECT_EQ(touch->kind, SurfaceKind::kWall);
  EXPECT_EQ(touch->structure_index, 0);
  EXPECT_EQ(touch->instance_id, 0);
  EXPECT_TRUE(c.check_sphere(Vec3(3.05, 0, 1), 0.15));  // inside
  EXPECT_FALSE(c.check_sphere(Vec3(3.3, 0, 1), 0.15));
  EXPECT_NEAR(c.distance(Vec3(2.0, 0, 1), 5.0), 1.0, 1e-15);
  EXPECT_NEAR(c.distance(Vec3(2.0, 0, 1), 0.5), 0.5, 1e-15);
  // Beyond the wall's end, the distance to its edge.
  EXPECT_NEAR(c.distance(Vec3(3.05, 5.3, 1), 5.0), 0.3, 1e-12);
}

TEST(SceneCollider, RotatedObjectPartReportsInstance) {
  Scene s;
  SceneObject o;
  o.instance_id = 7;
  o.category = "Chair";
  o.parts.push_back(OrientedBox::FromCenterSizeYaw({0, 0, 1}, {1, 1, 1}, common::kPi / 4));
  o.bounds = o.parts[0];
  s.objects.push_back(o);
  const SceneCollider c(s);
  // The corner of the 45-deg box is at x = sqrt(0.5).
  const double gap = 1.0 - std::sqrt(0.5);
  EXPECT_NEAR(c.distance(Vec3(1, 0, 1), 2.0), gap, 1e-12);
  const auto hit = c.check_sphere(Vec3(1, 0, 1), gap + 1e-6);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->kind, SurfaceKind::kObject);
  EXPECT_EQ(hit->instance_id, 7);
  EXPECT_EQ(hit->part_index, 0);
  EXPECT_EQ(hit->structure_index, -1);
  EXPECT_FALSE(c.check_sphere(Vec3(1, 0, 1), gap - 1e-6));
}

TEST(SceneCollider, SweepFindsContactThatEndpointsMiss) {
  const SceneCollider c(wall_scene());
  const Vec3 a(2.0, 0, 1), b(4.5, 0, 1);
  ASSERT_FALSE(c.check_sphere(a, 0.15));
  ASSERT_FALSE(c.check_sphere(b, 0.15));  // a point test would tunnel
  const auto hit = c.sweep(a, b, 0.15);
  ASSERT_TRUE(hit);
  const double expected = (2.85 - 2.0) / 2.5;
  EXPECT_NEAR(hit->contact_fraction, expected, 1e-6 / 2.5);
  EXPECT_LE(hit->free_fraction, hit->contact_fraction);
  EXPECT_GE(hit->free_fraction, hit->contact_fraction - 1e-6 / 2.5 - 1e-15);
  EXPECT_FALSE(c.check_sphere(a + hit->free_fraction * (b - a), 0.15));
  EXPECT_EQ(hit->hit.kind, SurfaceKind::kWall);
  // The reverse direction meets the other face.
  const auto back = c.sweep(b, a, 0.15);
  ASSERT_TRUE(back);
  EXPECT_NEAR((b + back->contact_fraction * (a - b)).x(), 3.25, 1e-6);
  // Starting in contact: fraction 0.
  const auto inside = c.sweep(Vec3(3.0, 0, 1), b, 0.15);
  ASSERT_TRUE(inside);
  EXPECT_EQ(inside->contact_fraction, 0.0);
  EXPECT_EQ(inside->free_fraction, 0.0);
}

TEST(SceneCollider, GrazingSweepTerminatesWithoutContact) {
  const SceneCollider c(wall_scene());
  // Parallel to the wall, 1 mm of clearance, over 10 m.
  EXPECT_FALSE(c.sweep(Vec3(2.849, -5, 1), Vec3(2.849, 5, 1), 0.15));
  // Zero-length segments are a point test.
  EXPECT_FALSE(c.sweep(Vec3(2.0, 0, 1), Vec3(2.0, 0, 1), 0.15));
  EXPECT_TRUE(c.sweep(Vec3(2.9, 0, 1), Vec3(2.9, 0, 1), 0.15));
}

// Oracle: the brute-force sim::collides of the scene library, on a built-in house.
TEST(SceneCollider, AgreesWithBruteForceOnBuiltinHouse) {
  const auto scene = load_scene("builtin:apartment");
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  const SceneCollider c(scene.value());
  const AxisAlignedBox& box = scene->task_box;
  uint64_t state = 12345;
  auto uniform = [&state]() {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) * (1.0 / 9007199254740992.0);
  };
  int hits = 0;
  for (int i = 0; i < 3000; ++i) {
    const Vec3 p(box.min.x() + uniform() * (box.max.x() - box.min.x()),
                 box.min.y() + uniform() * (box.max.y() - box.min.y()),
                 box.min.z() + uniform() * (box.max.z() - box.min.z()));
    const bool expected = collides(scene.value(), p, 0.15);
    ASSERT_EQ(c.check_sphere(p, 0.15).has_value(), expected) << common::to_string(p);
    hits += expected ? 1 : 0;
  }
  EXPECT_GT(hits, 100);
  EXPECT_LT(hits, 2900);
}

// Mesh scene: a zero-thickness room [0, 4] x [0, 4] x [0, 2.5] (structure) and a mesh
// object [1, 1.5] x [2, 2.4] x [0, 0.9] (instance 7).
Scene mesh_room() {
  Scene s;
  s.meshes.push_back(box_surface_mesh({OrientedBox::FromMinMax({0, 0, 0}, {4, 4, 2.5})}));
  s.meshes.push_back(box_surface_mesh({OrientedBox::FromMinMax({1, 2, 0}, {1.5, 2.4, 0.9})}, 7,
                                      SurfaceKind::kObject));
  SceneObject chair;
  chair.instance_id = 7;
  chair.category = "Chair";
  chair.bounds = OrientedBox::FromMinMax({1, 2, 0}, {1.5, 2.4, 0.9});
  s.objects.push_back(chair);
  return s;
}

TEST(SceneCollider, MeshTrianglesDistanceCheckAndSweep) {
  const Scene s = mesh_room();
  const SceneCollider c(s);
  EXPECT_EQ(c.num_boxes(), 0u);
  EXPECT_EQ(c.num_triangles(), 24u);
  // Distance to the wall triangles x = 4 (interior side) and to the chair.
  EXPECT_NEAR(c.distance(Vec3(3.3, 1.0, 1.2), 2.0), 0.7, 1e-12);
  EXPECT_NEAR(c.distance(Vec3(1.25, 1.5, 0.5), 2.0), 0.5, 1e-12);
  EXPECT_NEAR(c.distance(Vec3(2.5, 1.5, 0.3), 5.0), 0.3, 1e-12);  // floor
  const auto hit = c.check_sphere(Vec3(3.8, 1.0, 1.2), 0.25);
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->instance_id, 0);
  EXPECT_EQ(hit->mesh_index, 0);
  EXPECT_GE(hit->triangle_index, 0);
  EXPECT_EQ(hit->kind, SurfaceKind::kWall);
  EXPECT_FALSE(c.check_sphere(Vec3(3.8, 1.0, 1.2), 0.19).has_value());
  const auto chair = c.check_sphere(Vec3(1.25, 1.9, 0.5), 0.15);
  ASSERT_TRUE(chair.has_value());
  EXPECT_EQ(chair->instance_id, 7);
  EXPECT_EQ(chair->kind, SurfaceKind::kObject);
  // Sweep along +x into the wall: first contact when the sphere surface reaches x = 4.
  const auto contact = c.sweep(Vec3(2.0, 1.0, 1.2), Vec3(5.0, 1.0, 1.2), 0.2);
  ASSERT_TRUE(contact.has_value());
  EXPECT_NEAR(2.0 + 3.0 * contact->contact_fraction, 3.8, 1e-5);
  EXPECT_EQ(contact->hit.mesh_index, 0);
  EXPECT_FALSE(c.sweep(Vec3(2.0, 1.0, 1.2), Vec3(3.0, 3.0, 1.2), 0.2).has_value());
  // Brute force agrees.
  EXPECT_TRUE(collides(s, {3.8, 1.0, 1.2}, 0.2));
  EXPECT_FALSE(collides(s, {3.7, 1.0, 1.2}, 0.2));
}

}  // namespace
}  // namespace sage::sim
