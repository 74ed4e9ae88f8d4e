#include "sim/render/render_kernels.h"

#include <algorithm>
#include <atomic>
#include <stdexcept>
#include <thread>

namespace sage::sim::render::internal {

namespace {

std::array<float, 3> to_float(const std::array<uint8_t, 3>& c) {
  return {static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2])};
}

// Stable, well-separated colour per category: golden-ratio hue steps, fixed s / v.
std::array<float, 3> generated_color(uint16_t category) {
  const double h = std::fmod(0.13 + 0.6180339887498949 * category, 1.0) * 6.0;
  const double s = 0.6;
  const double v = 0.9;
  const int sector = static_cast<int>(h);
  const double f = h - sector;
  const double p = v * (1.0 - s);
  const double q = v * (1.0 - s * f);
  const double t = v * (1.0 - s * (1.0 - f));
  double r = v, g = t, b = p;
  switch (sector) {
    case 0:
      r = v;
      g = t;
      b = p;
      break;
    case 1:
      r = q;
      g = v;
      b = p;
      break;
    case 2:
      r = p;
      g = v;
      b = t;
      break;
    case 3:
      r = p;
      g = q;
      b = v;
      break;
    case 4:
      r = t;
      g = p;
      b = v;
      break;
    default:
      r = v;
      g = p;
      b = q;
      break;
  }
  return {static_cast<float>(255.0 * r), static_cast<float>(255.0 * g),
          static_cast<float>(255.0 * b)};
}

constexpr std::array<float, 3> kWall = {205.0F, 200.0F, 190.0F};
constexpr std::array<float, 3> kFloor = {150.0F, 115.0F, 80.0F};
constexpr std::array<float, 3> kCeiling = {235.0F, 235.0F, 235.0F};

}  // namespace

const std::array<float, kNormalTableBins + 1>& normal_quantile_table() {
  static const std::array<float, kNormalTableBins + 1> table = [] {
    std::array<float, kNormalTableBins + 1> t{};
    const double p_min = 0.5 / kNormalTableBins;
    for (int k = 0; k <= kNormalTableBins; ++k) {
      const double p = std::clamp(static_cast<double>(k) / kNormalTableBins, p_min, 1.0 - p_min);
      // Bisection on the normal CDF 0.5 erfc(-x / sqrt(2)).
      double lo = -10.0, hi = 10.0;
      for (int it = 0; it < 80; ++it) {
        const double mid = 0.5 * (lo + hi);
        (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
      }
      t[static_cast<std::size_t>(k)] = static_cast<float>(0.5 * (lo + hi));
    }
    return t;
  }();
  return table;
}

TriangleTables build_tables(const TriangleScene& scene, const RendererConfig& config) {
  TriangleTables t;
  const std::size_t n = scene.triangles.size();
  t.unit_normal.resize(n);
  t.albedo.resize(n);
  t.instance = scene.triangle_instance;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3i& tri = scene.triangles[i];
    const Eigen::Vector3f& a = scene.vertices[static_cast<std::size_t>(tri[0])];
    const Eigen::Vector3f& b = scene.vertices[static_cast<std::size_t>(tri[1])];
    const Eigen::Vector3f& c = scene.vertices[static_cast<std::size_t>(tri[2])];
    Eigen::Vector3f normal = (b - a).cross(c - a);
    const float len = normal.norm();
    normal = len > 0.0F ? Eigen::Vector3f(normal / len) : Eigen::Vector3f::UnitZ();
    t.unit_normal[i] = normal;
    const uint16_t cat = scene.triangle_category[i];
    if (cat < config.category_rgb.size()) {
      t.albedo[i] = to_float(config.category_rgb[cat]);
    } else if (cat == kStructureCategory) {
      t.albedo[i] = normal.z() > 0.7F ? kFloor : (normal.z() < -0.7F ? kCeiling : kWall);
    } else {
      t.albedo[i] = generated_color(cat);
    }
  }
  return t;
}

CameraFrame make_camera_frame(const PinholeCamera& camera, const Eigen::Isometry3d& T_world_body) {
  const Eigen::Isometry3d T_world_camera = T_world_body * camera.T_body_camera;
  CameraFrame f;
  f.R_world_camera = T_world_camera.linear();
  f.t_world_camera = T_world_camera.translation();
  f.x_of_u.resize(static_cast<std::size_t>(camera.width));
  f.y_of_v.resize(static_cast<std::size_t>(camera.height));
  for (int u = 0; u < camera.width; ++u) {
    f.x_of_u[static_cast<std::size_t>(u)] = (u - camera.cx) / camera.fx;
  }
  for (int v = 0; v < camera.height; ++v) {
    f.y_of_v[static_cast<std::size_t>(v)] = (v - camera.cy) / camera.fy;
  }
  return f;
}

void parallel_tiles(int width, int height, int tile, int threads,
                    const std::function<void(int, int, int, int)>& fn) {
  const int tiles_x = (width + tile - 1) / tile;
  const int tiles_y = (height + tile - 1) / tile;
  const int num_tiles = tiles_x * tiles_y;
  std::atomic<int> next{0};
  auto worker = [&]() {
    for (int i = next.fetch_add(1, std::memory_order_relaxed); i < num_tiles;
         i = next.fetch_add(1, std::memory_order_relaxed)) {
      const int x0 = (i % tiles_x) * tile;
      const int y0 = (i / tiles_x) * tile;
      fn(x0, y0, std::min(x0 + tile, width), std::min(y0 + tile, height));
    }
  };
  const int helpers = std::min(threads, num_tiles) - 1;
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(std::max(helpers, 0)));
  for (int i = 0; i < helpers; ++i) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
}

void prepare_depth(const PinholeCamera& camera, DepthImages* out) {
  reshape_image(&out->depth_mm, camera.width, camera.height, "16UC1");
  reshape_image(&out->depth_m, camera.width, camera.height, "32FC1");
}

void prepare_color(const PinholeCamera& camera, ColorImages* out) {
  reshape_image(&out->rgb, camera.width, camera.height, "rgb8");
  reshape_image(&out->instance, camera.width, camera.height, "32SC1");
}

void check_camera(const PinholeCamera& camera) {
  const auto errors = camera.validate();
  if (errors.empty()) return;
  std::string msg = "invalid PinholeCamera:";
  for (const auto& e : errors) msg += " " + e + ";";
  throw std::invalid_argument(msg);
}

}  // namespace sage::sim::render::internal
