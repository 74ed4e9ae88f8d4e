// Microbenchmarks of the frontier update: FrontierMap::update() after one 640x480 depth frame
// (stride 4) on an analytic box room, against the from-scratch baseline (a new FrontierMap
// rebuilt from the whole map, FALCON-style recomputation) on the same map states.
// Args: {scene (see Fixture), refresh_kept_viewpoints 0/1}. Every timed iteration first
// integrates a new frame (untimed), so iteration n of both benchmarks sees the same map.
#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>

#include "components/common/frames.h"
#include "components/mapping/testing/reference_voxel_map.h"
#include "components/mapping/voxel_map.h"
#include "components/planning/frontiers.h"

namespace sage::planning {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

constexpr int kTimedFrames = 30;

// Scene 0: a 12 x 8 x 3 m room with three boxes, task box 13 x 9 x 3.4 m, 3 warm-up frames.
// Scene 1: a 28 x 28 x 3 m hall with a 6 x 6 grid of pillars, task box 30 x 30 x 3.4 m, a
// lawnmower path; 60 warm-up frames so that many frontiers exist away from the camera.
struct Fixture {
  common::PinholeIntrinsics K;
  std::vector<Isometry3d> poses;
  std::vector<common::Image> frames;
  mapping::VoxelMapConfig map_cfg;
  int warmup = 0;

  explicit Fixture(int scene_id) {
    K.width = 640;
    K.height = 480;
    K.fx = K.fy = 320.0;  // EPEE camera
    K.cx = 319.5;
    K.cy = 239.5;
    mapping::testing::Scene scene;
    if (scene_id == 0) {
      scene.room = mapping::testing::Box{Vector3d(-6.0, -4.0, 0.0), Vector3d(6.0, 4.0, 3.0)};
      scene.solids.push_back(
          mapping::testing::Box{Vector3d(1.0, -1.0, 0.0), Vector3d(2.0, 1.5, 1.5)});
      scene.solids.push_back(
          mapping::testing::Box{Vector3d(-3.0, 2.0, 0.0), Vector3d(-2.0, 3.0, 3.0)});
      scene.solids.push_back(
          mapping::testing::Box{Vector3d(3.5, -3.0, 0.0), Vector3d(4.5, -2.0, 2.0)});
      map_cfg.box_min_m = Vector3d(-6.5, -4.5, -0.2);
      map_cfg.box_max_m = Vector3d(6.5, 4.5, 3.2);
      warmup = 3;
      // A slow loop through the room, turning 25 deg per frame.
      const int n = warmup + kTimedFrames;
      for (int i = 0; i < n; ++i) {
        const double s = static_cast<double>(i) / n;
        add_pose(Vector3d(-4.0 + 7.0 * s, -2.0 + 3.0 * std::sin(6.28 * s), 1.2), 0.44 * i,
                 0.1 * std::sin(i));
      }
    } else {
      scene.room = mapping::testing::Box{Vector3d(-14.0, -14.0, 0.0), Vector3d(14.0, 14.0, 3.0)};
      for (int a = 0; a < 6; ++a) {
        for (int b = 0; b < 6; ++b) {
          const Vector3d c(-10.0 + 4.0 * a, -10.0 + 4.0 * b, 0.0);
          scene.solids.push_back(mapping::testing::Box{c - Vector3d(0.5, 0.5, 0.0),
                                                       c + Vector3d(0.5, 0.5, 2.0 + 0.2 * b)});
        }
      }
      map_cfg.box_min_m = Vector3d(-15.0, -15.0, -0.2);
      map_cfg.box_max_m = Vector3d(15.0, 15.0, 3.2);
      warmup = 60;
      // Lawnmower rows along x at y = -12, -8, ..., looking around (+-60 deg sweep).
      const int n = warmup + kTimedFrames;
      for (int i = 0; i < n; ++i) {
        const int row = i / 15;
        const double s = (i % 15) / 14.0;
        const double x = (row % 2 == 0) ? -12.0 + 24.0 * s : 12.0 - 24.0 * s;
        const double heading = (row % 2 == 0) ? 0.0 : 3.14159;
        add_pose(Vector3d(x, -12.0 + 2.0 * row, 1.3), heading + 1.05 * std::sin(1.3 * i), 0.0);
      }
    }
    for (const Isometry3d& T : poses) frames.push_back(mapping::testing::render_depth(scene, K, T));
  }

  void add_pose(const Vector3d& p, double yaw, double pitch) {
    Isometry3d T = Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix() *
                 Eigen::AngleAxisd(pitch, Vector3d::UnitY()).toRotationMatrix() *
                 common::R_body_from_optical();
    T.translation() = p;
    poses.push_back(T);
  }
};

const Fixture& fixture(int64_t scene) {
  static const Fixture f0(0);
  if (scene == 0) return f0;
  static const Fixture f1(1);
  return f1;
}

void BM_FrontierUpdateAfterOneFrame(benchmark::State& state) {
  const Fixture& f = fixture(state.range(0));
  mapping::VoxelMap map = std::move(mapping::VoxelMap::create(f.map_cfg)).value();
  FrontierConfig cfg;
  cfg.refresh_kept_viewpoints = state.range(1) != 0;
  FrontierMap fm = std::move(FrontierMap::create(cfg, map)).value();
  for (int i = 0; i < f.warmup; ++i) {
    auto box =
        map.integrate_depth(f.frames[static_cast<size_t>(i)], f.K, f.poses[static_cast<size_t>(i)]);
    map.update_esdf();
    (void)fm.update(map, box.value());
  }
  size_t i = static_cast<size_t>(f.warmup);
  double scanned = 0, created = 0, evals = 0, frontiers = 0, unchanged = 0, changed = 0;
  for (auto _ : state) {
    state.PauseTiming();
    auto box = map.integrate_depth(f.frames[i % f.frames.size()], f.K, f.poses[i % f.poses.size()]);
    map.update_esdf();
    state.ResumeTiming();
    auto r = fm.update(map, box.value());
    benchmark::DoNotOptimize(r);
    scanned += static_cast<double>(r->state_changed_voxels);
    created += static_cast<double>(r->clusters_created);
    unchanged += static_cast<double>(r->clusters_regrown_unchanged);
    changed += static_cast<double>(r->changed.size());
    evals += static_cast<double>(r->viewpoint_evaluations);
    frontiers += static_cast<double>(r->frontier_count);
    ++i;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["state_changed"] = scanned / n;
  state.counters["clusters_created"] = created / n;
  state.counters["regrown_unchanged"] = unchanged / n;
  state.counters["changed_ids"] = changed / n;
  state.counters["viewpoint_evals"] = evals / n;
  state.counters["frontiers"] = frontiers / n;
}
BENCHMARK(BM_FrontierUpdateAfterOneFrame)
    ->Args({0, 0})
    ->Args({0, 1})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Iterations(kTimedFrames)
    ->Unit(benchmark::kMillisecond);

void BM_FrontierFromScratch(benchmark::State& state) {
  const Fixture& f = fixture(state.range(0));
  mapping::VoxelMap map = std::move(mapping::VoxelMap::create(f.map_cfg)).value();
  FrontierConfig cfg;
  cfg.refresh_kept_viewpoints = state.range(1) != 0;
  for (int i = 0; i < f.warmup; ++i) {
    (void)map.integrate_depth(f.frames[static_cast<size_t>(i)], f.K,
                              f.poses[static_cast<size_t>(i)]);
  }
  map.update_esdf();
  size_t i = static_cast<size_t>(f.warmup);
  double evals = 0, frontiers = 0;
  for (auto _ : state) {
    state.PauseTiming();
    (void)map.integrate_depth(f.frames[i % f.frames.size()], f.K, f.poses[i % f.poses.size()]);
    map.update_esdf();
    state.ResumeTiming();
    FrontierMap fm = std::move(FrontierMap::create(cfg, map)).value();
    auto r = fm.rebuild(map);
    benchmark::DoNotOptimize(r);
    evals += static_cast<double>(r->viewpoint_evaluations);
    frontiers += static_cast<double>(r->frontier_count);
    ++i;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["viewpoint_evals"] = evals / n;
  state.counters["frontiers"] = frontiers / n;
}
BENCHMARK(BM_FrontierFromScratch)
    ->Args({0, 0})
    ->Args({1, 0})
    ->Iterations(kTimedFrames)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace sage::planning

BENCHMARK_MAIN();
