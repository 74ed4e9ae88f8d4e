// Internal: per-pixel work shared by the Embree renderer and the brute-force reference, so
// that both differ only in how they find the nearest triangle. Not part of the public API.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sim/render/camera.h"
#include "sim/render/render_config.h"
#include "sim/render/triangle_scene.h"

namespace sage::sim::render::internal {

inline constexpr uint32_t kNoPrim = std::numeric_limits<uint32_t>::max();

// Per-triangle data looked up by primitive id after a hit.
struct TriangleTables {
  std::vector<Eigen::Vector3f> unit_normal;  // world, outward (from the winding)
  std::vector<int32_t> instance;
  std::vector<std::array<float, 3>> albedo;  // 0..255 per channel
};
TriangleTables build_tables(const TriangleScene& scene, const RendererConfig& config);

// Camera pose in the world plus per-column / per-row ray components (camera frame, z = 1).
struct CameraFrame {
  Eigen::Matrix3d R_world_camera;
  Eigen::Vector3d t_world_camera;
  std::vector<double> x_of_u;  // (u - cx) / fx
  std::vector<double> y_of_v;  // (v - cy) / fy
  // World direction of the ray through (u, v); its optical-frame z component is 1, so the
  // ray parameter t of a hit equals the hit's depth.
  Eigen::Vector3d direction(int u, int v) const {
    return R_world_camera.col(0) * x_of_u[static_cast<std::size_t>(u)] +
           R_world_camera.col(1) * y_of_v[static_cast<std::size_t>(v)] + R_world_camera.col(2);
  }
};
CameraFrame make_camera_frame(const PinholeCamera& camera, const Eigen::Isometry3d& T_world_body);

// Runs fn(x0, y0, x1, y1) over tiles [x0, x1) x [y0, y1) covering width x height, on `threads`
// threads (the caller plus threads - 1 std::threads), tiles handed out dynamically.
void parallel_tiles(int width, int height, int tile, int threads,
                    const std::function<void(int, int, int, int)>& fn);

// Counter-based RNG: a pure function of (seed, pixel index, stream).
inline uint64_t mix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}
// Uniform in (0, 1).
inline double uniform01(uint64_t bits) {
  return (static_cast<double>(bits >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

// Standard normal deviate from 64 random bits by an interpolated inverse-CDF table (4096
// bins; the tails are cut at +-3.67 sigma, i.e. beyond probability 1 / 8192 per side).
// Several times cheaper than Box-Muller (log + sqrt + cos), which dominated a noisy frame.
inline constexpr int kNormalTableBins = 4096;
const std::array<float, kNormalTableBins + 1>& normal_quantile_table();
inline double standard_normal(uint64_t bits) {
  static const std::array<float, kNormalTableBins + 1>& table = normal_quantile_table();
  const auto u = static_cast<uint32_t>(bits >> 40);  // 24 bits
  const uint32_t i = u >> 12;                        // bin, 0..4095
  const double frac = static_cast<double>(u & 4095U) * (1.0 / 4096.0);
  const double a = static_cast<double>(table[i]);
  return a + frac * (static_cast<double>(table[i + 1]) - a);
}

// Writes depth pixels (16UC1 mm + 32FC1 m) including the range gate and the noise model.
class DepthWriter {
 public:
  DepthWriter(const PinholeCamera& camera, const RendererConfig& config, uint64_t seed,
              DepthImages* out)
      : min_m_(camera.min_range_m),
        max_m_(camera.max_range_m),
        sigma_1m_(config.noise_sigma_m_at_1m),
        dropout_(config.dropout_probability),
        seed_(seed),
        width_(camera.width),
        mm_(out->depth_mm.data.data()),
        m_(out->depth_m.data.data()) {}

  // z: depth of the nearest hit in m (any value outside the range, e.g. +inf, = no return).
  void write(int u, int v, double z) const {
    const std::size_t idx = static_cast<std::size_t>(v) * static_cast<std::size_t>(width_) +
                            static_cast<std::size_t>(u);
    uint16_t mm = 0;
    float m = std::numeric_limits<float>::quiet_NaN();
    if (z >= min_m_ && z <= max_m_) {
      bool keep = true;
      if (sigma_1m_ > 0.0 || dropout_ > 0.0) {
        const uint64_t base = mix64(seed_ ^ mix64(idx));
        if (dropout_ > 0.0 && uniform01(mix64(base + 1)) < dropout_) keep = false;
        if (keep && sigma_1m_ > 0.0) {
          z += sigma_1m_ * z * z * standard_normal(mix64(base + 2));
        }
      }
      if (keep && z > 0.0) {
        const double mm_d = std::round(z * 1000.0);
        mm = mm_d >= 65535.0 ? uint16_t{65535} : static_cast<uint16_t>(mm_d);
        if (mm != 0) m = static_cast<float>(z);
      }
    }
    std::memcpy(mm_ + idx * 2, &mm, 2);
    std::memcpy(m_ + idx * 4, &m, 4);
  }

 private:
  double min_m_, max_m_, sigma_1m_, dropout_;
  uint64_t seed_;
  int width_;
  uint8_t* mm_;
  uint8_t* m_;
};

// Writes colour (rgb8) and instance (32SC1) pixels.
class ColorWriter {
 public:
  ColorWriter(const PinholeCamera& camera, const RendererConfig& config,
              const TriangleTables& tables, ColorImages* out)
      : min_m_(camera.min_range_m),
        max_m_(camera.max_range_m),
        ambient_(config.ambient),
        attenuation_(config.attenuation_per_m),
        background_(config.background_rgb),
        tables_(tables),
        width_(camera.width),
        rgb_(out->rgb.data.data()),
        instance_(out->instance.data.data()) {}

  // prim: hit triangle or kNoPrim; z: its depth in m; dir_world: the ray direction (z = 1 in
  // the optical frame, not normalised).
  void write(int u, int v, uint32_t prim, double z, const Eigen::Vector3d& dir_world) const {
    const std::size_t idx = static_cast<std::size_t>(v) * static_cast<std::size_t>(width_) +
                            static_cast<std::size_t>(u);
    uint8_t* rgb = rgb_ + idx * 3;
    int32_t id = kNoHitInstance;
    if (prim != kNoPrim && z >= min_m_ && z <= max_m_) {
      id = tables_.instance[prim];
      const double len = dir_world.norm();
      const double cos_theta =
          std::abs(tables_.unit_normal[prim].cast<double>().dot(dir_world)) / len;
      const double brightness =
          (ambient_ + (1.0 - ambient_) * cos_theta) / (1.0 + attenuation_ * z * len);
      const auto& a = tables_.albedo[prim];
      for (int c = 0; c < 3; ++c) {
        const double value = static_cast<double>(a[static_cast<std::size_t>(c)]) * brightness;
        rgb[c] = static_cast<uint8_t>(value >= 255.0 ? 255.0 : value + 0.5);
      }
    } else {
      rgb[0] = background_[0];
      rgb[1] = background_[1];
      rgb[2] = background_[2];
    }
    std::memcpy(instance_ + idx * 4, &id, 4);
  }

 private:
  double min_m_, max_m_, ambient_, attenuation_;
  std::array<uint8_t, 3> background_;
  const TriangleTables& tables_;
  int width_;
  uint8_t* rgb_;
  uint8_t* instance_;
};

// Shapes the output images for `camera` (reusing storage).
void prepare_depth(const PinholeCamera& camera, DepthImages* out);
void prepare_color(const PinholeCamera& camera, ColorImages* out);

// Throws std::invalid_argument listing the camera's problems, if any.
void check_camera(const PinholeCamera& camera);

}  // namespace sage::sim::render::internal
