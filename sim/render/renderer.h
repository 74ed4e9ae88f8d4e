// Embree 3 ray-casting renderer of the simulator: depth (16UC1 mm + 32FC1 m), shaded RGB and
// instance-id images of a static TriangleScene for a body pose T_world_body.
//
// Depth is the optical-frame z of the nearest surface (not the ray length). Rays carry the
// camera-frame direction ((u - cx) / fx, (v - cy) / fy, 1), so the hit parameter t is the
// depth itself and the far plane is t = max_range_m. See camera.h for the conventions.
//
// Thread safety: the const render methods may be called concurrently from several threads.
#pragma once

#include <cstdint>
#include <memory>

#include <Eigen/Geometry>

#include "sim/render/camera.h"
#include "sim/render/render_config.h"
#include "sim/render/triangle_scene.h"

namespace sage::sim::render {

class Renderer {
 public:
  // Builds the acceleration structure (a copy of the geometry; `scene` may be discarded).
  // Throws std::invalid_argument on an invalid config or scene, std::runtime_error on an
  // Embree failure.
  Renderer(const TriangleScene& scene, RendererConfig config);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;
  Renderer(Renderer&&) noexcept;  // a moved-from Renderer may only be destroyed or assigned
  Renderer& operator=(Renderer&&) noexcept;

  const RendererConfig& config() const;

  // `noise_seed` selects the noise / dropout pattern (ignored when both are disabled): the
  // same seed, pose and camera give the same image. Throws std::invalid_argument on an
  // invalid camera.
  DepthImages render_depth(const PinholeCamera& camera, const Eigen::Isometry3d& T_world_body,
                           uint64_t noise_seed) const;
  // As above, into caller-owned images (reshaped as needed; no allocation once sized).
  void render_depth(const PinholeCamera& camera, const Eigen::Isometry3d& T_world_body,
                    uint64_t noise_seed, DepthImages* out) const;

  ColorImages render_color(const PinholeCamera& camera,
                           const Eigen::Isometry3d& T_world_body) const;
  void render_color(const PinholeCamera& camera, const Eigen::Isometry3d& T_world_body,
                    ColorImages* out) const;

  // Depth from rig.depth, colour + instance from rig.color.
  RigImages render_rig(const CameraRig& rig, const Eigen::Isometry3d& T_world_body,
                       uint64_t noise_seed) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sage::sim::render
