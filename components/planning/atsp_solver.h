// Asymmetric TSP on a real-valued cost matrix (FALCON's coverage path, see
// docs/falcon-reference.md §6): closed tours, and open paths with a fixed start and a
// free end (the exploration case: robot = start, no return).
//
//   AtspSolver solver = AtspSolver::create(config).value();
//   Result<AtspResult> r = solver.solve(cost, clock, AtspMode::kOpenPath, /*start=*/0);
//   // r->tour starts at `start`; r->length in the units of `cost`
//
// Algorithms (no integer scaling, costs are doubles; the diagonal is never read):
//  - n <= exact_max_nodes: Held-Karp dynamic programme over subsets, O(2^n n^2) time,
//    2^(n-1) (n-1) doubles of memory; proven optimal.
//  - otherwise: iterated local search (ILS).
//    Start: the better local optimum of nearest neighbour from `start` and, when
//    n <= assignment_max_nodes, of the assignment-problem solution (Hungarian, O(n^3))
//    with its cycles merged by Karp patching; the assignment cost is reported as a
//    lower bound.
//    Local search, for each queued node a (don't-look bits) and each of its
//    `neighbour_count` cheapest successors v with c(a, v) < c(a, a+), first improvement:
//      * segment swap ..a | a+..pred(v) | v..t | t+.. -> a -> v..t -> a+..pred(v) -> t+
//        (orientation-preserving 3-opt, contains Or-opt), best t;
//      * 2-opt a -> v, a+ -> v+ with a+..v reversed, the reversed path priced in O(1)
//        from prefix sums of forward and backward arc costs (exact for asymmetric costs).
//    Kick: orientation-preserving double bridge A B C D E -> A D C B E (4 arcs change;
//    one segment swap cannot undo it), segments of 1..kick_segment_max_nodes nodes.
//    Acceptance: the new tour if not longer than the current one, else revert. When
//    n <= restart_max_nodes: after restart_stall_kicks kicks without improvement, restart
//    from the best tour perturbed by restart_kicks kicks (small tours get trapped, e.g.
//    ftv44; on larger ones kicks keep finding local gains and restarts discard them:
//    measured 5-10 % worse on random n = 100-200).
//  - Open path: a closed tour on the matrix with column `start` set to 0 (returning to
//    the start is free), cut before the start.
// Stops at max_kicks kicks (deterministic) or when time_limit_s has elapsed on the
// injected clock, whichever comes first; with a seed and no time limit (or a clock that
// does not advance) the result is a pure function of the input. Always returns a valid
// tour for valid input: a passed deadline only cuts the improvement short (the Held-Karp
// DP falls back to the heuristic; nearest neighbour and the O(n^3) assignment always
// complete).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "components/common/clock.h"
#include "components/common/config_fwd.h"
#include "components/common/result.h"

namespace sage::planning {

// Dense n x n cost matrix, row-major; (i, j) = cost of going from i to j.
class CostMatrix {
 public:
  CostMatrix() = default;
  explicit CostMatrix(int n, double fill = 0.0);
  // Checks values.size() == n * n. Entries are checked for finiteness by the solvers.
  static common::Result<CostMatrix> from_row_major(int n, std::vector<double> values);

  int size() const { return n_; }
  double operator()(int i, int j) const { return c_[index(i, j)]; }
  void set(int i, int j, double v) { c_[index(i, j)] = v; }
  const std::vector<double>& row_major() const { return c_; }
  // Error naming the first NaN/infinite off-diagonal entry (the diagonal is never used).
  common::Status check_finite_off_diagonal() const;

 private:
  size_t index(int i, int j) const {
    return static_cast<size_t>(i) * static_cast<size_t>(n_) + static_cast<size_t>(j);
  }
  int n_ = 0;
  std::vector<double> c_;
};

enum class AtspMode {
  kClosedTour,  // visit all nodes and return to the start
  kOpenPath,    // start at `start`, visit all nodes, end anywhere (no return)
};

struct AtspSolverConfig {
  int exact_max_nodes = 13;            // Held-Karp when n <= this (0 = never); max 20 (80 MB)
  int neighbour_count = 10;            // candidate successors per node in the local search
  int assignment_max_nodes = 200;      // also start from the patched assignment when n <= this
  int64_t max_kicks = 1000;            // deterministic cap on iterated-local-search kicks
  int kick_segment_max_nodes = 15;     // each double-bridge segment has 1..this many nodes
  int64_t restart_stall_kicks = 20;    // kicks without improvement before a restart
  int restart_kicks = 6;               // random kicks applied to the best tour at a restart
  int restart_max_nodes = 100;         // restarts only when n <= this (see above)
  std::optional<double> time_limit_s;  // budget on the injected clock; unset = none
  uint64_t seed = 1;                   // kick randomness
};

void declare_config(AtspSolverConfig& c, common::ConfigDeclarer& d);

struct AtspResult {
  std::vector<int> tour;        // all n nodes once, tour[0] = start
  double length = 0.0;          // closed: includes the return edge; open: path only
  bool proven_optimal = false;  // Held-Karp completed (or n <= 3)
  // Assignment bound <= optimum (heuristic runs with n <= assignment_max_nodes).
  std::optional<double> lower_bound;
  int64_t kicks = 0;          // ILS iterations done
  int64_t kicks_at_best = 0;  // the kick that found the returned tour (0 = local search)
  std::string stop_reason;    // "exact", "max_kicks", "time_limit"
};

class AtspSolver {
 public:
  static common::Result<AtspSolver> create(const AtspSolverConfig& config);

  // Errors: empty or non-square matrix, non-finite off-diagonal entry, start out of
  // range. `clock` is read only when config.time_limit_s is set.
  common::Result<AtspResult> solve(const CostMatrix& cost, const common::Clock& clock,
                                   AtspMode mode = AtspMode::kClosedTour, int start = 0) const;

  const AtspSolverConfig& config() const { return config_; }

 private:
  explicit AtspSolver(const AtspSolverConfig& config) : config_(config) {}
  AtspSolverConfig config_;
};

// Helpers shared by the ATSP and SOP solvers (not part of the planner's API).
namespace solver_internal {

// SplitMix64: tiny, fast, and identical on every platform (std:: distributions are not).
class Rng {
 public:
  explicit Rng(uint64_t seed) : s_(seed) {}
  uint64_t next() {
    uint64_t z = (s_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // Uniform in [lo, hi] (hi >= lo); modulo bias < 2^-40 for the sizes used here.
  int uniform(int lo, int hi) {
    return lo + static_cast<int>(next() % static_cast<uint64_t>(hi - lo + 1));
  }

 private:
  uint64_t s_;
};

// A wall budget on an injected clock; never expires when no limit is set.
class Budget {
 public:
  Budget(const common::Clock& clock, std::optional<double> limit_s)
      : clock_(clock), enabled_(limit_s.has_value()) {
    if (enabled_) deadline_ = clock.now() + common::Duration::from_seconds(*limit_s);
  }
  bool expired() const { return enabled_ && clock_.now() >= deadline_; }

 private:
  const common::Clock& clock_;
  bool enabled_;
  common::Time deadline_;
};

// 1e-9 x the largest off-diagonal |cost| (at least 1e-9): gains below this are noise.
double improvement_epsilon(const CostMatrix& cost);

// Row-major n x n cost view used by the solvers' hot loops (no bounds checks).
struct Costs {
  const double* c;
  size_t n;
  double operator()(int i, int j) const {
    return c[static_cast<size_t>(i) * n + static_cast<size_t>(j)];
  }
};

}  // namespace solver_internal

// Length of `tour` (a permutation); closed adds the edge back to tour[0].
double tour_length(const CostMatrix& cost, const std::vector<int>& tour, bool closed);
// True iff `tour` contains each of 0..n-1 exactly once.
bool is_permutation_of_nodes(const std::vector<int>& tour, int n);

}  // namespace sage::planning
