// Microbenchmarks of the planning search layer on a 20 x 20 x 3 m analytic room scanned by a
// 320x240 depth camera (reference_voxel_map.h render_depth, 0.1 m voxels):
//   - VoxelAstar (0.1 m and 0.5 m grids, FREE and FREE+UNKNOWN) vs the brute-force Dijkstra
//     oracle on the same query,
//   - SpaceDecomposition::update after one frame vs a from-scratch rebuild,
//   - ConnectivityGraph::update after one frame vs a from-scratch graph.
#include <random>
#include <utility>
#include <vector>

#include <benchmark/benchmark.h>

#include "components/mapping/voxel_map.h"
#include "components/planning/connectivity_graph.h"
#include "components/planning/testing/hand_built_maps.h"
#include "components/planning/space_decomposition.h"
#include "components/planning/voxel_astar.h"
#include "components/planning/testing/reference_voxel_astar.h"

namespace sage::planning {
namespace {

using Eigen::Vector3d;
using mapping::VoxelMap;

// 4 x 4 survey positions x 4 headings = 64 frames; the first kWarmFrames build the map the
// static cases use, the rest feed the one-frame updates.
constexpr int kWarmFrames = 48;

struct Fixture {
  testing::ScanSequence seq = testing::make_survey_sequence(3, 20.0, 20.0, 14, 4, 4, 320, 240);
  VoxelMap map = std::move(VoxelMap::create(seq.map_config)).value();
  // 8 seeded pairs of FREE voxel centres (ESDF > 0.5 m) at least 10 m apart.
  std::vector<std::pair<Vector3d, Vector3d>> pairs;

  Fixture() {
    for (int k = 0; k < kWarmFrames; ++k) {
      (void)map.integrate_depth(seq.frames[static_cast<size_t>(k)], seq.K,
                                seq.poses[static_cast<size_t>(k)]);
    }
    map.update_esdf();
    std::vector<Vector3d> free;
    for (size_t i = 0; i < map.voxel_count(); ++i) {
      if (map.state_data()[i] == static_cast<uint8_t>(mapping::VoxelState::kFree) &&
          map.esdf_data()[i] > 0.5f) {
        free.push_back(map.center_of(map.voxel_of_index(i)));
      }
    }
    std::mt19937 rng(5);
    while (pairs.size() < 8) {
      const Vector3d& p = free[rng() % free.size()];
      const Vector3d& q = free[rng() % free.size()];
      if ((p - q).norm() > 10.0) pairs.emplace_back(p, q);
    }
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

// Args: grid step in voxels, mode. One iteration = the 8 query pairs.
void BM_VoxelAstar(benchmark::State& state) {
  const Fixture& f = fixture();
  VoxelAstarConfig cfg;
  cfg.max_expansions = 100000000;
  cfg.grid_step_m = 0.1 * static_cast<double>(state.range(0));
  VoxelAstar astar = std::move(VoxelAstar::create(cfg)).value();
  AstarRequest req;
  req.mode = static_cast<Traversable>(state.range(1));
  double cost = 0.0;
  uint64_t expansions = 0;
  int found = 0;
  for (auto _ : state) {
    cost = 0.0;
    expansions = 0;
    found = 0;
    for (const auto& [p, q] : f.pairs) {
      req.start_m = p;
      req.goal_m = q;
      const AstarResult r = std::move(astar.search(f.map, req)).value();
      if (r.found()) {
        ++found;
        cost += r.grid_cost_m;
      }
      expansions += r.expansions;
    }
    benchmark::DoNotOptimize(cost);
  }
  state.counters["found"] = found;
  state.counters["expansions_per_query"] = static_cast<double>(expansions) / 8.0;
  state.counters["sum_cost_m"] = cost;
}
BENCHMARK(BM_VoxelAstar)
    ->Args({1, static_cast<int>(Traversable::kFree)})
    ->Args({1, static_cast<int>(Traversable::kFreeOrUnknown)})
    ->Args({5, static_cast<int>(Traversable::kFreeOrUnknown)})
    ->Unit(benchmark::kMillisecond);

void BM_DijkstraOracle(benchmark::State& state) {
  const Fixture& f = fixture();
  const int s = static_cast<int>(state.range(0));
  AstarRequest req;
  req.mode = static_cast<Traversable>(state.range(1));
  double cost = 0.0;
  int found = 0;
  for (auto _ : state) {
    cost = 0.0;
    found = 0;
    for (const auto& [p, q] : f.pairs) {
      req.start_m = p;
      req.goal_m = q;
      const testing::OracleResult r = testing::brute_force_dijkstra(f.map, req, s);
      if (r.found) {
        ++found;
        cost += r.cost_m;
      }
    }
    benchmark::DoNotOptimize(cost);
  }
  state.counters["found"] = found;
  state.counters["sum_cost_m"] = cost;
}
BENCHMARK(BM_DijkstraOracle)
    ->Args({1, static_cast<int>(Traversable::kFree)})
    ->Args({1, static_cast<int>(Traversable::kFreeOrUnknown)})
    ->Args({5, static_cast<int>(Traversable::kFreeOrUnknown)})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);

// A private map copy that keeps integrating the remaining frames, cycling.
struct Stream {
  VoxelMap map = std::move(VoxelMap::create(fixture().seq.map_config)).value();
  size_t next = 0;
  Stream() {
    for (; next < kWarmFrames; ++next) integrate_next_raw();
    map.update_esdf();
  }
  void integrate_next_raw() {
    const testing::ScanSequence& s = fixture().seq;
    const size_t i = next % s.frames.size();
    last_box = std::move(map.integrate_depth(s.frames[i], s.K, s.poses[i])).value();
  }
  mapping::VoxelBox integrate_next() {
    integrate_next_raw();
    ++next;
    map.update_esdf();
    return last_box;
  }
  mapping::VoxelBox last_box;
};

void BM_DecompositionUpdateOneFrame(benchmark::State& state) {
  Stream st;
  SpaceDecomposition dec = std::move(SpaceDecomposition::create({}, st.map)).value();
  (void)dec.rebuild(st.map);
  size_t cells = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const mapping::VoxelBox box = st.integrate_next();
    state.ResumeTiming();
    auto r = dec.update(st.map, box);
    cells += r->size();
  }
  state.counters["cells_per_update"] =
      static_cast<double>(cells) / static_cast<double>(state.iterations());
  state.counters["cells_total"] = static_cast<double>(dec.cells().size());
}
BENCHMARK(BM_DecompositionUpdateOneFrame)->Unit(benchmark::kMillisecond);

// Same frame stream; each frame rebuilds everything.
void BM_DecompositionFromScratch(benchmark::State& state) {
  Stream st;
  for (auto _ : state) {
    state.PauseTiming();
    (void)st.integrate_next();
    state.ResumeTiming();
    SpaceDecomposition dec = std::move(SpaceDecomposition::create({}, st.map)).value();
    auto r = dec.rebuild(st.map);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_DecompositionFromScratch)->Unit(benchmark::kMillisecond);

std::vector<CellId> all_cells(const SpaceDecomposition& dec) {
  std::vector<CellId> out;
  for (const Cell& c : dec.cells()) out.push_back(c.id);
  return out;
}

void BM_GraphUpdateOneFrame(benchmark::State& state) {
  Stream st;
  SpaceDecomposition dec = std::move(SpaceDecomposition::create({}, st.map)).value();
  (void)dec.rebuild(st.map);
  ConnectivityGraph g = std::move(ConnectivityGraph::create({})).value();
  (void)g.update(st.map, dec, all_cells(dec));
  int64_t searches = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const mapping::VoxelBox box = st.integrate_next();
    const std::vector<CellId> cells = dec.update(st.map, box).value();
    state.ResumeTiming();
    auto r = g.update(st.map, dec, cells);
    searches += r->searches;
  }
  state.counters["astar_per_update"] =
      static_cast<double>(searches) / static_cast<double>(state.iterations());
  state.counters["edges"] = static_cast<double>(g.edge_count());
}
BENCHMARK(BM_GraphUpdateOneFrame)->Unit(benchmark::kMillisecond);

// Same frame stream; each frame builds a new graph over a rebuilt decomposition (the
// decomposition is not timed).
void BM_GraphFromScratch(benchmark::State& state) {
  Stream st;
  SpaceDecomposition dec = std::move(SpaceDecomposition::create({}, st.map)).value();
  int64_t searches = 0;
  size_t edges = 0;
  for (auto _ : state) {
    state.PauseTiming();
    (void)st.integrate_next();
    (void)dec.rebuild(st.map);
    const std::vector<CellId> cells = all_cells(dec);
    state.ResumeTiming();
    ConnectivityGraph g = std::move(ConnectivityGraph::create({})).value();
    auto r = g.update(st.map, dec, cells);
    searches += r->searches;
    edges = g.edge_count();
  }
  state.counters["astar_per_update"] =
      static_cast<double>(searches) / static_cast<double>(state.iterations());
  state.counters["edges"] = static_cast<double>(edges);
  state.counters["zones"] = static_cast<double>(dec.zone_count());
}
BENCHMARK(BM_GraphFromScratch)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace sage::planning

BENCHMARK_MAIN();
