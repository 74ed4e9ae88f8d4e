// Google Benchmark micro-benchmarks of the renderer on the 12-room synthetic box house.
#include <memory>

#include <benchmark/benchmark.h>

#include "sim/render/testing/reference_caster.h"
#include "sim/render/renderer.h"
#include "sim/render/synthetic_scenes.h"

namespace sage::sim::render {
namespace {

const BoxHouse& house() {
  static const BoxHouse h = make_box_house(BoxHouseOptions{});
  return h;
}

const std::vector<Eigen::Isometry3d>& poses() {
  static const std::vector<Eigen::Isometry3d> p = house_trajectory(house(), 64);
  return p;
}

// range(0) = threads, range(1) = 1 for 4x4 ray packets, 0 for single rays.
void BM_Depth640x480(benchmark::State& state) {
  RendererConfig config;
  config.threads = static_cast<int>(state.range(0));
  config.use_ray_packets = state.range(1) != 0;
  const Renderer r(house().scene, config);
  const PinholeCamera cam = epee_camera();
  DepthImages out;
  std::size_t i = 0;
  for (auto _ : state) {
    r.render_depth(cam, poses()[i++ % poses().size()], 0, &out);
    benchmark::DoNotOptimize(out.depth_mm.data.data());
  }
  state.counters["frames/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Depth640x480)
    ->ArgsProduct({{1, 2}, {0, 1}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

void BM_DepthNoisy640x480(benchmark::State& state) {
  RendererConfig config;
  config.threads = static_cast<int>(state.range(0));
  config.noise_sigma_m_at_1m = 0.002;
  config.dropout_probability = 0.01;
  const Renderer r(house().scene, config);
  const PinholeCamera cam = epee_camera();
  DepthImages out;
  std::size_t i = 0;
  for (auto _ : state) {
    r.render_depth(cam, poses()[i % poses().size()], i, &out);
    ++i;
    benchmark::DoNotOptimize(out.depth_mm.data.data());
  }
}
BENCHMARK(BM_DepthNoisy640x480)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_ColorInstance640x480(benchmark::State& state) {
  RendererConfig config;
  config.threads = static_cast<int>(state.range(0));
  const Renderer r(house().scene, config);
  const PinholeCamera cam = epee_rig().color;
  ColorImages out;
  std::size_t i = 0;
  for (auto _ : state) {
    r.render_color(cam, poses()[i++ % poses().size()], &out);
    benchmark::DoNotOptimize(out.rgb.data.data());
  }
}
BENCHMARK(BM_ColorInstance640x480)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_Starling2Rig(benchmark::State& state) {
  RendererConfig config;
  config.threads = static_cast<int>(state.range(0));
  const Renderer r(house().scene, config);
  const CameraRig rig = starling2_rig();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(r.render_rig(rig, poses()[i % poses().size()], i));
    ++i;
  }
}
BENCHMARK(BM_Starling2Rig)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_SceneBuild(benchmark::State& state) {
  for (auto _ : state) {
    const Renderer r(house().scene, RendererConfig{});
    benchmark::DoNotOptimize(&r);
  }
}
BENCHMARK(BM_SceneBuild)->Unit(benchmark::kMillisecond);

// Brute-force baseline at 80x60 (1/64 of the pixels; scale by 64 for 640x480).
void BM_BruteForceDepth80x60(benchmark::State& state) {
  RendererConfig config;
  config.threads = static_cast<int>(state.range(0));
  const ReferenceCaster ref(house().scene, config);
  PinholeCamera cam = epee_camera();
  cam.width = 80;
  cam.height = 60;
  cam.fx = cam.fy = 40.0;
  cam.cx = 39.5;
  cam.cy = 29.5;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(ref.render_depth(cam, poses()[i++ % poses().size()], 0));
  }
}
BENCHMARK(BM_BruteForceDepth80x60)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace sage::sim::render

BENCHMARK_MAIN();
