// sage-sop: solve a TSPLIB SOP file (EXPLICIT, FULL_MATRIX, [j][i] = -1: i precedes j)
// with SAGE's SOP solver and print one JSON object.
#include <cmath>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "components/common/clock.h"
#include "components/planning/sop_solver.h"
#include "components/planning/solver_cli.h"
#include "components/planning/tsplib.h"

namespace {

using namespace sage;  // NOLINT: a short main

constexpr const char* kHelp = R"(usage: sage-sop FILE [--time-limit-ms T] [--max-kicks N] [--seed S]
Solves the sequential ordering problem in FILE (TSPLIB TYPE SOP, EXPLICIT, FULL_MATRIX;
the line after EDGE_WEIGHT_SECTION repeats the dimension; entry [j][i] = -1 means node
i must come before node j): the cheapest path from the first to the last node through
all nodes respecting every precedence. Prints one JSON object:
  {"name", "n", "cost", "order", "time_ms", "kicks", "kicks_at_best", "stop_reason",
   "proven_optimal", "best_known", "gap_pct"}
order is 0-based (TSPLIB node k is index k-1); time_ms is the wall time of the solve.
best_known and gap_pct = 100 (cost - best_known) / best_known appear when
best_known.csv next to FILE lists the instance.
  --time-limit-ms T  wall-clock budget for the heuristic (default 1000)
  --max-kicks N      deterministic cap on local-search kicks (default 20000)
  --seed S           random seed (default 1); same seed and no time-out: same order
n <= 16 is solved exactly (subset DP); larger n by iterated local search, which always
returns a feasible order. Cyclic precedences are reported as an error.
Exit status: 0 solved, 1 unreadable/invalid file or infeasible precedences, 2 bad
arguments.
)";


}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  planning::SolverCliArgs cli;
  try {
    cli = planning::parse_solver_cli(args, /*allow_open=*/false);
  } catch (const std::invalid_argument& e) {
    std::cerr << "sage-sop: " << e.what() << "\n";
    return 2;
  }
  if (cli.help) {
    std::cout << kHelp;
    return 0;
  }
  const std::string& file = cli.file;
  planning::SopSolverConfig cfg;
  cfg.time_limit_s = cli.time_limit_s;
  cfg.max_kicks = cli.max_kicks;
  cfg.seed = cli.seed;

  auto solver = planning::SopSolver::create(cfg);
  if (!solver.ok()) {
    std::cerr << "sage-sop: " << solver.error().message << "\n";
    return 2;
  }
  auto inst = planning::load_tsplib_file(file);
  if (!inst.ok()) {
    std::cerr << "sage-sop: " << inst.error().message << "\n";
    return 1;
  }
  if (inst->type != "SOP") {
    std::cerr << "sage-sop: " << file << " has TYPE " << inst->type << "; use sage-tsp\n";
    return 1;
  }
  auto problem = planning::sop_problem_from_tsplib(*inst);
  if (!problem.ok()) {
    std::cerr << "sage-sop: " << file << ": " << problem.error().message << "\n";
    return 1;
  }
  const common::WallClock clock;
  const common::Stopwatch watch;
  auto r = solver->solve(*problem, clock);
  const double ms = watch.elapsed().milliseconds();
  if (!r.ok()) {
    std::cerr << "sage-sop: " << file << ": " << r.error().message << "\n";
    return 1;
  }
  nlohmann::json j = {{"name", inst->name},
                      {"n", inst->dimension},
                      {"cost", r->cost},
                      {"order", r->order},
                      {"time_ms", ms},
                      {"kicks", r->kicks},
                      {"kicks_at_best", r->kicks_at_best},
                      {"stop_reason", r->stop_reason},
                      {"proven_optimal", r->proven_optimal}};
  auto known = planning::find_known_value(file, inst->name, "best_known.csv");
  if (!known.ok()) {
    std::cerr << "sage-sop: warning: " << known.error().message << "\n";
  } else if (known->has_value()) {
    const double best = **known;
    j["best_known"] = best;
    if (best != 0.0) j["gap_pct"] = 100.0 * (r->cost - best) / best;
  }
  std::cout << j.dump() << "\n";
  return 0;
}
