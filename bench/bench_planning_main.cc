// sage-bench-planning (`./sage bench planning`): the per-frame cost of FALCON's
// exploration preprocessing during a simulated mission, incremental vs from scratch.
//
// Workload: depth frames rendered along the scripted tour of a scene (sim/core/depth_tour.h,
// default builtin:apartment, 640x480 EPEE camera), integrated in order at FALCON's stride 4
// into one VoxelMap over the scene's task box, ESDF updated after each frame. Timed per frame
// (thread CPU time, one thread):
//   frontier_update       FrontierMap::update(map, frame update box)  (incl. viewpoints)
//   decomposition_update  SpaceDecomposition::update(map, ESDF-recomputed box)
//   graph_update          ConnectivityGraph::update(map, decomposition, updated cells)
//   activation            SpaceDecomposition::activate(map, all frontier viewpoints, holes)
// Baselines measured in the same run on the same map: a fresh FrontierMap + rebuild,
// SpaceDecomposition::rebuild and a graph update over every cell (what a planner without
// incremental structures pays per frame). Every --baseline-every-th frame runs the baselines
// (default 1 = every frame); ratios compare p50s over those frames.
//
// Second part (--mission-s > 0): replanning latency over a whole FALCON mission. The simulator
// core and the explorer core run in one process in lockstep (no DDS): every sim tick feeds
// odometry, every camera frame is integrated, and each replanning cycle's stage times
// (steady clock: map update stages of that frame, activation, coverage ATSP, local SOP,
// refinement, goal path, trajectory) are collected; reported as p50 / p95 / max per stage
// and for the whole cycle, against the 30 ms budget of issue 4/7 (a target, not a measured
// baseline).
//
// Third part (--ftu-query Q, default chair; "" = skip): the same scene and start flown by the
// FTU-style baseline (docs/ftu.md) with the oracle detector (SIMULATED perception,
// sim/oracle/oracle_detector.h) run in-process on every colour frame. FTU's planning
// iteration (sampling, A* per candidate, the 36 x 10 ray image and yaw per candidate) is its
// "ftu" stage; its whole cycle is reported against FALCON's whole cycle from the same run
// (the baseline: what a frontier-tour planner pays per replanning cycle on this scene).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <iostream>
#include <map>
#include <numeric>
#include <string>
#include <vector>

#include "components/common/args.h"
#include "components/common/bench_report.h"
#include "components/detection/detection.h"
#include "components/explorer/explorer.h"
#include "components/mapping/voxel_map.h"
#include "components/planning/connectivity_graph.h"
#include "components/planning/frontiers.h"
#include "components/planning/space_decomposition.h"
#include "sim/core/depth_tour.h"
#include "sim/core/images.h"
#include "sim/core/simulator.h"
#include "sim/oracle/oracle_detector.h"

namespace sage::planning {
namespace {

constexpr const char* kHelp =
    R"(sage-bench-planning: exploration preprocessing per frame, incremental vs from scratch

usage: sage-bench-planning [--frames N] [--scene SPEC] [--baseline-every K] [--mission-s S]
                           [--ftu-query Q] [--out FILE.json]

  --frames N          depth frames along the scripted tour (default 60)
  --scene SPEC        simulator scene (default builtin:apartment)
  --baseline-every K  run the from-scratch baselines every K-th frame (default 1)
  --mission-s S       then fly a FALCON mission of at most S sim seconds (default 300; 0 = skip)
                      and report the replanning latency per stage
  --ftu-query Q       then fly the FTU-style baseline for query Q (default chair; "" = skip;
                      needs --mission-s > 0) with the oracle detector (SIMULATED perception)
                      in-process, and report its cycle against FALCON's from the same run
  --out FILE.json     also write the BenchReport JSON
Times are thread CPU ms per frame on one thread: p50 / p95 / max.
)";

double cpu_now_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(pos);
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

template <class F>
auto timed(std::vector<double>& out, F&& f) {
  const double t0 = cpu_now_ms();
  auto r = f();
  out.push_back(cpu_now_ms() - t0);
  return r;
}

template <class T>
T must(common::Result<T> r, const char* what) {
  if (!r.ok()) throw std::runtime_error(std::string(what) + ": " + r.error().message);
  return std::move(r).value();
}

struct Series {
  std::string name;
  std::vector<double> ms;            // every frame
  std::vector<double> ms_baselined;  // frames where the baseline also ran
  std::string baseline_name;
  std::vector<double> baseline_ms;
  std::string note;
};

struct MissionTimes {
  std::map<std::string, std::vector<double>> stages;
  std::vector<std::string> order;
  std::vector<double> total;
  std::string where;
};

// One in-process lockstep mission (sim core + explorer core, no DDS): per-stage replan times.
// falcon: geometric replanning; ftu: with the oracle detector on every colour frame.
MissionTimes run_mission(const std::string& spec, double max_s, mission::Planner planner,
                         const std::string& query) {
  sim::Scene scene = must(sim::load_scene(spec), "scene");
  sim::SimConfig sc;
  sc.max_mission_s = max_s;
  // ftu: colour at 5 Hz of the 15 Hz camera, as sage-eval flies it (--color-every-n 3).
  if (planner == mission::Planner::kFtu) sc.color_every_n_frames = 3;
  const sim::StartPose start = must(sim::seeded_start(scene, 0, sc.start_height_m), "start");
  const auto box = scene.task_box;
  std::unique_ptr<sim::oracle::OracleDetector> detector;
  if (planner == mission::Planner::kFtu) {
    detector = must(sim::oracle::OracleDetector::create(sim::oracle::OracleDetectorConfig{},
                                                        sim::CategoryTable::default_table()),
                    "oracle detector");
    if (auto st = detector->set_ground_truth(sim::oracle::oracle_objects(scene)); !st.ok()) {
      throw std::runtime_error("oracle detector: " + st.error().message);
    }
  }
  auto simulator = must(sim::Simulator::create(std::move(scene), start, sc, 0), "simulator");
  common::ManualClock clock;  // lockstep: plan durations are 0 on it, as in sage-explorer
  explorer::ExplorerConfig ec;
  auto ex = must(explorer::Explorer::create(ec, clock), "explorer");
  mission::MissionRequest m;
  m.planner = planner;
  if (mission::needs_query(planner)) m.queries = {{query, 1.0}};
  m.box = mission::TaskBox{box.min, box.max};
  const common::PinholeIntrinsics K = sim::intrinsics(simulator->rig().depth);
  const auto& color_cam = simulator->rig().color;
  MissionTimes out;
  const std::string name(mission::to_string(planner));
  std::cout << "\nflying a " << name << " mission on " << spec << " (at most " << max_s
            << " s) ...\n";
  bool started = false;
  uint64_t detections = 0;
  while (true) {
    const sim::SimFrame& f = simulator->step();
    clock.set(f.stamp);
    if (!started) {
      if (auto st = ex.start(m); !st.ok()) {
        throw std::runtime_error("mission: " + st.error().message);
      }
      (void)ex.on_camera_info(K, common::Time());
      if (detector) (void)ex.on_color_camera_info(sim::intrinsics(color_cam));
      started = true;
    }
    (void)ex.on_odometry(f.odometry);
    if (f.has_camera) {
      (void)ex.on_depth(
          sim::to_common_image(f.images.depth.depth_mm, common::Encoding::kDepth16UC1, f.stamp),
          f.stamp);
    }
    if (detector && f.has_color) {
      const common::Image rgb =
          sim::to_common_image(f.images.color.rgb, common::Encoding::kRgb8, f.stamp);
      const common::Image inst =
          sim::to_common_image(f.images.color.instance, common::Encoding::kInstance32SC1, f.stamp);
      common::SimulatedPerception sp;
      sp.instance = &inst;
      const common::Pose& T = f.odometry.T_world_body;
      sp.camera_position_m = T.position + T.orientation * color_cam.T_body_camera.translation();
      auto d = must(detector->detect(rgb, &sp), "detect");
      d.stamp = f.stamp;
      detections += d.detections.size();
      (void)ex.on_detections(std::make_shared<const detection::DetectionFrame>(std::move(d)),
                             f.stamp);
    }
    const explorer::ExplorerStep st = ex.step(f.stamp);
    if (st.trajectory) (void)simulator->command(*st.trajectory);
    if (st.state_changed && std::getenv("SAGE_BENCH_VERBOSE") != nullptr) {
      std::printf("  t %6.2f s  %s: %s (%s)\n", (f.stamp - simulator->start_time()).seconds(),
                  std::string(explorer::to_string(ex.state())).c_str(), ex.status().message.c_str(),
                  st.reason.c_str());
    }
    if (st.replanned) {
      out.total.push_back(ex.status().last_replan_ms);
      for (const auto& s : ex.status().last_stages) {
        if (!out.stages.count(s.stage)) out.order.push_back(s.stage);
        out.stages[s.stage].push_back(s.ms);
      }
      if (out.total.size() % 20 == 0) {
        std::printf("  t %6.1f s  replans %4zu  explored %6.1f m3  frontiers %3u\n",
                    (f.stamp - simulator->start_time()).seconds(), out.total.size(),
                    ex.status().explored_m3, ex.status().frontier_count);
      }
    }
    if (!ex.running() || simulator->timed_out()) break;
  }
  char buf[640];
  std::snprintf(
      buf, sizeof(buf),
      "%s mission on %s%s: %s (%s) after %.1f s sim, %zu replans, observed %.1f %% of the "
      "reachable volume, %d collisions%s; steady-clock ms per replanning cycle (stages "
      "that did not run in a cycle are absent from it)",
      name.c_str(), spec.c_str(), detector ? (" for '" + query + "'").c_str() : "",
      std::string(explorer::to_string(ex.state())).c_str(), ex.status().message.c_str(),
      (simulator->now() - simulator->start_time()).seconds(), out.total.size(),
      100.0 * simulator->reachable_covered(), simulator->collisions(),
      detector ? (", " + std::to_string(detections) + " oracle detections").c_str() : "");
  out.where = buf;
  return out;
}

// p50 / p95 / max of each stage and of the whole cycle, named <prefix>replan_<stage>_<q>.
// The whole cycle's p95 against the 30 ms budget, or (baseline) against another mission's.
void add_mission(const std::string& prefix, const MissionTimes& t, const MissionTimes* baseline,
                 const std::string& baseline_name, common::BenchReport& report) {
  const auto add = [&](const std::string& name, const std::vector<double>& v, bool whole) {
    for (const auto& [q, label] :
         {std::pair{0.5, "p50"}, std::pair{0.95, "p95"}, std::pair{1.0, "max"}}) {
      common::BenchResult r;
      r.name = prefix + "replan_" + name + "_" + label;
      r.value = percentile(v, q);
      r.unit = "ms";
      r.better = common::Better::kLower;
      if (whole && baseline != nullptr && q < 1.0) {
        r.baseline_name = baseline_name + "_" + label;
        r.baseline_value = percentile(baseline->total, q);
        r.note = "the same scene and start, the same run";
      } else if (whole && baseline == nullptr && q == 0.95) {
        r.baseline_name = "budget_30ms";
        r.baseline_value = 30.0;
        r.note = "issue 4/7 target, not a measurement";
      }
      report.add(r);
    }
  };
  add("total", t.total, true);
  for (const auto& name : t.order) add(name, t.stages.at(name), false);
}

int run(const std::vector<std::string>& args) {
  int frames = 60, baseline_every = 1;
  double mission_s = 300.0;
  std::string scene = "builtin:apartment", out, ftu_query = "chair";
  for (common::ArgCursor a(args); a.next();) {
    if (a.is_help()) {
      std::cout << kHelp;
      return 0;
    } else if (a.is("--frames")) {
      frames = std::stoi(a.value());
    } else if (a.is("--scene")) {
      scene = a.value();
    } else if (a.is("--mission-s")) {
      mission_s = std::stod(a.value());
    } else if (a.is("--ftu-query")) {
      ftu_query = a.value();
    } else if (a.is("--baseline-every")) {
      baseline_every = std::max(1, std::stoi(a.value()));
    } else if (a.is("--out")) {
      out = a.value();
    } else {
      a.unknown();
    }
  }
  if (frames < 1) throw std::invalid_argument("--frames must be >= 1");

  std::cout << "rendering " << frames << " depth frames of " << scene << " ...\n";
  sim::DepthTourOptions opt;
  opt.frames = frames;
  opt.progress = [](int i, int n) {
    std::cout << "  rendered " << i << "/" << n << "\r" << std::flush;
  };
  const sim::DepthTour tour = must(sim::render_depth_tour(scene, opt), "depth tour");
  std::cout << "\n";

  mapping::VoxelMapConfig mc;
  mc.box_min_m = tour.task_box_min_m;
  mc.box_max_m = tour.task_box_max_m;
  mc.resolution_m = (mc.box_max_m - mc.box_min_m).prod() > 4000.0 ? 0.2 : 0.1;  // FALCON
  mc.pixel_stride = 4;
  mapping::VoxelMap map = must(mapping::VoxelMap::create(mc), "map");
  FrontierMap frontiers = must(FrontierMap::create(FrontierConfig{}, map), "frontiers");
  FrontierMap frontiers_scratch = must(FrontierMap::create(FrontierConfig{}, map), "frontiers");
  SpaceDecomposition dec =
      must(SpaceDecomposition::create(SpaceDecompositionConfig{}, map), "decomposition");
  SpaceDecomposition dec_scratch =
      must(SpaceDecomposition::create(SpaceDecompositionConfig{}, map), "decomposition");
  ConnectivityGraph graph = must(ConnectivityGraph::create(ConnectivityGraphConfig{}), "graph");
  ConnectivityGraph graph_scratch =
      must(ConnectivityGraph::create(ConnectivityGraphConfig{}), "graph");

  Series fr{"frontier_update", {}, {}, "frontier_from_scratch", {}, ""};
  Series de{"decomposition_update", {}, {}, "decomposition_rebuild", {}, ""};
  Series gr{"graph_update", {}, {}, "graph_all_cells", {}, ""};
  Series ac{"activation", {}, {}, "", {}, ""};
  int64_t max_frontiers = 0, max_zones = 0, max_edges = 0, cells_updated = 0;
  std::vector<CellId> all_cells;

  for (int i = 0; i < frames; ++i) {
    const sim::DepthTourFrame& f = tour.frames[static_cast<size_t>(i)];
    const mapping::VoxelBox box =
        must(map.integrate_depth(f.depth, tour.K, f.T_world_camera), "integrate");
    const mapping::VoxelBox esdf_box = map.update_esdf();
    const bool base = i % baseline_every == 0;

    must(timed(fr.ms, [&] { return frontiers.update(map, box); }), "frontier update");
    const std::vector<CellId> cells =
        must(timed(de.ms, [&] { return dec.update(map, esdf_box); }), "decomposition update");
    cells_updated += static_cast<int64_t>(cells.size());
    must(timed(gr.ms, [&] { return graph.update(map, dec, cells); }), "graph update");
    std::vector<ViewpointRef> vps;
    for (const Frontier* fp : frontiers.frontiers()) {
      for (const Viewpoint& v : fp->viewpoints) {
        vps.push_back(ViewpointRef{static_cast<uint64_t>(fp->id), v.position_m});
      }
    }
    must(timed(ac.ms, [&] { return dec.activate(map, vps, graph.holes()); }), "activation");

    if (base) {
      fr.ms_baselined.push_back(fr.ms.back());
      de.ms_baselined.push_back(de.ms.back());
      gr.ms_baselined.push_back(gr.ms.back());
      // From scratch: a fresh FrontierMap (no kept clusters or viewpoints) over the whole map.
      must(timed(fr.baseline_ms,
                 [&] {
                   frontiers_scratch =
                       must(FrontierMap::create(FrontierConfig{}, map), "frontiers");
                   return frontiers_scratch.rebuild(map);
                 }),
           "frontier from scratch");
      const std::vector<CellId> every =
          must(timed(de.baseline_ms, [&] { return dec_scratch.rebuild(map); }), "rebuild");
      must(timed(gr.baseline_ms, [&] { return graph_scratch.update(map, dec_scratch, every); }),
           "graph all cells");
    }
    max_frontiers =
        std::max<int64_t>(max_frontiers, static_cast<int64_t>(frontiers.frontiers().size()));
    max_zones = std::max<int64_t>(max_zones, static_cast<int64_t>(dec.zone_count()));
    max_edges = std::max<int64_t>(max_edges, static_cast<int64_t>(graph.edge_count()));
    std::printf(
        "  frame %3d/%d  explored %6.1f m3  frontiers %3zu  zones %3zu  edges %3zu  "
        "frontier %.2f ms  decomposition %.2f ms  graph %.2f ms\n",
        i + 1, frames, map.explored_m3(), frontiers.frontiers().size(), dec.zone_count(),
        graph.edge_count(), fr.ms.back(), de.ms.back(), gr.ms.back());
  }

  const std::string where =
      tour.description + ", map " + std::to_string(mc.resolution_m).substr(0, 4) +
      " m, stride 4; peak " + std::to_string(max_frontiers) + " frontiers, " +
      std::to_string(max_zones) + " zones, " + std::to_string(max_edges) + " edges; " +
      std::to_string(cells_updated / frames) + " cells updated per frame on average";
  common::BenchReport report("planning");
  for (Series* s : {&fr, &de, &gr, &ac}) {
    for (const auto& [q, label] :
         {std::pair{0.5, "p50"}, std::pair{0.95, "p95"}, std::pair{1.0, "max"}}) {
      common::BenchResult r;
      r.name = s->name + "_" + label;
      r.value = percentile(s->ms, q);
      r.unit = "ms";
      r.better = common::Better::kLower;
      if (!s->baseline_name.empty() && q == 0.5) {
        // Ratio on the frames where both ran.
        r.value = percentile(s->ms_baselined, 0.5);
        r.baseline_name = s->baseline_name;
        r.baseline_value = percentile(s->baseline_ms, 0.5);
        r.note = "p50 over the " + std::to_string(s->baseline_ms.size()) + " baselined frames";
      }
      report.add(r);
    }
  }
  std::cout << "\n" << where << "; thread CPU ms per frame, one thread\n";
  report.print_table(std::cout);
  if (mission_s > 0.0) {
    common::BenchReport mission_report("replanning");
    const MissionTimes falcon = run_mission(scene, mission_s, mission::Planner::kFalcon, "");
    add_mission("", falcon, nullptr, "", mission_report);
    std::cout << "\n" << falcon.where << "\n";
    mission_report.print_table(std::cout);
    for (const auto& r : mission_report.results()) report.add(r);
    if (!ftu_query.empty()) {
      common::BenchReport ftu_report("replanning_ftu");
      const MissionTimes ftu = run_mission(scene, mission_s, mission::Planner::kFtu, ftu_query);
      add_mission("ftu_", ftu, &falcon, "falcon_replan_total", ftu_report);
      std::cout << "\n" << ftu.where << "\n";
      ftu_report.print_table(std::cout);
      for (const auto& r : ftu_report.results()) report.add(r);
    }
  }
  if (!out.empty()) {
    report.write_json(out);
    std::cout << "wrote " << out << "\n";
  }
  return 0;
}

}  // namespace
}  // namespace sage::planning

int main(int argc, char** argv) {
  try {
    return sage::planning::run(std::vector<std::string>(argv + 1, argv + argc));
  } catch (const std::invalid_argument& e) {
    std::cerr << "sage-bench-planning: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "sage-bench-planning: " << e.what() << "\n";
    return 1;
  }
}
