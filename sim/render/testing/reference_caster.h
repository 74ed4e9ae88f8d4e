// Brute-force reference renderer: Möller–Trumbore in double precision against every triangle
// for every pixel. It is the oracle of the Embree renderer's tests and the baseline of its
// benchmarks; it is O(pixels x triangles), so use it on small scenes or few frames.
// Same outputs and conventions as Renderer (depth gate, noise, shading are shared code).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sim/render/camera.h"
#include "sim/render/render_config.h"
#include "sim/render/render_kernels.h"
#include "sim/render/triangle_scene.h"

namespace sage::sim::render {

struct ReferenceHit {
  double t = 0;       // ray parameter (= depth for a z = 1 camera ray)
  uint32_t prim = 0;  // triangle index
};

class ReferenceCaster {
 public:
  // Throws std::invalid_argument on an invalid config or scene.
  ReferenceCaster(const TriangleScene& scene, RendererConfig config);

  // Nearest triangle hit with t >= 0 along origin + t * dir (any dir length), or nullopt.
  std::optional<ReferenceHit> intersect(const Eigen::Vector3d& origin,
                                        const Eigen::Vector3d& dir) const;

  DepthImages render_depth(const PinholeCamera& camera, const Eigen::Isometry3d& T_world_body,
                           uint64_t noise_seed) const;
  ColorImages render_color(const PinholeCamera& camera,
                           const Eigen::Isometry3d& T_world_body) const;
  // Depth and colour of the same camera from one cast per pixel (either output may be null).
  void render(const PinholeCamera& camera, const Eigen::Isometry3d& T_world_body,
              uint64_t noise_seed, DepthImages* depth, ColorImages* color) const;

 private:
  struct Tri {
    Eigen::Vector3d v0, e1, e2;
  };
  RendererConfig config_;
  std::vector<Tri> tris_;
  internal::TriangleTables tables_;
};

}  // namespace sage::sim::render
