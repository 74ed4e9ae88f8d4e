// Triangle soup that the renderer casts rays against. The scene library converts houses into
// it; tests and benchmarks build it from boxes. Every triangle carries an instance id
// (0 = structure: walls, floors, ceilings) and a category index (for colours, 0 = structure).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace sage::sim::render {

inline constexpr int32_t kStructureInstance = 0;
inline constexpr uint16_t kStructureCategory = 0;

struct TriangleScene {
  std::vector<Eigen::Vector3f> vertices;    // m, world ENU z-up
  std::vector<Eigen::Vector3i> triangles;   // indices into vertices, counter-clockwise seen
                                            // from the side the normal points to
  std::vector<int32_t> triangle_instance;   // per triangle: instance id, 0 = structure
  std::vector<uint16_t> triangle_category;  // per triangle: category index, 0 = structure

  std::size_t num_triangles() const { return triangles.size(); }

  // Appends one triangle (vertices a, b, c, counter-clockwise around its normal).
  void add_triangle(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const Eigen::Vector3f& c,
                    int32_t instance, uint16_t category);

  // Appends an oriented box: 8 vertices, 12 triangles with outward normals.
  // center in m (world), R_world_box a rotation, half_extents in m along the box axes (> 0).
  void add_box(const Eigen::Vector3d& center, const Eigen::Matrix3d& R_world_box,
               const Eigen::Vector3d& half_extents, int32_t instance, uint16_t category);

  // Appends all triangles of `other` (its instance / category ids are kept).
  void append(const TriangleScene& other);

  // Axis-aligned bounds of all vertices (min, max); both zero for an empty scene.
  Eigen::AlignedBox3f bounds() const;

  // Empty string when consistent: per-triangle arrays sized like `triangles`, every index
  // in range, every vertex finite. Otherwise a description of the first problem.
  std::string validation_error() const;
};

}  // namespace sage::sim::render
