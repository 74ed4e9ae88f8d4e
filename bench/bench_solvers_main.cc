// sage-bench-solvers: quality and speed of SAGE's ATSP and SOP solvers on the TSPLIB
// benchmark instances (against their known optima / best-known costs) and on random
// exploration-size instances (against brute force, the exact DP, or a long run of the
// same heuristic). Prints a table and writes a BenchReport JSON.
//
// "time_to_best" is measured deterministically: a first run with the kick cap records
// the kick that found its final tour; a second run capped at that kick reproduces the
// same tour (same seed), and its wall time is reported.
#include <algorithm>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "components/common/args.h"
#include "components/common/bench_report.h"
#include "components/common/clock.h"
#include "components/planning/atsp_solver.h"
#include "components/planning/testing/reference_solvers.h"
#include "components/planning/sop_solver.h"
#include "components/planning/tsplib.h"

namespace {

using namespace sage;  // NOLINT: a short main
using common::BenchResult;
using common::Better;
using planning::AtspMode;

#ifdef SAGE_SHARED_DATA_DIR
constexpr const char* kDefaultData = SAGE_SHARED_DATA_DIR;
#else
constexpr const char* kDefaultData = "../shared/data";
#endif

constexpr const char* kHelp =
    R"(usage: sage-bench-solvers [--out FILE.json] [--suite tsp|sop|all] [--data DIR] [--seeds N]
Benchmarks (default --suite all) the ATSP solver (suite tsp) and the SOP solver (suite sop):
  TSPLIB instances in DIR/tsplib/{atsp,sop} (with optima.csv / best_known.csv): length
  vs the known value, worst gap and time to the final tour over --seeds seeds (5);
  random exploration-size instances (ATSP open paths n = 10, 16, 30, 60; SOP n = 11,
  30): time against brute force / the exact DP, gap against 10x longer runs;
  random uniform ATSP n = 200 with a 1 s budget: gap against the assignment bound.
TSPLIB rows cap the heuristics at 10000 kicks; all other rows use the default configs
(1000 kicks, no time limit). Times are wall-clock ms (CPU ms in some notes: the machine
may be shared).
--data DIR   reference data (default: )";

std::string fmt(double v, int prec = 3) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(prec);
  s << v;
  return s.str();
}

double cpu_ms() { return 1e3 * static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

struct Timed {
  double wall_ms = 0.0;
  double cpu_ms = 0.0;
};

template <typename F>
Timed timed(F&& f) {
  const common::Stopwatch w;
  const double c0 = cpu_ms();
  f();
  return {w.elapsed().milliseconds(), cpu_ms() - c0};
}

const common::ManualClock kNoClock;      // never advances: runs are capped by kicks only
constexpr int64_t kTsplibKicks = 10000;  // kick cap for the TSPLIB rows (default: 1000)
constexpr int kLongRunFactor = 10;       // reference runs: 10x the default kicks

planning::AtspResult solve_atsp(const planning::AtspSolverConfig& cfg,
                                const planning::CostMatrix& c, AtspMode mode) {
  auto r = planning::AtspSolver::create(cfg).value().solve(c, kNoClock, mode);
  if (!r.ok()) throw std::runtime_error(r.error().message);
  return std::move(r).value();
}

planning::SopResult solve_sop(const planning::SopSolverConfig& cfg, const planning::SopProblem& p) {
  auto r = planning::SopSolver::create(cfg).value().solve(p, kNoClock);
  if (!r.ok()) throw std::runtime_error(r.error().message);
  return std::move(r).value();
}

double gap_pct(double v, double ref) {
  return ref != 0.0 ? 100.0 * (v - ref) / std::abs(ref) : 0.0;
}

struct Summary {
  double worst_gap = 0.0, sum_gap = 0.0;
  double max_ttb_ms = 0.0, sum_ttb_ms = 0.0, max_ttb_cpu = 0.0;
  double best_len = INFINITY;
  int optimal = 0, runs = 0;
};

// ---------------------------------------------------------------- TSPLIB

std::vector<std::string> instance_files(const std::filesystem::path& dir, const std::string& ext) {
  std::vector<std::string> files;
  if (!std::filesystem::is_directory(dir)) return files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().extension() == ext) files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

void tsplib_suite(common::BenchReport& report, const std::filesystem::path& dir, bool sop,
                  int seeds, std::vector<double>& gaps) {
  const std::string kind = sop ? "sop" : "atsp";
  const auto files = instance_files(dir, sop ? ".sop" : ".atsp");
  if (files.empty()) {
    std::cerr << "sage-bench-solvers: no " << kind << " instances in " << dir << " (skipped)\n";
    return;
  }
  for (const std::string& file : files) {
    auto inst = planning::load_tsplib_file(file);
    if (!inst.ok()) throw std::runtime_error(inst.error().message);
    auto known =
        planning::find_known_value(file, inst->name, sop ? "best_known.csv" : "optima.csv");
    if (!known.ok()) throw std::runtime_error(known.error().message);
    const std::string stem = std::filesystem::path(file).stem().string();
    Summary s;
    std::string how;
    // Exact sizes are deterministic: one run. Otherwise one run per seed.
    const bool exact = inst->dimension <= (sop ? planning::SopSolverConfig{}.exact_max_nodes
                                               : planning::AtspSolverConfig{}.exact_max_nodes);
    for (int seed = 1; seed <= (exact ? 1 : seeds); ++seed) {
      double len = 0.0;
      Timed t;
      if (sop) {
        auto p = planning::sop_problem_from_tsplib(*inst);
        if (!p.ok()) throw std::runtime_error(p.error().message);
        planning::SopSolverConfig cfg;
        cfg.max_kicks = kTsplibKicks;
        cfg.seed = static_cast<uint64_t>(seed);
        const planning::SopResult r = solve_sop(cfg, *p);
        len = r.cost;
        how = r.proven_optimal ? "exact DP" : "ILS, " + std::to_string(r.kicks) + " kicks";
        cfg.max_kicks = r.kicks_at_best;
        t = timed([&] { solve_sop(cfg, *p); });
      } else {
        auto c = planning::CostMatrix::from_row_major(inst->dimension, inst->weights).value();
        planning::AtspSolverConfig cfg;
        cfg.max_kicks = kTsplibKicks;
        cfg.seed = static_cast<uint64_t>(seed);
        const planning::AtspResult r = solve_atsp(cfg, c, AtspMode::kClosedTour);
        len = r.length;
        how = r.proven_optimal ? "Held-Karp" : "ILS, " + std::to_string(r.kicks) + " kicks";
        cfg.max_kicks = r.kicks_at_best;
        t = timed([&] { solve_atsp(cfg, c, AtspMode::kClosedTour); });
      }
      const double g = known->has_value() ? gap_pct(len, **known) : 0.0;
      s.worst_gap = std::max(s.worst_gap, g);
      s.sum_gap += g;
      s.max_ttb_ms = std::max(s.max_ttb_ms, t.wall_ms);
      s.max_ttb_cpu = std::max(s.max_ttb_cpu, t.cpu_ms);
      s.sum_ttb_ms += t.wall_ms;
      s.best_len = std::min(s.best_len, len);
      s.optimal += g <= 1e-9 ? 1 : 0;
      ++s.runs;
    }
    const std::string base = kind + "_" + stem;
    BenchResult len_r{base + "_length",
                      s.best_len,
                      "cost",
                      Better::kLower,
                      std::nullopt,
                      std::nullopt,
                      "n=" + std::to_string(inst->dimension) + ", " + how};
    if (known->has_value()) {
      len_r.baseline_name = sop ? "best_known" : "tsplib_optimum";
      len_r.baseline_value = **known;
      gaps.push_back(s.sum_gap / s.runs);
      report.add({base + "_worst_gap", s.worst_gap, "%", Better::kLower, std::nullopt, std::nullopt,
                  "over " + std::to_string(s.runs) + " seeds; mean " + fmt(s.sum_gap / s.runs) +
                      " %, at best value " + std::to_string(s.optimal) + "/" +
                      std::to_string(s.runs)});
    }
    report.add(len_r);
    report.add({base + "_time_to_best", s.max_ttb_ms, "ms", Better::kLower, std::nullopt,
                std::nullopt,
                "max over seeds; mean " + fmt(s.sum_ttb_ms / s.runs) + " ms, cpu max " +
                    fmt(s.max_ttb_cpu) + " ms"});
  }
}

// ---------------------------------------------------------------- random ATSP

void random_atsp(common::BenchReport& report) {
  // n = 10: default (Held-Karp) and the heuristic alone vs brute force over 9! orders.
  {
    const int count = 10;
    double c_def = 0, t_def = 0, t_ils = 0, t_bf = 0, worst_ils_gap = 0;
    int mismatches = 0;
    for (int k = 0; k < count; ++k) {
      const auto c =
          planning::testing::random_exploration_matrix(10, 100u + static_cast<uint32_t>(k));
      planning::AtspResult def, ils;
      planning::testing::BruteForceResult bf;
      planning::AtspSolverConfig ils_cfg;
      ils_cfg.exact_max_nodes = 0;
      const Timed td = timed([&] { def = solve_atsp({}, c, AtspMode::kOpenPath); });
      t_def += td.wall_ms;
      c_def += td.cpu_ms;
      t_ils += timed([&] { ils = solve_atsp(ils_cfg, c, AtspMode::kOpenPath); }).wall_ms;
      t_bf += timed([&] { bf = planning::testing::brute_force_atsp(c, false); }).wall_ms;
      if (std::abs(def.length - bf.length) > 1e-9 * bf.length) ++mismatches;
      worst_ils_gap = std::max(worst_ils_gap, gap_pct(ils.length, bf.length));
    }
    report.add({"atsp_explore_n10_default_time", t_def / count, "ms", Better::kLower, "brute_force",
                t_bf / count,
                "open path, mean of " + std::to_string(count) + " (cpu " + fmt(c_def / count) +
                    " ms)" + "; Held-Karp; " + std::to_string(mismatches) +
                    " length mismatches vs brute force"});
    report.add({"atsp_explore_n10_ils_time", t_ils / count, "ms", Better::kLower, "brute_force",
                t_bf / count,
                "heuristic only; worst gap vs brute force " + fmt(worst_ils_gap) + " %"});
  }
  // n = 16: the heuristic (default) vs Held-Karp.
  {
    const int count = 10;
    double c_def = 0, t_def = 0, t_hk = 0, worst = 0;
    for (int k = 0; k < count; ++k) {
      const auto c =
          planning::testing::random_exploration_matrix(16, 200u + static_cast<uint32_t>(k));
      planning::AtspResult def, hk;
      planning::AtspSolverConfig hk_cfg;
      hk_cfg.exact_max_nodes = 16;
      const Timed td = timed([&] { def = solve_atsp({}, c, AtspMode::kOpenPath); });
      t_def += td.wall_ms;
      c_def += td.cpu_ms;
      t_hk += timed([&] { hk = solve_atsp(hk_cfg, c, AtspMode::kOpenPath); }).wall_ms;
      worst = std::max(worst, gap_pct(def.length, hk.length));
    }
    report.add({"atsp_explore_n16_default_time", t_def / count, "ms", Better::kLower, "held_karp",
                t_hk / count,
                "open path, mean of " + std::to_string(count) + " (cpu " + fmt(c_def / count) +
                    " ms)" + "; worst gap vs Held-Karp " + fmt(worst) + " %"});
  }
  // n = 30, 60: no exact solver at these sizes; quality against the best of 3 runs with
  // 10x the kicks.
  for (int n : {30, 60}) {
    const int count = 10;
    double c_def = 0, t_def = 0, t_long = 0, worst = 0, sum = 0;
    for (int k = 0; k < count; ++k) {
      const auto c =
          planning::testing::random_exploration_matrix(n, 300u + static_cast<uint32_t>(n * 10 + k));
      planning::AtspResult def;
      const Timed td = timed([&] { def = solve_atsp({}, c, AtspMode::kOpenPath); });
      t_def += td.wall_ms;
      c_def += td.cpu_ms;
      double ref = INFINITY;
      for (uint64_t seed = 11; seed <= 13; ++seed) {
        planning::AtspSolverConfig long_cfg;
        long_cfg.max_kicks = kLongRunFactor * planning::AtspSolverConfig{}.max_kicks;
        long_cfg.seed = seed;
        planning::AtspResult r;
        t_long += timed([&] { r = solve_atsp(long_cfg, c, AtspMode::kOpenPath); }).wall_ms / 3.0;
        ref = std::min(ref, r.length);
      }
      const double g = gap_pct(def.length, ref);
      worst = std::max(worst, g);
      sum += g;
    }
    const std::string base = "atsp_explore_n" + std::to_string(n);
    report.add({base + "_default_time", t_def / count, "ms", Better::kLower, std::nullopt,
                std::nullopt,
                "open path, mean of " + std::to_string(count) + " (cpu " + fmt(c_def / count) +
                    " ms); no exact baseline at this size; a 10x run takes " + fmt(t_long / count) +
                    " ms"});
    report.add({base + "_gap_vs_10x_run", sum / count, "%", Better::kLower, std::nullopt,
                std::nullopt,
                "mean over instances vs the best of 3 runs with 10x the kicks; worst " +
                    fmt(worst) + " %"});
  }
}

// Larger instances: 1 s wall budget; the gap is measured against the assignment lower
// bound, so it over-states the true gap.
void large_atsp(common::BenchReport& report) {
  const int n = 200, count = 3;
  double worst = 0.0, sum = 0.0;
  int64_t kicks = 0;
  const common::WallClock clock;
  for (int k = 0; k < count; ++k) {
    const auto c = planning::testing::random_uniform_matrix(n, 700u + static_cast<uint32_t>(k));
    const double lb = planning::testing::assignment_lower_bound(c);
    planning::AtspSolverConfig cfg;
    cfg.time_limit_s = 1.0;
    cfg.max_kicks = 100000000;
    auto r = planning::AtspSolver::create(cfg).value().solve(c, clock, AtspMode::kClosedTour);
    if (!r.ok()) throw std::runtime_error(r.error().message);
    const double g = gap_pct(r->length, lb);
    worst = std::max(worst, g);
    sum += g;
    kicks += r->kicks;
  }
  report.add({"atsp_uniform_n200_1s_gap_vs_ap_bound", worst, "%", Better::kLower, std::nullopt,
              std::nullopt,
              "worst of " + std::to_string(count) + " random uniform instances, mean " +
                  fmt(sum / count) + " %; upper bound on the gap to the optimum; " +
                  std::to_string(kicks / count) + " kicks/s"});
}

// ---------------------------------------------------------------- random SOP

void random_sop(common::BenchReport& report) {
  {
    const int count = 10;
    double c_def = 0, t_def = 0, t_bf = 0, t_ils = 0, worst_ils = 0;
    int mismatches = 0;
    for (int k = 0; k < count; ++k) {
      const auto p = planning::testing::random_sop(11, 400u + static_cast<uint32_t>(k), 4, 3);
      planning::SopResult def, ils;
      planning::testing::BruteForceResult bf;
      planning::SopSolverConfig ils_cfg;
      ils_cfg.exact_max_nodes = 0;
      const Timed td = timed([&] { def = solve_sop({}, p); });
      t_def += td.wall_ms;
      c_def += td.cpu_ms;
      t_ils += timed([&] { ils = solve_sop(ils_cfg, p); }).wall_ms;
      t_bf += timed([&] { bf = planning::testing::brute_force_sop(p); }).wall_ms;
      if (std::abs(def.cost - bf.length) > 1e-9 * bf.length) ++mismatches;
      worst_ils = std::max(worst_ils, gap_pct(ils.cost, bf.length));
    }
    report.add({"sop_explore_n11_default_time", t_def / count, "ms", Better::kLower, "brute_force",
                t_bf / count,
                "chain of 4 + 3 random precedences, mean of " + std::to_string(count) + " (cpu " +
                    fmt(c_def / count) + " ms)" + "; exact DP; " + std::to_string(mismatches) +
                    " mismatches vs brute force"});
    report.add({"sop_explore_n11_ils_time", t_ils / count, "ms", Better::kLower, "brute_force",
                t_bf / count, "heuristic only; worst gap vs brute force " + fmt(worst_ils) + " %"});
  }
  {
    const int count = 6, n = 30;
    double c_def = 0, t_def = 0, t_long = 0, worst = 0, sum = 0;
    for (int k = 0; k < count; ++k) {
      const auto p = planning::testing::random_sop(n, 500u + static_cast<uint32_t>(k), 8, 10);
      planning::SopResult def;
      const Timed td = timed([&] { def = solve_sop({}, p); });
      t_def += td.wall_ms;
      c_def += td.cpu_ms;
      double ref = INFINITY;
      for (uint64_t seed = 11; seed <= 13; ++seed) {
        planning::SopSolverConfig long_cfg;
        long_cfg.max_kicks = kLongRunFactor * planning::SopSolverConfig{}.max_kicks;
        long_cfg.seed = seed;
        planning::SopResult r;
        t_long += timed([&] { r = solve_sop(long_cfg, p); }).wall_ms / 3.0;
        ref = std::min(ref, r.cost);
      }
      const double g = gap_pct(def.cost, ref);
      worst = std::max(worst, g);
      sum += g;
    }
    report.add({"sop_explore_n30_default_time", t_def / count, "ms", Better::kLower, std::nullopt,
                std::nullopt,
                "chain of 8 + 10 random precedences, mean of " + std::to_string(count) + " (cpu " +
                    fmt(c_def / count) + " ms); no exact baseline at this size; a 10x run takes " +
                    fmt(t_long / count) + " ms"});
    report.add({"sop_explore_n30_gap_vs_10x_run", sum / count, "%", Better::kLower, std::nullopt,
                std::nullopt,
                "mean over instances vs the best of 3 runs with 10x the kicks; worst " +
                    fmt(worst) + " %"});
  }
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  std::string out, suite = "all", data = kDefaultData;
  int seeds = 5;
  try {
    for (common::ArgCursor a(args); a.next();) {
      if (a.is_help()) {
        std::cout << kHelp << kDefaultData << ")\n--seeds N    seeds per TSPLIB instance (5)\n"
                  << "--out FILE   also write the BenchReport JSON to FILE\n";
        return 0;
      } else if (a.is("--out")) {
        out = a.value();
      } else if (a.is("--suite")) {
        suite = a.value();
        if (suite != "tsp" && suite != "sop" && suite != "all") {
          throw std::invalid_argument("--suite must be tsp, sop or all, got '" + suite + "'");
        }
      } else if (a.is("--data")) {
        data = a.value();
      } else if (a.is("--seeds")) {
        const std::string v = a.value();
        size_t used = 0;
        try {
          seeds = std::stoi(v, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != v.size() || seeds < 1 || seeds > 100) {
          throw std::invalid_argument("--seeds must be an integer in [1, 100], got '" + v + "'");
        }
      } else {
        a.unknown();
      }
    }
  } catch (const std::invalid_argument& e) {
    std::cerr << "sage-bench-solvers: " << e.what() << "\n";
    return 2;
  }

  try {
    common::BenchReport report(suite == "all" ? "tsp_sop" : suite);
    const std::filesystem::path root = std::filesystem::path(data) / "tsplib";
    if (!std::filesystem::is_directory(root)) {
      std::cerr << "sage-bench-solvers: " << root.string()
                << " not found: TSPLIB rows skipped (see --data)\n";
    }
    if (suite == "tsp" || suite == "all") {
      std::vector<double> gaps;
      tsplib_suite(report, root / "atsp", false, seeds, gaps);
      if (!gaps.empty()) {
        double m = 0;
        for (double g : gaps) m += g;
        report.add({"atsp_tsplib_mean_gap", m / static_cast<double>(gaps.size()), "%",
                    Better::kLower, std::nullopt, std::nullopt,
                    "mean over instances of the mean gap over seeds"});
      }
      random_atsp(report);
      large_atsp(report);
    }
    if (suite == "sop" || suite == "all") {
      std::vector<double> gaps;
      tsplib_suite(report, root / "sop", true, seeds, gaps);
      if (!gaps.empty()) {
        double m = 0;
        for (double g : gaps) m += g;
        report.add({"sop_tsplib_mean_gap", m / static_cast<double>(gaps.size()), "%",
                    Better::kLower, std::nullopt, std::nullopt,
                    "mean over instances of the mean gap over seeds (vs best known)"});
      }
      random_sop(report);
    }
    report.print_table(std::cout);
    if (!out.empty()) {
      report.write_json(out);
      std::cout << "wrote " << out << "\n";
    }
  } catch (const std::exception& e) {
    std::cerr << "sage-bench-solvers: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
