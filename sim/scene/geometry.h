// Box geometry used by the scene loaders: overlap / distance tests, walls with holes,
// rectilinear polygon -> rectangles, and the ProcTHOR (Unity) -> ENU frame mapping.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "sim/scene/scene.h"

namespace sage::sim {

// ---- Frame mapping ProcTHOR (Unity: x right, y up, z forward; left-handed) -> ENU. ----
// p_enu = P * p_thor with P = [[1,0,0],[0,0,1],[0,1,0]] (det -1: a reflection, which is what
// turns the left-handed frame into a right-handed one). A rotation R_thor (Unity euler
// applied z, then x, then y: R = Ry * Rx * Rz, numerically the usual right-handed matrices)
// becomes R_enu = P * R_thor * P (a proper rotation). A Unity yaw of +a about y is an ENU
// yaw of -a about z. Box sizes: ENU box axes (x, y, z) = thor asset axes (x, z, y).
Eigen::Vector3d thor_to_enu(const Eigen::Vector3d& p_thor);
Eigen::Matrix3d thor_euler_deg_to_enu(const Eigen::Vector3d& euler_deg_thor);
Eigen::Vector3d thor_size_to_enu(const Eigen::Vector3d& size_thor);

// ---- Box tests. ----
// World-axis-aligned bounds of a box.
AxisAlignedBox aabb_of(const OrientedBox& box);
AxisAlignedBox aabb_of(const std::vector<OrientedBox>& boxes);
// Smallest oriented box with axes R containing all `boxes`.
OrientedBox bounding_box(const std::vector<OrientedBox>& boxes, const Eigen::Matrix3d& R);
// Euclidean distance from p to the box (0 inside).
double distance(const OrientedBox& box, const Eigen::Vector3d& p);
// Separating-axis test. Boxes shrunk by `tolerance` (m) on every side first, so touching
// boxes (or overlaps up to 2*tolerance) do not count.
bool overlaps(const OrientedBox& a, const OrientedBox& b, double tolerance = 1e-6);

// ---- Triangles (mesh scenes). ----
// Closest point of triangle (a, b, c) to p (Ericson, Real-Time Collision Detection 5.1.5;
// exact, degenerate triangles handled as segments/points).
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c);
// Euclidean distance from p to the triangle.
double distance_to_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                            const Eigen::Vector3d& b, const Eigen::Vector3d& c);
// Triangle vs axis-aligned box overlap (Akenine-Moeller separating-axis test; exact up to
// floating point). The box is grown by `tolerance` (m) on every side (conservative).
bool triangle_overlaps_box(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                           const Eigen::Vector3d& c, const Eigen::Vector3d& box_center,
                           const Eigen::Vector3d& box_half, double tolerance = 1e-9);
// Axis-aligned bounds of every vertex of every mesh (AxisAlignedBox{} if there is none).
AxisAlignedBox aabb_of(const std::vector<MeshSurface>& meshes);

// ---- Walls. ----
struct WallHole {
  double u0 = 0.0, u1 = 0.0;  // m along the wall from its start point a
  double v0 = 0.0, v1 = 0.0;  // m above the wall bottom
  enum class Kind { kDoor, kWindow, kClosedDoor } kind = Kind::kDoor;
};
struct WallSpec {
  Eigen::Vector2d a = Eigen::Vector2d::Zero(), b = Eigen::Vector2d::Zero();  // centre line
  double z0 = 0.0;                                                           // bottom (m)
  double height = 2.7;                                                       // m
  double thickness = 0.1;  // m, centred on the line
  std::vector<WallHole> holes;
};
struct StructurePiece {
  OrientedBox box;
  SurfaceKind kind;
};
// Cuts the holes (clipped to the wall, overlapping holes merged) and returns the solid
// pieces: full-height columns between holes, a sill below and a header above each hole
// (header kind kDoorFrame for doors, kWall for windows), plus panes for windows (kWindow,
// thickness pane_thickness) and leaves for closed doors (kDoor).
std::vector<StructurePiece> build_wall(const WallSpec& wall, double pane_thickness = 0.02);

// ---- Polygons. ----
double polygon_area(const std::vector<Eigen::Vector2d>& poly);  // signed, CCW positive
bool point_in_polygon(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p);
// Decomposes a polygon into axis-aligned rectangles (min, max) on the grid of its vertex
// coordinates: exact for rectilinear polygons (ProcTHOR and generated floor plans); for
// others, cells whose centre is inside are kept (approximation).
std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> polygon_to_rectangles(
    const std::vector<Eigen::Vector2d>& poly);

// Appends floor (top at z = 0, thickness `slab`) and ceiling (bottom at `ceiling`) boxes for
// a room polygon.
void add_floor_and_ceiling(const std::vector<Eigen::Vector2d>& poly, double ceiling, double slab,
                           std::vector<StructurePiece>& out);

}  // namespace sage::sim
