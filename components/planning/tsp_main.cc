// sage-tsp: solve a TSPLIB ATSP/TSP file (EXPLICIT, FULL_MATRIX) with SAGE's ATSP solver
// and print one JSON object.
#include <cmath>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "components/common/clock.h"
#include "components/planning/atsp_solver.h"
#include "components/planning/solver_cli.h"
#include "components/planning/tsplib.h"

namespace {

using namespace sage;  // NOLINT: a short main

constexpr const char* kHelp =
    R"(usage: sage-tsp FILE [--time-limit-ms T] [--max-kicks N] [--seed S] [--open]
Solves the asymmetric TSP in FILE (TSPLIB, EDGE_WEIGHT_TYPE EXPLICIT, FULL_MATRIX;
costs are read as real numbers) and prints one JSON object:
  {"name", "n", "mode", "length", "tour", "time_ms", "kicks", "kicks_at_best",
   "stop_reason", "proven_optimal", "lower_bound", "optimal_known", "gap_pct"}
tour is 0-based (TSPLIB node k is index k-1) and starts at node 0; time_ms is the
wall time of the solve; lower_bound (heuristic runs only) is the assignment bound, <=
the optimum. optimal_known and gap_pct = 100 (length - optimal) / optimal appear only
for closed tours whose instance is listed in optima.csv next to FILE.
  --time-limit-ms T  wall-clock budget for the heuristic (default 1000)
  --max-kicks N      deterministic cap on local-search kicks (default 20000)
  --seed S           random seed (default 1); same seed and no time-out: same tour
  --open             open path from node 0 without the return edge
n <= 13 is solved exactly (Held-Karp); larger n by iterated local search.
Exit status: 0 solved, 1 unreadable/invalid file, 2 bad arguments.
)";


}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  planning::SolverCliArgs cli;
  try {
    cli = planning::parse_solver_cli(args, /*allow_open=*/true);
  } catch (const std::invalid_argument& e) {
    std::cerr << "sage-tsp: " << e.what() << "\n";
    return 2;
  }
  if (cli.help) {
    std::cout << kHelp;
    return 0;
  }
  const std::string& file = cli.file;
  planning::AtspSolverConfig cfg;
  cfg.time_limit_s = cli.time_limit_s;
  cfg.max_kicks = cli.max_kicks;
  cfg.seed = cli.seed;
  const bool open = cli.open;

  auto solver = planning::AtspSolver::create(cfg);
  if (!solver.ok()) {
    std::cerr << "sage-tsp: " << solver.error().message << "\n";
    return 2;
  }
  auto inst = planning::load_tsplib_file(file);
  if (!inst.ok()) {
    std::cerr << "sage-tsp: " << inst.error().message << "\n";
    return 1;
  }
  if (inst->type == "SOP") {
    std::cerr << "sage-tsp: " << file << " is a SOP instance; use sage-sop\n";
    return 1;
  }
  auto cost = planning::CostMatrix::from_row_major(inst->dimension, inst->weights);
  const common::WallClock clock;
  const common::Stopwatch watch;
  auto r = solver->solve(cost.value(), clock,
                         open ? planning::AtspMode::kOpenPath : planning::AtspMode::kClosedTour);
  const double ms = watch.elapsed().milliseconds();
  if (!r.ok()) {
    std::cerr << "sage-tsp: " << file << ": " << r.error().message << "\n";
    return 1;
  }
  nlohmann::json j = {{"name", inst->name},
                      {"n", inst->dimension},
                      {"mode", open ? "open_path" : "closed_tour"},
                      {"length", r->length},
                      {"tour", r->tour},
                      {"time_ms", ms},
                      {"kicks", r->kicks},
                      {"kicks_at_best", r->kicks_at_best},
                      {"stop_reason", r->stop_reason},
                      {"proven_optimal", r->proven_optimal}};
  if (r->lower_bound) j["lower_bound"] = *r->lower_bound;
  if (!open) {
    auto known = planning::find_known_value(file, inst->name, "optima.csv");
    if (!known.ok()) {
      std::cerr << "sage-tsp: warning: " << known.error().message << "\n";
    } else if (known->has_value()) {
      const double opt = **known;
      j["optimal_known"] = opt;
      if (opt != 0.0) j["gap_pct"] = 100.0 * (r->length - opt) / opt;
    }
  }
  std::cout << j.dump() << "\n";
  return 0;
}
