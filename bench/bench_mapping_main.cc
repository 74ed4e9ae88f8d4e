// sage-bench-mapping (`./sage bench mapping`): depth-frame integration of SAGE's VoxelMap
// against OctoMap's OcTree::insertPointCloud on the same frames, poses and resolution, in
// the same run, one thread each.
//
// Frames: with the simulator built, 640x480 depth (EPEE camera, fx = fy = 320) rendered
// along the scripted tour of the scene (--scene, default builtin:apartment), N frames evenly
// spaced in time over the tour; otherwise (or with --scene analytic) the analytic box room
// of reference_voxel_map.h. Each method integrates the frames in order into one growing map
// over the scene's task box. Timings are thread CPU time per call (the machine is shared:
// CPU time does not count waiting for a core); the wall-clock p50 is in the note.
//   SAGE:    VoxelMap::integrate_depth at stride 1 and 4 (depth decoding, ray set-up and
//            back-projection included), update_esdf after each stride-4 frame, and the
//            stride-1 integration without early ray termination (full traversal) for
//            reference.
//   OctoMap: insertPointCloud(cloud, camera origin, max_range = 5.0) with the points SAGE's
//            rays end at (back-projection not timed); at stride 1 on an evenly spaced subset
//            of the frames (--octomap-stride1-frames) because it is slow; SAGE's figure for
//            that ratio is taken over the same frames.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <iostream>
#include <numeric>
#include <optional>
#include <string>
#include <vector>

#include <octomap/OcTree.h>

#include "components/common/args.h"
#include "components/common/bench_report.h"
#include "components/common/frames.h"
#include "components/common/image.h"
#include "components/mapping/testing/reference_voxel_map.h"
#include "components/mapping/voxel_map.h"

#ifdef SAGE_BENCH_MAPPING_WITH_SIM
#include "sim/core/depth_tour.h"
#endif

namespace sage::mapping {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

constexpr const char* kHelp = R"(sage-bench-mapping: SAGE voxel map vs OctoMap insertPointCloud

usage: sage-bench-mapping [--frames N] [--scene SPEC] [--octomap-stride1-frames M]
                          [--out FILE.json]

  --frames N                  depth frames along the tour (default 30)
  --scene SPEC                simulator scene (default builtin:apartment), or 'analytic'
                              for the analytic box room (always used without the simulator)
  --octomap-stride1-frames M  frames OctoMap integrates at stride 1, evenly spaced
                              (default: all; 0 skips OctoMap at stride 1)
  --out FILE.json             also write the BenchReport JSON
)";

struct Frame {
  common::Image depth;  // 32FC1
  Isometry3d T_world_camera;
};

struct Workload {
  std::string description;
  common::PinholeIntrinsics K;
  VoxelMapConfig map;
  std::vector<Frame> frames;
};

double cpu_now_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

double wall_now_ms() {
  return std::chrono::duration<double, std::milli>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

struct Timing {
  std::vector<double> cpu_ms;
  std::vector<double> wall_ms;
  void add(double cpu, double wall) {
    cpu_ms.push_back(cpu);
    wall_ms.push_back(wall);
  }
};

double p50(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double mean(const std::vector<double>& v) {
  return v.empty() ? 0.0 : std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

std::vector<double> subset(const std::vector<double>& v, const std::vector<size_t>& idx) {
  std::vector<double> out;
  for (size_t i : idx) out.push_back(v[i]);
  return out;
}

std::string fmt(double v, int digits = 2) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

// FALCON: 0.1 m voxels, 0.2 m if the task box exceeds 4000 m^3.
VoxelMapConfig map_config(const Vector3d& lo, const Vector3d& hi) {
  VoxelMapConfig c;
  c.box_min_m = lo;
  c.box_max_m = hi;
  c.resolution_m = (hi - lo).prod() > 4000.0 ? 0.2 : 0.1;
  return c;
}

common::PinholeIntrinsics epee_K() {
  common::PinholeIntrinsics K;
  K.width = 640;
  K.height = 480;
  K.fx = K.fy = 320.0;
  K.cx = 319.5;
  K.cy = 239.5;
  return K;
}

Workload analytic_workload(int n) {
  Workload w;
  w.description = "analytic 12 x 8 x 3 m room with two boxes";
  w.K = epee_K();
  testing::Scene scene;
  scene.room = testing::Box{Vector3d(-6.0, -4.0, 0.0), Vector3d(6.0, 4.0, 3.0)};
  scene.solids.push_back(testing::Box{Vector3d(1.0, -1.0, 0.0), Vector3d(2.0, 1.5, 1.5)});
  scene.solids.push_back(testing::Box{Vector3d(-3.0, 2.0, 0.0), Vector3d(-2.0, 3.0, 3.0)});
  w.map = map_config(Vector3d(-6.5, -4.5, -0.2), Vector3d(6.5, 4.5, 3.2));
  for (int i = 0; i < n; ++i) {
    // A loop around the room's centre, turning twice per lap.
    const double a = 2.0 * common::kPi * i / n;
    Isometry3d T = Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(2.0 * a + 0.3, Vector3d::UnitZ()).toRotationMatrix() *
                 common::R_body_from_optical();
    T.translation() = Vector3d(-4.0 * std::cos(a), 2.5 * std::sin(a), 1.2);
    w.frames.push_back(Frame{testing::render_depth(scene, w.K, T), T});
  }
  return w;
}

#ifdef SAGE_BENCH_MAPPING_WITH_SIM
common::Result<Workload> sim_workload(const std::string& spec, int n) {
  sim::DepthTourOptions opt;
  opt.frames = n;
  opt.progress = [](int i, int total) {
    std::cout << "  rendered frame " << i << "/" << total << "\r" << std::flush;
  };
  auto tour = sim::render_depth_tour(spec, opt);
  if (!tour.ok()) return tour.error();
  std::cout << "\n";
  Workload w;
  w.description = tour->description;
  w.K = tour->K;
  w.map = map_config(tour->task_box_min_m, tour->task_box_max_m);
  for (auto& f : tour->frames) w.frames.push_back(Frame{std::move(f.depth), f.T_world_camera});
  return w;
}
#endif

// Points the rays of the used pixels end at (world frame), as OctoMap takes them.
octomap::Pointcloud cloud_of(const Frame& f, const common::PinholeIntrinsics& K, int stride) {
  octomap::Pointcloud cloud;
  for (int v = 0; v < K.height; v += stride) {
    for (int u = 0; u < K.width; u += stride) {
      const float z = f.depth.at<float>(static_cast<uint32_t>(u), static_cast<uint32_t>(v));
      if (!std::isfinite(z) || z <= 0.0f) continue;
      const Vector3d p = f.T_world_camera * K.unproject(u, v, static_cast<double>(z));
      cloud.push_back(static_cast<float>(p.x()), static_cast<float>(p.y()),
                      static_cast<float>(p.z()));
    }
  }
  return cloud;
}

struct SageRun {
  Timing integrate;
  Timing esdf;
  double known_m3 = 0.0;
};

SageRun run_sage(const Workload& w, int stride, bool early, bool with_esdf) {
  VoxelMapConfig c = w.map;
  c.pixel_stride = stride;
  c.early_ray_termination = early;
  VoxelMap map = std::move(VoxelMap::create(c)).value();
  SageRun r;
  for (const Frame& f : w.frames) {
    const double c0 = cpu_now_ms();
    const double w0 = wall_now_ms();
    auto box = map.integrate_depth(f.depth, w.K, f.T_world_camera);
    r.integrate.add(cpu_now_ms() - c0, wall_now_ms() - w0);
    if (!box.ok()) throw std::runtime_error(box.error().message);
    if (with_esdf) {
      const double c1 = cpu_now_ms();
      const double w1 = wall_now_ms();
      map.update_esdf();
      r.esdf.add(cpu_now_ms() - c1, wall_now_ms() - w1);
    }
  }
  r.known_m3 = map.explored_m3();
  return r;
}

Timing run_octomap(const Workload& w, int stride, const std::vector<size_t>& frames,
                   double max_range_m) {
  octomap::OcTree tree(w.map.resolution_m);
  Timing t;
  for (size_t i : frames) {
    const Frame& f = w.frames[i];
    const octomap::Pointcloud cloud = cloud_of(f, w.K, stride);
    const Vector3d o = f.T_world_camera.translation();
    const octomap::point3d origin(static_cast<float>(o.x()), static_cast<float>(o.y()),
                                  static_cast<float>(o.z()));
    const double c0 = cpu_now_ms();
    const double w0 = wall_now_ms();
    tree.insertPointCloud(cloud, origin, max_range_m);
    t.add(cpu_now_ms() - c0, wall_now_ms() - w0);
    std::cout << "  OctoMap stride " << stride << ": frame " << t.cpu_ms.size() << "/"
              << frames.size() << "\r" << std::flush;
  }
  std::cout << "\n";
  return t;
}

int run(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  int n_frames = 30;
  int octo1_frames = -1;  // all
  std::string scene = "builtin:apartment";
  std::string out;
  for (common::ArgCursor a(args); a.next();) {
    if (a.is_help()) {
      std::cout << kHelp;
      return 0;
    } else if (a.is("--frames")) {
      n_frames = std::stoi(a.value());
    } else if (a.is("--scene")) {
      scene = a.value();
    } else if (a.is("--octomap-stride1-frames")) {
      octo1_frames = std::stoi(a.value());
    } else if (a.is("--out")) {
      out = a.value();
    } else {
      a.unknown();
    }
  }
  if (n_frames < 1 || n_frames > 10000) throw std::invalid_argument("--frames must be 1..10000");
  if (octo1_frames < -1) throw std::invalid_argument("--octomap-stride1-frames must be >= 0");

  Workload w;
#ifdef SAGE_BENCH_MAPPING_WITH_SIM
  if (scene == "analytic") {
    w = analytic_workload(n_frames);
  } else {
    std::cout << "rendering " << n_frames << " frames of " << scene << "\n";
    auto r = sim_workload(scene, n_frames);
    if (!r.ok()) throw std::runtime_error("scene '" + scene + "': " + r.error().message);
    w = std::move(r).value();
  }
#else
  if (scene != "analytic" && scene != "builtin:apartment") {
    throw std::invalid_argument("built without the simulator: only --scene analytic");
  }
  std::cout << "built without the simulator: using the analytic room\n";
  w = analytic_workload(n_frames);
#endif
  const VoxelMap probe = std::move(VoxelMap::create(w.map)).value();
  std::cout << "workload: " << w.description << "; map " << probe.dims().x() << "x"
            << probe.dims().y() << "x" << probe.dims().z() << " at " << w.map.resolution_m
            << " m\n";

  std::cout << "SAGE stride 1\n";
  const SageRun s1 = run_sage(w, 1, true, false);
  std::cout << "SAGE stride 4 (+ ESDF)\n";
  const SageRun s4 = run_sage(w, 4, true, true);
  std::cout << "SAGE stride 1, full traversal\n";
  const SageRun s1_full = run_sage(w, 1, false, false);

  std::vector<size_t> all(w.frames.size());
  std::iota(all.begin(), all.end(), 0);
  std::vector<size_t> sub;
  const size_t m = octo1_frames < 0 ? w.frames.size()
                                    : std::min(static_cast<size_t>(octo1_frames), w.frames.size());
  for (size_t k = 0; k < m; ++k) sub.push_back(k * w.frames.size() / m + w.frames.size() / (2 * m));
  const double max_range = w.map.max_ray_length_m;
  std::cout << "OctoMap stride 4\n";
  const Timing o4 = run_octomap(w, 4, all, max_range);
  std::cout << "OctoMap stride 1 (" << sub.size() << " of " << w.frames.size() << " frames)\n";
  const Timing o1 = run_octomap(w, 1, sub, max_range);

  common::BenchReport report("mapping");
  const std::string where = w.description + "; " + fmt(w.map.resolution_m) + " m voxels";
  auto add = [&](const std::string& name, const std::vector<double>& v, double value,
                 const std::vector<double>& wall, std::optional<std::string> base_name,
                 std::optional<double> base, const std::string& note) {
    common::BenchResult r;
    r.name = name;
    r.value = value;
    r.unit = "ms";
    r.better = common::Better::kLower;
    r.baseline_name = base_name;
    r.baseline_value = base;
    r.note =
        note + " (" + std::to_string(v.size()) + " frames, wall p50 " + fmt(p50(wall)) + " ms)";
    report.add(std::move(r));
  };
  const std::string octo_note =
      "OctoMap: insertPointCloud, max_range 5 m: longer rays are cut at 5 m and only clear "
      "free space, as SAGE clips them";
  const std::vector<size_t>& s1_frames = sub.empty() ? all : sub;  // frames OctoMap did
  const std::vector<double> s1_cpu = subset(s1.integrate.cpu_ms, s1_frames);
  const std::vector<double> s1_wall = subset(s1.integrate.wall_ms, s1_frames);
  const std::optional<std::string> octo1 =
      sub.empty() ? std::nullopt : std::optional<std::string>("octomap");
  add("integrate_stride1_p50", s1_cpu, p50(s1_cpu), s1_wall, octo1,
      sub.empty() ? std::nullopt : std::optional(p50(o1.cpu_ms)),
      "640x480, every pixel; OctoMap's frames");
  add("integrate_stride1_mean", s1_cpu, mean(s1_cpu), s1_wall, octo1,
      sub.empty() ? std::nullopt : std::optional(mean(o1.cpu_ms)), octo_note);
  add("integrate_stride1_p50_all", s1.integrate.cpu_ms, p50(s1.integrate.cpu_ms),
      s1.integrate.wall_ms, "full_traversal", p50(s1_full.integrate.cpu_ms),
      "all frames; baseline: SAGE without early ray termination");
  add("integrate_stride4_p50", s4.integrate.cpu_ms, p50(s4.integrate.cpu_ms), s4.integrate.wall_ms,
      "octomap", p50(o4.cpu_ms), "FALCON's skip_pixel 4");
  add("integrate_stride4_mean", s4.integrate.cpu_ms, mean(s4.integrate.cpu_ms),
      s4.integrate.wall_ms, "octomap", mean(o4.cpu_ms),
      "the first frame also builds the ray cache and per-frame buffers");
  add("esdf_update_p50", s4.esdf.cpu_ms, p50(s4.esdf.cpu_ms), s4.esdf.wall_ms, std::nullopt,
      std::nullopt, "update_esdf() after each stride-4 frame, exact within the update box");
  add("esdf_update_mean", s4.esdf.cpu_ms, mean(s4.esdf.cpu_ms), s4.esdf.wall_ms, std::nullopt,
      std::nullopt, "");
  report.add(common::BenchResult{"known_volume_stride1", s1.known_m3, "m3", common::Better::kHigher,
                                 "full_traversal", s1_full.known_m3,
                                 "explored volume after all frames; early termination keeps "
                                 "all but this fraction"});
  report.add(common::BenchResult{"known_volume_stride4", s4.known_m3, "m3", common::Better::kHigher,
                                 std::nullopt, std::nullopt, where});
  std::cout << "\n" << where << "; times are thread CPU ms per frame, one thread\n";
  report.print_table(std::cout);
  if (!out.empty()) {
    report.write_json(out);
    std::cout << "wrote " << out << "\n";
  }
  return 0;
}

}  // namespace
}  // namespace sage::mapping

int main(int argc, char** argv) {
  try {
    return sage::mapping::run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "sage-bench-mapping: " << e.what() << "\n";
    return 1;
  }
}
