// Microbenchmarks of the voxel map hot path: 640x480 depth integration (stride 1 and 4)
// and the ESDF update after one frame, on an analytic box room.
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "components/common/frames.h"
#include "components/mapping/testing/reference_voxel_map.h"
#include "components/mapping/voxel_map.h"

namespace sage::mapping {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

struct Fixture {
  common::PinholeIntrinsics K;
  std::vector<Isometry3d> poses;
  std::vector<common::Image> frames;
  VoxelMapConfig cfg;

  Fixture() {
    K.width = 640;
    K.height = 480;
    K.fx = K.fy = 320.0;  // EPEE camera
    K.cx = 319.5;
    K.cy = 239.5;
    testing::Scene scene;
    scene.room = testing::Box{Vector3d(-6.0, -4.0, 0.0), Vector3d(6.0, 4.0, 3.0)};
    scene.solids.push_back(testing::Box{Vector3d(1.0, -1.0, 0.0), Vector3d(2.0, 1.5, 1.5)});
    scene.solids.push_back(testing::Box{Vector3d(-3.0, 2.0, 0.0), Vector3d(-2.0, 3.0, 3.0)});
    cfg.box_min_m = Vector3d(-6.5, -4.5, -0.2);
    cfg.box_max_m = Vector3d(6.5, 4.5, 3.2);
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> yaw(-3.14, 3.14);
    for (int i = 0; i < 8; ++i) {
      Isometry3d T = Isometry3d::Identity();
      T.linear() = Eigen::AngleAxisd(yaw(rng), Vector3d::UnitZ()).toRotationMatrix() *
                   common::R_body_from_optical();
      T.translation() = Vector3d(-4.0 + i * 0.3, -1.0 + 0.2 * i, 1.2);
      poses.push_back(T);
      frames.push_back(testing::render_depth(scene, K, T));
    }
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

void BM_IntegrateDepth640x480(benchmark::State& state) {
  const Fixture& f = fixture();
  VoxelMapConfig cfg = f.cfg;
  cfg.pixel_stride = static_cast<int>(state.range(0));
  VoxelMap map = std::move(VoxelMap::create(cfg)).value();
  size_t i = 0;
  for (auto _ : state) {
    auto box = map.integrate_depth(f.frames[i % f.frames.size()], f.K, f.poses[i % f.poses.size()]);
    benchmark::DoNotOptimize(box);
    ++i;
  }
  state.counters["explored_m3"] = map.explored_m3();
}
BENCHMARK(BM_IntegrateDepth640x480)->Arg(1)->Arg(4)->Unit(benchmark::kMillisecond);

void BM_EsdfUpdateAfterOneFrame(benchmark::State& state) {
  const Fixture& f = fixture();
  VoxelMap map = std::move(VoxelMap::create(f.cfg)).value();
  for (size_t k = 0; k < f.frames.size(); ++k) {
    (void)map.integrate_depth(f.frames[k], f.K, f.poses[k]);
  }
  map.update_esdf();
  size_t i = 0;
  int64_t voxels = 0;
  for (auto _ : state) {
    state.PauseTiming();
    (void)map.integrate_depth(f.frames[i % f.frames.size()], f.K, f.poses[i % f.poses.size()]);
    state.ResumeTiming();
    const VoxelBox box = map.update_esdf();
    voxels = box.voxel_count();
    ++i;
  }
  state.counters["recomputed_voxels"] = static_cast<double>(voxels);
}
BENCHMARK(BM_EsdfUpdateAfterOneFrame)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace sage::mapping

BENCHMARK_MAIN();
