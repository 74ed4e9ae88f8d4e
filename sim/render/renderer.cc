#include "sim/render/renderer.h"

#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include <embree3/rtcore.h>

#include "sim/render/render_kernels.h"

namespace sage::sim::render {

namespace {

constexpr unsigned kInvalidGeometry = std::numeric_limits<unsigned>::max();

std::string join_errors(const char* what, const std::vector<std::string>& errors) {
  std::string msg = what;
  for (const auto& e : errors) msg += " " + e + ";";
  return msg;
}

void check_device(RTCDevice device, const char* where) {
  const RTCError err = rtcGetDeviceError(device);
  if (err != RTC_ERROR_NONE) {
    throw std::runtime_error(std::string("Embree error ") + std::to_string(static_cast<int>(err)) +
                             " in " + where);
  }
}

}  // namespace

struct Renderer::Impl {
  RendererConfig config;
  internal::TriangleTables tables;
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;

  ~Impl() {
    if (scene != nullptr) rtcReleaseScene(scene);
    if (device != nullptr) rtcReleaseDevice(device);
  }

  // Casts the rays of pixels [x0, x1) x [y0, y1) and calls on_hit(u, v, prim, t, dir_world)
  // for each (prim = kNoPrim and t = +inf on a miss).
  template <typename OnHit>
  void cast_tile(const internal::CameraFrame& frame, float tfar, int x0, int y0, int x1, int y1,
                 const OnHit& on_hit) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    const auto org = frame.t_world_camera.cast<float>().eval();
    if (config.use_ray_packets) {
      for (int by = y0; by < y1; by += 4) {
        for (int bx = x0; bx < x1; bx += 4) {
          RTCRayHit16 rh;
          alignas(64) int valid[16];  // Embree requires the mask aligned like the packet
          Eigen::Vector3d dirs[16];
          for (int lane = 0; lane < 16; ++lane) {
            const int u = bx + (lane & 3);
            const int v = by + (lane >> 2);
            const bool in = u < x1 && v < y1;
            valid[lane] = in ? -1 : 0;
            const Eigen::Vector3d d = in ? frame.direction(u, v) : frame.R_world_camera.col(2);
            dirs[lane] = d;
            rh.ray.org_x[lane] = org.x();
            rh.ray.org_y[lane] = org.y();
            rh.ray.org_z[lane] = org.z();
            rh.ray.dir_x[lane] = static_cast<float>(d.x());
            rh.ray.dir_y[lane] = static_cast<float>(d.y());
            rh.ray.dir_z[lane] = static_cast<float>(d.z());
            rh.ray.tnear[lane] = 0.0F;
            rh.ray.tfar[lane] = tfar;
            rh.ray.time[lane] = 0.0F;
            rh.ray.mask[lane] = 0xFFFFFFFFU;
            rh.ray.id[lane] = static_cast<unsigned>(lane);
            rh.ray.flags[lane] = 0;
            rh.hit.geomID[lane] = kInvalidGeometry;
            rh.hit.instID[0][lane] = kInvalidGeometry;
          }
          rtcIntersect16(valid, scene, &context, &rh);
          for (int lane = 0; lane < 16; ++lane) {
            if (valid[lane] == 0) continue;
            const bool hit = rh.hit.geomID[lane] != kInvalidGeometry;
            on_hit(bx + (lane & 3), by + (lane >> 2), hit ? rh.hit.primID[lane] : internal::kNoPrim,
                   hit ? static_cast<double>(rh.ray.tfar[lane])
                       : std::numeric_limits<double>::infinity(),
                   dirs[lane]);
          }
        }
      }
      return;
    }
    for (int v = y0; v < y1; ++v) {
      for (int u = x0; u < x1; ++u) {
        const Eigen::Vector3d d = frame.direction(u, v);
        RTCRayHit rh;
        rh.ray.org_x = org.x();
        rh.ray.org_y = org.y();
        rh.ray.org_z = org.z();
        rh.ray.dir_x = static_cast<float>(d.x());
        rh.ray.dir_y = static_cast<float>(d.y());
        rh.ray.dir_z = static_cast<float>(d.z());
        rh.ray.tnear = 0.0F;
        rh.ray.tfar = tfar;
        rh.ray.time = 0.0F;
        rh.ray.mask = 0xFFFFFFFFU;
        rh.ray.id = 0;
        rh.ray.flags = 0;
        rh.hit.geomID = kInvalidGeometry;
        rh.hit.instID[0] = kInvalidGeometry;
        rtcIntersect1(scene, &context, &rh);
        const bool hit = rh.hit.geomID != kInvalidGeometry;
        on_hit(u, v, hit ? rh.hit.primID : internal::kNoPrim,
               hit ? static_cast<double>(rh.ray.tfar) : std::numeric_limits<double>::infinity(), d);
      }
    }
  }
};

Renderer::Renderer(const TriangleScene& scene, RendererConfig config)
    : impl_(std::make_unique<Impl>()) {
  if (const auto errors = config.validate(); !errors.empty()) {
    throw std::invalid_argument(join_errors("invalid RendererConfig:", errors));
  }
  if (const auto err = scene.validation_error(); !err.empty()) {
    throw std::invalid_argument("invalid TriangleScene: " + err);
  }
  impl_->config = std::move(config);
  impl_->tables = internal::build_tables(scene, impl_->config);

  const std::string device_config = "threads=" + std::to_string(impl_->config.threads);
  impl_->device = rtcNewDevice(device_config.c_str());
  if (impl_->device == nullptr) throw std::runtime_error("rtcNewDevice failed");
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);  // watertight at shared edges
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  if (!scene.triangles.empty()) {
    RTCGeometry geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_HIGH);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                           RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                           scene.vertices.size()));
    auto* ib = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                3 * sizeof(unsigned), scene.triangles.size()));
    check_device(impl_->device, "rtcSetNewGeometryBuffer");
    for (std::size_t i = 0; i < scene.vertices.size(); ++i) {
      std::memcpy(vb + 3 * i, scene.vertices[i].data(), 3 * sizeof(float));
    }
    for (std::size_t i = 0; i < scene.triangles.size(); ++i) {
      for (int k = 0; k < 3; ++k)
        ib[3 * i + static_cast<std::size_t>(k)] = static_cast<unsigned>(scene.triangles[i][k]);
    }
    rtcCommitGeometry(geom);
    rtcAttachGeometry(impl_->scene, geom);
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(impl_->scene);
  check_device(impl_->device, "rtcCommitScene");
}

Renderer::~Renderer() = default;
Renderer::Renderer(Renderer&&) noexcept = default;
Renderer& Renderer::operator=(Renderer&&) noexcept = default;

const RendererConfig& Renderer::config() const { return impl_->config; }

void Renderer::render_depth(const PinholeCamera& camera, const Eigen::Isometry3d& T_world_body,
                            uint64_t noise_seed, DepthImages* out) const {
  internal::check_camera(camera);
  internal::prepare_depth(camera, out);
  const internal::CameraFrame frame = internal::make_camera_frame(camera, T_world_body);
  const internal::DepthWriter writer(camera, impl_->config, noise_seed, out);
  // Slightly beyond max range so that float rounding cannot drop a surface at exactly
  // max_range_m; the writer applies the exact gate.
  const auto tfar = static_cast<float>(camera.max_range_m * (1.0 + 1e-6));
  const auto on_hit = [&writer](int u, int v, uint32_t /*prim*/, double t,
                                const Eigen::Vector3d& /*dir*/) { writer.write(u, v, t); };
  internal::parallel_tiles(camera.width, camera.height, impl_->config.tile_size_px,
                           impl_->config.threads, [&](int x0, int y0, int x1, int y1) {
                             impl_->cast_tile(frame, tfar, x0, y0, x1, y1, on_hit);
                           });
}

DepthImages Renderer::render_depth(const PinholeCamera& camera,
                                   const Eigen::Isometry3d& T_world_body,
                                   uint64_t noise_seed) const {
  DepthImages out;
  render_depth(camera, T_world_body, noise_seed, &out);
  return out;
}

void Renderer::render_color(const PinholeCamera& camera, const Eigen::Isometry3d& T_world_body,
                            ColorImages* out) const {
  internal::check_camera(camera);
  internal::prepare_color(camera, out);
  const internal::CameraFrame frame = internal::make_camera_frame(camera, T_world_body);
  const internal::ColorWriter writer(camera, impl_->config, impl_->tables, out);
  const auto tfar = static_cast<float>(camera.max_range_m * (1.0 + 1e-6));
  const auto on_hit = [&writer](int u, int v, uint32_t prim, double t, const Eigen::Vector3d& dir) {
    writer.write(u, v, prim, t, dir);
  };
  internal::parallel_tiles(camera.width, camera.height, impl_->config.tile_size_px,
                           impl_->config.threads, [&](int x0, int y0, int x1, int y1) {
                             impl_->cast_tile(frame, tfar, x0, y0, x1, y1, on_hit);
                           });
}

ColorImages Renderer::render_color(const PinholeCamera& camera,
                                   const Eigen::Isometry3d& T_world_body) const {
  ColorImages out;
  render_color(camera, T_world_body, &out);
  return out;
}

RigImages Renderer::render_rig(const CameraRig& rig, const Eigen::Isometry3d& T_world_body,
                               uint64_t noise_seed) const {
  RigImages out;
  render_depth(rig.depth, T_world_body, noise_seed, &out.depth);
  render_color(rig.color, T_world_body, &out.color);
  return out;
}

}  // namespace sage::sim::render
