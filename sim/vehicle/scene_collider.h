// Sphere-vs-scene collision queries for the vehicle model: which box a sphere touches,
// and the first contact of a sphere swept along a segment (no tunnelling).
//
// Primitives: every Scene::structure box and every part of every Scene::objects entry, with
// exact sphere-vs-oriented-box distances, and every triangle of every Scene::meshes entry
// (mesh: scenes), with exact point-triangle distances (a triangle is a surface: no inside).
// A sphere of radius r at p collides when the distance from p to a primitive is
// <= r + kContactTolerance_m (the convention of sim::collides). A uniform xy grid (cell_m)
// over the primitives' world bounds keeps queries local; the result does not depend on the
// cell size.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "components/common/geometry.h"
#include "sim/scene/scene.h"

namespace sage::sim {

// What a sphere touched.
struct CollisionHit {
  SurfaceKind kind = SurfaceKind::kWall;  // kObject for furniture parts
  int32_t instance_id = 0;                // SceneObject::instance_id; 0 for structure
  int32_t structure_index = -1;           // index into Scene::structure; -1 for objects
  int32_t part_index = -1;                // index into SceneObject::parts; -1 for structure
  int32_t mesh_index = -1;                // index into Scene::meshes; -1 for boxes
  int32_t triangle_index = -1;            // index into MeshSurface::triangles; -1 for boxes
};

// First contact of a swept sphere on the segment a -> b.
struct SweptContact {
  double contact_fraction = 0.0;  // first touching point: a + contact_fraction * (b - a)
  double free_fraction = 0.0;     // <= contact_fraction, within tolerance_m of it along the
                                  // segment, and collision-free (0 if a itself collides)
  CollisionHit hit;               // the primitive touched at contact_fraction
};

class SceneCollider {
 public:
  static constexpr double kContactTolerance_m = 1e-9;

  // Copies the boxes and triangles of `scene`; the scene need not outlive the collider.
  explicit SceneCollider(const Scene& scene, double cell_m = 0.5);

  size_t num_boxes() const { return boxes_.size(); }
  size_t num_triangles() const { return triangles_.size(); }

  // The primitive the sphere (p, radius) touches, if any (the nearest one when several do).
  std::optional<CollisionHit> check_sphere(const common::Vec3& p, double radius) const;
  // Distance from p to the nearest box (0 inside) or triangle, looked for up to max_range_m;
  // max_range_m if nothing is closer.
  double distance(const common::Vec3& p, double max_range_m) const;

  // First contact of the sphere moving along a -> b. Conservative advancement with exact
  // distances: steps of max(clearance, min_step_m), so contacts are never skipped while
  // the clearance exceeds min_step_m; below it a grazing contact whose chord is shorter
  // than min_step_m (penetration < min_step_m^2 / (8 radius)) can be missed. A contact is
  // refined by bisection to tolerance_m along the segment. nullopt if the whole segment is
  // free; contact_fraction = 0 if a collides.
  std::optional<SweptContact> sweep(const common::Vec3& a, const common::Vec3& b, double radius,
                                    double min_step_m = 0.01, double tolerance_m = 1e-6) const;

 private:
  struct Box {
    common::Vec3 center;
    common::Mat3 R_box_from_world;
    common::Vec3 half_extents;
    common::Vec3 aabb_min, aabb_max;
    CollisionHit hit;
  };
  struct Triangle {
    common::Vec3 a, b, c;
    common::Vec3 aabb_min, aabb_max;
    CollisionHit hit;
  };
  struct Nearest {
    double distance = 0.0;
    int32_t box = -1;  // primitive index: < boxes_.size() a box, else a triangle
  };

  static double box_distance(const Box& box, const common::Vec3& p);
  double primitive_distance(int32_t i, const common::Vec3& p) const;
  const CollisionHit& primitive_hit(int32_t i) const;
  // Indices (sorted, unique) of primitives whose bounds meet [lo, hi].
  void candidates(const common::Vec3& lo, const common::Vec3& hi, std::vector<int32_t>& out) const;
  Nearest nearest(const std::vector<int32_t>& boxes, const common::Vec3& p) const;

  std::vector<Box> boxes_;
  std::vector<Triangle> triangles_;          // primitive index boxes_.size() + k
  std::vector<std::vector<int32_t>> cells_;  // row-major, ny_ rows of nx_ cells
  common::Vec2 origin_ = common::Vec2::Zero();
  double cell_m_ = 0.5;
  int32_t nx_ = 0, ny_ = 0;
};

}  // namespace sage::sim
