#include "sim/render/testing/reference_caster.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace sage::sim::render {

ReferenceCaster::ReferenceCaster(const TriangleScene& scene, RendererConfig config)
    : config_(std::move(config)) {
  if (const auto errors = config_.validate(); !errors.empty()) {
    throw std::invalid_argument("invalid RendererConfig: " + errors.front());
  }
  if (const auto err = scene.validation_error(); !err.empty()) {
    throw std::invalid_argument("invalid TriangleScene: " + err);
  }
  tris_.reserve(scene.triangles.size());
  for (const auto& t : scene.triangles) {
    const Eigen::Vector3d a = scene.vertices[static_cast<std::size_t>(t[0])].cast<double>();
    const Eigen::Vector3d b = scene.vertices[static_cast<std::size_t>(t[1])].cast<double>();
    const Eigen::Vector3d c = scene.vertices[static_cast<std::size_t>(t[2])].cast<double>();
    tris_.push_back({a, b - a, c - a});
  }
  tables_ = internal::build_tables(scene, config_);
}

std::optional<ReferenceHit> ReferenceCaster::intersect(const Eigen::Vector3d& origin,
                                                       const Eigen::Vector3d& dir) const {
  double best_t = std::numeric_limits<double>::infinity();
  uint32_t best_prim = internal::kNoPrim;
  for (std::size_t i = 0; i < tris_.size(); ++i) {
    const Tri& tri = tris_[i];
    const Eigen::Vector3d p = dir.cross(tri.e2);
    const double det = tri.e1.dot(p);
    if (std::abs(det) < 1e-14) continue;  // parallel (or degenerate triangle)
    const double inv_det = 1.0 / det;
    const Eigen::Vector3d s = origin - tri.v0;
    const double bu = s.dot(p) * inv_det;
    if (bu < 0.0 || bu > 1.0) continue;
    const Eigen::Vector3d q = s.cross(tri.e1);
    const double bv = dir.dot(q) * inv_det;
    if (bv < 0.0 || bu + bv > 1.0) continue;
    const double t = tri.e2.dot(q) * inv_det;
    if (t >= 0.0 && t < best_t) {
      best_t = t;
      best_prim = static_cast<uint32_t>(i);
    }
  }
  if (best_prim == internal::kNoPrim) return std::nullopt;
  return ReferenceHit{best_t, best_prim};
}

void ReferenceCaster::render(const PinholeCamera& camera, const Eigen::Isometry3d& T_world_body,
                             uint64_t noise_seed, DepthImages* depth, ColorImages* color) const {
  internal::check_camera(camera);
  if (depth != nullptr) internal::prepare_depth(camera, depth);
  if (color != nullptr) internal::prepare_color(camera, color);
  const internal::CameraFrame frame = internal::make_camera_frame(camera, T_world_body);
  DepthImages unused_depth;
  ColorImages unused_color;
  const internal::DepthWriter depth_writer(camera, config_, noise_seed,
                                           depth != nullptr ? depth : &unused_depth);
  const internal::ColorWriter color_writer(camera, config_, tables_,
                                           color != nullptr ? color : &unused_color);
  internal::parallel_tiles(
      camera.width, camera.height, config_.tile_size_px, config_.threads,
      [&](int x0, int y0, int x1, int y1) {
        for (int v = y0; v < y1; ++v) {
          for (int u = x0; u < x1; ++u) {
            const Eigen::Vector3d d = frame.direction(u, v);
            const auto hit = intersect(frame.t_world_camera, d);
            const double t = hit ? hit->t : std::numeric_limits<double>::infinity();
            if (depth != nullptr) depth_writer.write(u, v, t);
            if (color != nullptr) {
              color_writer.write(u, v, hit ? hit->prim : internal::kNoPrim, t, d);
            }
          }
        }
      });
}

DepthImages ReferenceCaster::render_depth(const PinholeCamera& camera,
                                          const Eigen::Isometry3d& T_world_body,
                                          uint64_t noise_seed) const {
  DepthImages out;
  render(camera, T_world_body, noise_seed, &out, nullptr);
  return out;
}

ColorImages ReferenceCaster::render_color(const PinholeCamera& camera,
                                          const Eigen::Isometry3d& T_world_body) const {
  ColorImages out;
  render(camera, T_world_body, 0, nullptr, &out);
  return out;
}

}  // namespace sage::sim::render
