// Sequential ordering problem (FALCON's local path, docs/falcon-reference.md §7): the
// cheapest Hamiltonian path from node 0 to node n-1 on an asymmetric real-valued cost
// matrix such that every precedence "before comes (anywhere) before after" holds.
//
//   SopSolver solver = SopSolver::create(config).value();
//   Result<SopResult> r = solver.solve(problem, clock);
//   // r->order: 0, ..., n-1, all precedences respected; r->cost = sum of its arcs
//
// Algorithms (costs are doubles, no scaling):
//  - n <= exact_max_nodes: dynamic programme over the subsets of the n-2 inner nodes
//    that are closed under predecessors (others are never reached), O(2^(n-2) (n-2)^2)
//    time, 2^(n-2) (n-2) doubles; proven optimal.
//  - otherwise: iterated local search that never leaves the feasible set. Start: greedy
//    (cheapest next node whose predecessors are all placed). Local search, for each first
//    cut i in turn, the best of
//      * SOP-3-exchange: swap adjacent segments A B C D -> A C B D (contains Or-opt), legal
//        iff no node of B must precede a node of C;
//      * reversal of B, legal iff no precedence lies inside B (reversed arcs priced in
//        O(1) from prefix sums);
//    checked in O(1) per candidate by marking the successors of B as B grows (the k loop
//    stops at the first marked node) and pruned by an upper bound on the gain; until a
//    full round finds nothing. Kick: a random feasible orientation-preserving double
//    bridge A B C D E -> A D C B E (segments of 1..kick_segment_max_nodes nodes), else a
//    random feasible segment swap. Acceptance: not longer than the current order, else
//    revert; after restart_stall_kicks kicks without improvement, restart from the best
//    order perturbed by restart_kicks kicks.
// Never aborts: stops at max_kicks (deterministic), at time_limit_s on the injected
// clock, or when 64 random kick attempts in a row are infeasible (e.g. a fully ordered
// instance: stop_reason "no_feasible_kick"), and always returns
// a feasible order for a valid problem. Errors only for invalid input: bad indices,
// non-finite costs, precedence cycles (the cycle is named), anything required before
// node 0 or after node n-1.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "components/common/clock.h"
#include "components/common/config_fwd.h"
#include "components/common/result.h"
#include "components/planning/atsp_solver.h"
#include "components/planning/tsplib.h"

namespace sage::planning {

// `before` must be visited (not necessarily immediately) before `after`.
struct Precedence {
  int before = 0;
  int after = 0;
};

struct SopProblem {
  CostMatrix cost;                      // (i, j) = cost of the arc i -> j; n = cost.size()
  std::vector<Precedence> precedences;  // node 0 first and node n-1 last are implicit
};

// TSPLIB SOP: entry [j][i] = -1 means i precedes j (that arc's cost is set to 0: no
// feasible order uses it). Other negative entries are errors.
common::Result<SopProblem> sop_problem_from_tsplib(const TsplibInstance& instance);

struct SopSolverConfig {
  int exact_max_nodes = 16;            // subset DP when n <= this (0 = never); max 20 (37 MB)
  int64_t max_kicks = 1000;            // deterministic cap on iterated-local-search kicks
  int kick_segment_max_nodes = 5;      // each kick segment has 1..this many nodes
  int64_t restart_stall_kicks = 50;    // kicks without improvement before a restart
  int restart_kicks = 4;               // random kicks applied to the best order at a restart
  std::optional<double> time_limit_s;  // budget on the injected clock; unset = none
  uint64_t seed = 1;
};

void declare_config(SopSolverConfig& c, common::ConfigDeclarer& d);

struct SopResult {
  std::vector<int> order;       // order[0] = 0, order[n-1] = n-1, precedences respected
  double cost = 0.0;            // sum of the n-1 arcs
  bool proven_optimal = false;  // the DP completed
  int64_t kicks = 0;
  int64_t kicks_at_best = 0;
  std::string stop_reason;  // "exact", "max_kicks", "time_limit", "no_feasible_kick"
};

class SopSolver {
 public:
  static common::Result<SopSolver> create(const SopSolverConfig& config);

  // `clock` is read only when config.time_limit_s is set.
  common::Result<SopResult> solve(const SopProblem& problem, const common::Clock& clock) const;

  const SopSolverConfig& config() const { return config_; }

 private:
  explicit SopSolver(const SopSolverConfig& config) : config_(config) {}
  SopSolverConfig config_;
};

// Structural checks of a problem: indices, finite costs, start/end rules, acyclicity.
common::Status validate_sop_problem(const SopProblem& problem);
// Error naming the first violated rule: not a permutation, wrong first/last node, or a
// precedence (before, after) visited in the wrong order.
common::Status check_sop_order(const SopProblem& problem, const std::vector<int>& order);
// Sum of cost(order[i], order[i+1]).
double sop_path_cost(const CostMatrix& cost, const std::vector<int>& order);

}  // namespace sage::planning
