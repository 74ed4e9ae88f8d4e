// Microbenchmark of the trajectory pipeline: TrajectoryPlanner::plan() for a ~7 m slalom
// path through a cluttered analytic room (0.1 m map), against the unoptimised initial
// spline (same pipeline with optimize = false) as the named baseline. Wall-clock caps are
// disabled so the work per plan is the deterministic, iteration-capped one.
// Counters: iterations (Ceres), time_ratio_vs_init (plan time / baseline time, measured in
// the same run; > 1 = the optimiser's extra cost), min_esdf_m of the published trajectory, status
// (0 optimised, 1 initial, 2 stop).
#include <cstdio>
#include <vector>

#include <benchmark/benchmark.h>

#include "components/common/clock.h"
#include "components/trajectory/testing/reference_maps.h"
#include "components/trajectory/trajectory_planner.h"

namespace sage::trajectory {
namespace {

using Eigen::Vector3d;

struct Fixture {
  mapping::VoxelMap map;
  PlanRequest request;

  Fixture()
      : map(testing::make_box_map(
            Vector3d(-0.5, -0.5, -0.3), Vector3d(9.5, 5.5, 3.3),
            {
                // room shell: walls at y = 0 / 5, x = 0 / 9, floor and ceiling
                {{-0.5, -0.5, -0.3}, {9.5, 0.0, 3.3}},
                {{-0.5, 5.0, -0.3}, {9.5, 5.5, 3.3}},
                {{-0.5, -0.5, -0.3}, {0.0, 5.5, 3.3}},
                {{9.0, -0.5, -0.3}, {9.5, 5.5, 3.3}},
                {{-0.5, -0.5, -0.3}, {9.5, 5.5, 0.0}},
                {{-0.5, -0.5, 3.0}, {9.5, 5.5, 3.3}},
                // slalom pillars
                {{2.25, 1.75, 0.0}, {2.75, 2.25, 3.0}},
                {{4.25, 2.75, 0.0}, {4.75, 3.25, 3.0}},
                {{6.25, 1.75, 0.0}, {6.75, 2.25, 3.0}},
                // clutter: tables, a shelf, a lamp post
                {{3.2, 1.0, 0.0}, {3.8, 1.8, 0.8}},
                {{5.2, 3.4, 0.0}, {6.0, 4.4, 0.9}},
                {{7.6, 3.5, 0.0}, {8.9, 4.9, 2.2}},
                {{1.2, 3.6, 0.0}, {1.4, 3.8, 2.0}},
                {{3.4, 3.3, 1.9}, {3.9, 3.7, 3.0}},
            })) {
    request.start.position = Vector3d(1.0, 2.5, 1.5);
    request.start.velocity = Vector3d(0.4, 0.1, 0.0);
    request.start_yaw_rad = 0.2;
    request.goal_yaw_rad = -0.6;
    // Shortened-A*-like slalom, ~6.9 m; the straight legs pass the pillars at 0.35-0.65 m.
    request.path = {
        {1.0, 2.5, 1.5}, {2.5, 2.6, 1.5}, {4.5, 2.4, 1.6}, {6.5, 2.6, 1.5}, {7.8, 2.5, 1.4}};
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

TrajectoryPlannerConfig bench_config(bool optimize) {
  TrajectoryPlannerConfig c;
  c.optimize = optimize;
  c.optimizer.max_solve_time_s.reset();
  c.yaw.max_solve_time_s.reset();
  return c;
}

double min_esdf(const PolyTrajectory& t, const mapping::VoxelMap& map) {
  double m = 1e9;
  for (double x = 0.0; x <= t.duration_s(); x += 0.01) {
    m = std::min(m, map.distance(t.sample_at(x).position).value_or(-1.0));
  }
  return m;
}

// Mean wall time of one plan, over `reps` runs.
double mean_plan_ms(const TrajectoryPlanner& p, const Fixture& f, int reps) {
  common::Stopwatch sw;
  for (int i = 0; i < reps; ++i) benchmark::DoNotOptimize(p.plan(f.request, f.map));
  return sw.elapsed().milliseconds() / reps;
}

void BM_PlanInitialOnly(benchmark::State& state) {
  const Fixture& f = fixture();
  const TrajectoryPlanner p = std::move(TrajectoryPlanner::create(bench_config(false))).value();
  for (auto _ : state) benchmark::DoNotOptimize(p.plan(f.request, f.map));
  const PlanResult r = std::move(p.plan(f.request, f.map)).value();
  state.counters["min_esdf_m"] = min_esdf(r.trajectory, f.map);
  state.counters["status"] = static_cast<double>(r.status);
  state.counters["duration_s"] = r.trajectory.duration_s();
}
BENCHMARK(BM_PlanInitialOnly)->Unit(benchmark::kMillisecond);

void BM_Plan7mClutteredRoom(benchmark::State& state) {
  const Fixture& f = fixture();
  const TrajectoryPlanner p = std::move(TrajectoryPlanner::create(bench_config(true))).value();
  const TrajectoryPlanner baseline =
      std::move(TrajectoryPlanner::create(bench_config(false))).value();
  common::Stopwatch sw;
  int64_t n = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(p.plan(f.request, f.map));
    ++n;
  }
  const double plan_ms = sw.elapsed().milliseconds() / static_cast<double>(n);
  const double init_ms = mean_plan_ms(baseline, f, 200);
  const PlanResult r = std::move(p.plan(f.request, f.map)).value();
  state.counters["iterations"] = r.optimizer.iterations;
  state.counters["time_ratio_vs_init"] = plan_ms / init_ms;
  state.counters["init_ms"] = init_ms;
  state.counters["min_esdf_m"] = min_esdf(r.trajectory, f.map);
  state.counters["status"] = static_cast<double>(r.status);
  state.counters["duration_s"] = r.trajectory.duration_s();
  static bool printed = false;
  if (printed) return;
  printed = true;
  std::printf("plan: %s; %d Ceres iterations (%s); %zu segments, %.2f s\n", r.reason.c_str(),
              r.optimizer.iterations, r.optimizer.termination.c_str(), r.trajectory.segments.size(),
              r.trajectory.duration_s());
}
BENCHMARK(BM_Plan7mClutteredRoom)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace sage::trajectory

BENCHMARK_MAIN();
