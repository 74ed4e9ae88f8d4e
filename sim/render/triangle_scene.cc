#include "sim/render/triangle_scene.h"

#include <array>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace sage::sim::render {

void TriangleScene::add_triangle(const Eigen::Vector3f& a, const Eigen::Vector3f& b,
                                 const Eigen::Vector3f& c, int32_t instance, uint16_t category) {
  const int base = static_cast<int>(vertices.size());
  vertices.push_back(a);
  vertices.push_back(b);
  vertices.push_back(c);
  triangles.emplace_back(base, base + 1, base + 2);
  triangle_instance.push_back(instance);
  triangle_category.push_back(category);
}

void TriangleScene::add_box(const Eigen::Vector3d& center, const Eigen::Matrix3d& R_world_box,
                            const Eigen::Vector3d& half_extents, int32_t instance,
                            uint16_t category) {
  if (!(half_extents.array() > 0.0).all() || !half_extents.allFinite() || !center.allFinite()) {
    throw std::invalid_argument("TriangleScene::add_box: half extents must be finite and > 0");
  }
  const int base = static_cast<int>(vertices.size());
  // Corner i has sign bit 0 -> x, bit 1 -> y, bit 2 -> z (set = +half extent).
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d local((i & 1) ? half_extents.x() : -half_extents.x(),
                                (i & 2) ? half_extents.y() : -half_extents.y(),
                                (i & 4) ? half_extents.z() : -half_extents.z());
    vertices.push_back((center + R_world_box * local).cast<float>());
  }
  // Each face as a quad (a, b, c, d) of corner indices going around the face.
  static constexpr std::array<std::array<int, 4>, 6> kFaces = {{
      {0, 2, 6, 4},  // -x
      {1, 5, 7, 3},  // +x
      {0, 4, 5, 1},  // -y
      {2, 3, 7, 6},  // +y
      {0, 1, 3, 2},  // -z
      {4, 6, 7, 5},  // +z
  }};
  const Eigen::Vector3f c_world = center.cast<float>();
  for (const auto& f : kFaces) {
    const std::array<int, 6> tri = {f[0], f[1], f[2], f[0], f[2], f[3]};
    for (int t = 0; t < 2; ++t) {
      const int a = base + tri[3 * t];
      int b = base + tri[3 * t + 1];
      int c = base + tri[3 * t + 2];
      // Orient outward whatever the handedness of R_world_box: the normal must point away
      // from the box centre (the triangle lies on a face, so its centroid is off-centre).
      const Eigen::Vector3f& va = vertices[a];
      const Eigen::Vector3f n = (vertices[b] - va).cross(vertices[c] - va);
      const Eigen::Vector3f centroid = (va + vertices[b] + vertices[c]) / 3.0F;
      if (n.dot(centroid - c_world) < 0.0F) std::swap(b, c);
      triangles.emplace_back(a, b, c);
      triangle_instance.push_back(instance);
      triangle_category.push_back(category);
    }
  }
}

void TriangleScene::append(const TriangleScene& other) {
  const int base = static_cast<int>(vertices.size());
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  for (const auto& t : other.triangles) triangles.push_back(t + Eigen::Vector3i::Constant(base));
  triangle_instance.insert(triangle_instance.end(), other.triangle_instance.begin(),
                           other.triangle_instance.end());
  triangle_category.insert(triangle_category.end(), other.triangle_category.begin(),
                           other.triangle_category.end());
}

Eigen::AlignedBox3f TriangleScene::bounds() const {
  if (vertices.empty())
    return Eigen::AlignedBox3f(Eigen::Vector3f::Zero(), Eigen::Vector3f::Zero());
  Eigen::AlignedBox3f box;
  for (const auto& v : vertices) box.extend(v);
  return box;
}

std::string TriangleScene::validation_error() const {
  if (triangle_instance.size() != triangles.size()) {
    return "triangle_instance has " + std::to_string(triangle_instance.size()) + " entries for " +
           std::to_string(triangles.size()) + " triangles";
  }
  if (triangle_category.size() != triangles.size()) {
    return "triangle_category has " + std::to_string(triangle_category.size()) + " entries for " +
           std::to_string(triangles.size()) + " triangles";
  }
  const auto n = static_cast<int64_t>(vertices.size());
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      if (triangles[i][k] < 0 || triangles[i][k] >= n) {
        return "triangle " + std::to_string(i) + " has vertex index " +
               std::to_string(triangles[i][k]) + " out of range [0, " + std::to_string(n) + ")";
      }
    }
  }
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    if (!vertices[i].allFinite()) return "vertex " + std::to_string(i) + " is not finite";
  }
  return {};
}

}  // namespace sage::sim::render
