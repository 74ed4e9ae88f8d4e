#include "components/planning/sop_solver.h"

#include "components/common/config.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace sage::planning {

using common::Error;
using common::Result;
using common::Status;
using solver_internal::Budget;
using solver_internal::Costs;
using solver_internal::Rng;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();


// Direct predecessors of each node, without the implicit start (0) and end (n-1) rules.
std::vector<std::vector<int>> inner_predecessors(const SopProblem& p) {
  const int n = p.cost.size();
  std::vector<std::vector<int>> pred(static_cast<size_t>(n));
  for (const Precedence& q : p.precedences) {
    if (q.before == 0 || q.after == n - 1) continue;  // implied
    auto& v = pred[static_cast<size_t>(q.after)];
    if (std::find(v.begin(), v.end(), q.before) == v.end()) v.push_back(q.before);
  }
  for (auto& v : pred) std::sort(v.begin(), v.end());
  return pred;
}

// Subset DP over predecessor-closed sets of inner nodes 1..n-2 (bit b = node b+1).
// nullopt when the budget expires first.
std::optional<std::vector<int>> exact_dp(const Costs& c, const std::vector<std::vector<int>>& pred,
                                         const Budget& budget) {
  const int n = static_cast<int>(c.n);
  if (n <= 2) {
    std::vector<int> order;
    for (int v = 0; v < n; ++v) order.push_back(v);
    return order;
  }
  const size_t m = static_cast<size_t>(n - 2);
  std::vector<uint32_t> pm(m, 0);
  for (size_t b = 0; b < m; ++b) {
    for (int u : pred[b + 1]) pm[b] |= uint32_t{1} << (u - 1);
  }
  const size_t full = (size_t{1} << m) - 1;
  std::vector<double> dp((full + 1) * m, kInf);
  for (size_t b = 0; b < m; ++b) {
    if (pm[b] == 0) dp[(size_t{1} << b) * m + b] = c(0, static_cast<int>(b) + 1);
  }
  for (size_t mask = 1; mask < full; ++mask) {
    if ((mask & 1023) == 0 && budget.expired()) return std::nullopt;
    const double* row = &dp[mask * m];
    for (size_t b = 0; b < m; ++b) {
      const double v = row[b];
      if (v == kInf) continue;  // also skips every b outside mask
      const int from = static_cast<int>(b) + 1;
      for (size_t x = 0; x < m; ++x) {
        if ((mask >> x & 1) || (pm[x] & ~mask) != 0) continue;
        double& slot = dp[(mask | size_t{1} << x) * m + x];
        const double cand = v + c(from, static_cast<int>(x) + 1);
        if (cand < slot) slot = cand;
      }
    }
  }
  size_t last = m;
  double best = kInf;
  for (size_t b = 0; b < m; ++b) {
    const double v = dp[full * m + b] + c(static_cast<int>(b) + 1, n - 1);
    if (dp[full * m + b] != kInf && v < best) {
      best = v;
      last = b;
    }
  }
  // Acyclic precedences always admit an order, so `last` is set.
  std::vector<int> rev{n - 1};
  size_t mask = full;
  size_t b = last;
  while (true) {
    rev.push_back(static_cast<int>(b) + 1);
    const size_t prev = mask ^ (size_t{1} << b);
    if (prev == 0) break;
    const double target = dp[mask * m + b];
    size_t pick = m;
    double err = kInf;
    for (size_t a = 0; a < m; ++a) {
      if (!(prev >> a & 1) || dp[prev * m + a] == kInf) continue;
      const double e =
          std::abs(dp[prev * m + a] + c(static_cast<int>(a) + 1, static_cast<int>(b) + 1) - target);
      if (e < err) {
        err = e;
        pick = a;
      }
    }
    mask = prev;
    b = pick;
  }
  rev.push_back(0);
  return std::vector<int>(rev.rbegin(), rev.rend());
}

// Greedy: repeatedly append the cheapest inner node whose predecessors are placed.
std::vector<int> greedy_order(const Costs& c, const std::vector<std::vector<int>>& pred) {
  const int n = static_cast<int>(c.n);
  std::vector<int> missing(c.n, 0);
  std::vector<std::vector<int>> succ(c.n);
  for (int v = 1; v < n - 1; ++v) {
    missing[static_cast<size_t>(v)] = static_cast<int>(pred[static_cast<size_t>(v)].size());
    for (int u : pred[static_cast<size_t>(v)]) succ[static_cast<size_t>(u)].push_back(v);
  }
  std::vector<char> placed(c.n, 0);
  std::vector<int> order{0};
  int cur = 0;
  for (int step = 0; step < n - 2; ++step) {
    int pick = -1;
    for (int v = 1; v < n - 1; ++v) {
      if (placed[static_cast<size_t>(v)] || missing[static_cast<size_t>(v)] != 0) continue;
      if (pick < 0 || c(cur, v) < c(cur, pick)) pick = v;
    }
    placed[static_cast<size_t>(pick)] = 1;
    for (int s : succ[static_cast<size_t>(pick)]) --missing[static_cast<size_t>(s)];
    order.push_back(pick);
    cur = pick;
  }
  order.push_back(n - 1);
  return order;
}

// Feasibility-preserving local search and kicks on a path t[0] = 0 .. t[n-1] = n-1.
class SopSearch {
 public:
  SopSearch(const Costs& c, const std::vector<std::vector<int>>& pred, double eps)
      : c_(c),
        pred_(pred),
        n_(static_cast<int>(c.n)),
        eps_(eps),
        mark_(c.n, 0),
        buf_(c.n),
        hmax_(c.n, 0.0),
        row_min_(c.n, kInf),
        succ_(c.n) {
    for (int v = 0; v < n_; ++v) {
      for (int u : pred[static_cast<size_t>(v)]) succ_[static_cast<size_t>(u)].push_back(v);
    }
    for (int u = 0; u < n_; ++u) {
      for (int v = 0; v < n_; ++v) {
        if (u != v)
          row_min_[static_cast<size_t>(u)] = std::min(row_min_[static_cast<size_t>(u)], c(u, v));
      }
    }
  }

  void set_order(const std::vector<int>& order) {
    t_ = order;
    reindex();
  }
  const std::vector<int>& order() const { return t_; }

  // Best-improvement per first cut, cycling over cuts until a full round finds nothing.
  // Returns the total gain.
  double improve(const Budget& budget) {
    double total = 0.0;
    if (n_ < 4) return total;  // fewer than 2 inner nodes: nothing to reorder
    int idle = 0;
    int i = 0;
    const int last_i = n_ - 4;  // i <= n-4 so that j <= n-3, k <= n-2
    size_t steps = 0;
    // Every applied move gains > eps, so this terminates; the cap only guards against
    // pathological rounding.
    size_t moves_left = 1000 * static_cast<size_t>(n_) + 10000;
    while (idle <= last_i && moves_left > 0) {
      if ((++steps & 15) == 0 && budget.expired()) break;
      const double g = best_swap_from(i);
      if (g > 0.0) {
        total += g;
        idle = 0;
        --moves_left;
      } else {
        ++idle;
      }
      i = i == last_i ? 0 : i + 1;
    }
    return total;
  }

  // A random feasible kick; returns the length change, or nullopt if none was found.
  std::optional<double> kick(Rng& rng, int max_segment) {
    const int inner = n_ - 2;
    if (inner < 2) return std::nullopt;
    // Double bridge over three segments (needs >= 3 inner nodes), then segment swaps.
    for (int attempt = 0; attempt < 64; ++attempt) {
      const bool bridge = attempt < 32 && inner >= 3;
      const int parts = bridge ? 3 : 2;
      const int lmax = std::max(1, std::min(max_segment, inner / parts));
      const int l1 = rng.uniform(1, lmax), l2 = rng.uniform(1, lmax);
      const int l3 = bridge ? rng.uniform(1, lmax) : 0;
      const int span = l1 + l2 + l3;
      if (span > inner) continue;
      const int p = rng.uniform(0, inner - span);  // t[p] = last node before B
      const int b0 = p + 1, c0 = b0 + l1, d0 = c0 + l2, e0 = d0 + l3;
      if (!segments_feasible(b0, c0, d0, e0)) continue;
      double delta;
      size_t w = 0;
      if (bridge) {
        delta = c(t(p), t(d0)) + c(t(e0 - 1), t(c0)) + c(t(d0 - 1), t(b0)) + c(t(c0 - 1), t(e0)) -
                c(t(p), t(b0)) - c(t(c0 - 1), t(c0)) - c(t(d0 - 1), t(d0)) - c(t(e0 - 1), t(e0));
        for (int q = d0; q < e0; ++q) buf_[w++] = t(q);
        for (int q = c0; q < d0; ++q) buf_[w++] = t(q);
        for (int q = b0; q < c0; ++q) buf_[w++] = t(q);
      } else {
        delta = c(t(p), t(c0)) + c(t(d0 - 1), t(b0)) + c(t(c0 - 1), t(d0)) - c(t(p), t(b0)) -
                c(t(c0 - 1), t(c0)) - c(t(d0 - 1), t(d0));
        for (int q = c0; q < d0; ++q) buf_[w++] = t(q);
        for (int q = b0; q < c0; ++q) buf_[w++] = t(q);
      }
      std::copy_n(buf_.begin(), w, t_.begin() + b0);
      reindex();
      return delta;
    }
    return std::nullopt;
  }

 private:
  int t(int i) const { return t_[static_cast<size_t>(i)]; }
  double c(int a, int b) const { return c_(a, b); }

  // Reordering the consecutive segments [b0, c0), [c0, d0), [d0, e0) (the last may be
  // empty) into reverse segment order is feasible iff no node of an earlier segment
  // must precede a node of a later one.
  bool segments_feasible(int b0, int c0, int d0, int e0) {
    const uint64_t in_b = ++stamp_, in_c = ++stamp_;  // fresh marks
    for (int q = b0; q < c0; ++q) mark_[static_cast<size_t>(t(q))] = in_b;
    for (int q = c0; q < d0; ++q) {
      for (int u : pred_[static_cast<size_t>(t(q))]) {
        if (mark_[static_cast<size_t>(u)] == in_b) return false;
      }
    }
    for (int q = c0; q < d0; ++q) mark_[static_cast<size_t>(t(q))] = in_c;
    for (int q = d0; q < e0; ++q) {
      for (int u : pred_[static_cast<size_t>(t(q))]) {
        const uint64_t mk = mark_[static_cast<size_t>(u)];
        if (mk == in_b || mk == in_c) return false;
      }
    }
    return true;
  }

  // Prefix sums of forward / backward arc costs along the path.
  void reindex() {
    fwd_.resize(static_cast<size_t>(n_));
    bwd_.resize(static_cast<size_t>(n_));
    fwd_[0] = bwd_[0] = 0.0;
    for (int q = 0; q + 1 < n_; ++q) {
      fwd_[static_cast<size_t>(q) + 1] = fwd_[static_cast<size_t>(q)] + c(t(q), t(q + 1));
      bwd_[static_cast<size_t>(q) + 1] = bwd_[static_cast<size_t>(q)] + c(t(q + 1), t(q));
    }
  }

  // Best improving feasible move with the first cut after t[i], applied:
  //  - segment swap of B = t[i+1..j] and C = t[j+1..k];
  //  - reversal of B (feasible iff no precedence inside B; the arcs inside B change
  //    direction, priced in O(1) from the prefix sums).
  // B grows with j, and the direct successors of B's nodes are marked (checking direct
  // precedences suffices: an indirect one x < z < y has z between x and y, so inside B
  // or C). A marked node joining C ends the k loop (every larger C contains it); a
  // marked node joining B ends the reversals. Returns the gain, 0 if none.
  double best_swap_from(int i) {
    const int a = t(i), ap = t(i + 1);
    const double d_i = c(a, ap);
    double best = eps_;
    int best_j = -1, best_k = -1;  // best_k < 0: reversal of t[i+1..best_j]
    bool rev_blocked = false;
    // h[k] = c(t[k], t[k+1]) - c(t[k], a+): the part of a swap's gain that depends on k
    // only; hmax_[q] = max over k >= q.
    hmax_[static_cast<size_t>(n_) - 1] = -kInf;
    for (int k = n_ - 2; k > i; --k) {
      const double h = c(t(k), t(k + 1)) - c(t(k), ap);
      hmax_[static_cast<size_t>(k)] = std::max(h, hmax_[static_cast<size_t>(k) + 1]);
    }
    ++stamp_;
    for (int j = i + 1; j <= n_ - 2; ++j) {
      const int bj = t(j), bj1 = t(j + 1);
      // t[j] joins B; it is a successor of an earlier B node iff it is marked.
      if (mark_[static_cast<size_t>(bj)] == stamp_) rev_blocked = true;
      for (int w : succ_[static_cast<size_t>(bj)]) mark_[static_cast<size_t>(w)] = stamp_;
      if (!rev_blocked && j > i + 1) {
        const auto I = static_cast<size_t>(i + 1), J = static_cast<size_t>(j);
        const double g =
            d_i + c(bj, bj1) - c(a, bj) - c(ap, bj1) + (fwd_[J] - fwd_[I]) - (bwd_[J] - bwd_[I]);
        if (g > best) {
          best = g;
          best_j = j;
          best_k = -1;
        }
      }
      if (j > n_ - 3) break;  // C needs a node before the end
      const double g1 = d_i + c(bj, bj1) - c(a, bj1);
      // Bound: g = g1 + h[k] - c(bj, t[k+1]) <= g1 + max_{k > j} h[k] - min_row(bj).
      if (g1 + hmax_[static_cast<size_t>(j) + 1] - row_min_[static_cast<size_t>(bj)] <= best) {
        continue;
      }
      for (int k = j + 1; k <= n_ - 2; ++k) {
        const int tk = t(k), tk1 = t(k + 1);
        // tk joins C: it must not be a successor of a node of B (then neither can any
        // larger C, which contains it too).
        if (mark_[static_cast<size_t>(tk)] == stamp_) break;
        const double g = g1 + c(tk, tk1) - c(tk, ap) - c(bj, tk1);
        if (g > best) {
          best = g;
          best_j = j;
          best_k = k;
        }
      }
    }
    if (best_j < 0) return 0.0;
    if (best_k < 0) {
      std::reverse(t_.begin() + i + 1, t_.begin() + best_j + 1);
    } else {
      size_t w = 0;
      for (int q = best_j + 1; q <= best_k; ++q) buf_[w++] = t(q);
      for (int q = i + 1; q <= best_j; ++q) buf_[w++] = t(q);
      std::copy_n(buf_.begin(), w, t_.begin() + i + 1);
    }
    reindex();
    return best;
  }

  Costs c_;
  const std::vector<std::vector<int>>& pred_;
  int n_;
  double eps_;
  std::vector<int> t_;
  std::vector<uint64_t> mark_;
  uint64_t stamp_ = 0;
  std::vector<int> buf_;
  std::vector<double> fwd_, bwd_;       // fwd_[q] = sum of c(t[p], t[p+1]) for p < q; bwd_ reversed
  std::vector<double> hmax_;            // per first cut, see best_swap_from()
  std::vector<double> row_min_;         // min_v c(u, v): bound on any arc leaving u
  std::vector<std::vector<int>> succ_;  // direct successors (inverse of pred_)
};

// One cycle of the precedence graph (after Kahn's algorithm left `stuck` nodes), as
// "a -> b -> ... -> a".
std::string describe_cycle(int n, const std::vector<std::vector<int>>& succ,
                           const std::vector<char>& stuck) {
  // Every stuck node has a stuck predecessor; walk predecessors until a repeat.
  std::vector<std::vector<int>> pred(static_cast<size_t>(n));
  for (int u = 0; u < n; ++u) {
    for (int v : succ[static_cast<size_t>(u)]) {
      if (stuck[static_cast<size_t>(u)] && stuck[static_cast<size_t>(v)]) {
        pred[static_cast<size_t>(v)].push_back(u);
      }
    }
  }
  int v = 0;
  while (!stuck[static_cast<size_t>(v)]) ++v;
  std::vector<int> seen_at(static_cast<size_t>(n), -1);
  std::vector<int> walk;
  while (seen_at[static_cast<size_t>(v)] < 0) {
    seen_at[static_cast<size_t>(v)] = static_cast<int>(walk.size());
    walk.push_back(v);
    v = pred[static_cast<size_t>(v)].front();
  }
  std::vector<int> cycle(walk.begin() + seen_at[static_cast<size_t>(v)], walk.end());
  std::reverse(cycle.begin(), cycle.end());  // predecessor walk -> "before -> after"
  std::rotate(cycle.begin(), std::min_element(cycle.begin(), cycle.end()), cycle.end());
  std::string s;
  for (int x : cycle) s += std::to_string(x) + " -> ";
  return s + std::to_string(cycle.front());
}

}  // namespace

Result<SopProblem> sop_problem_from_tsplib(const TsplibInstance& instance) {
  const int n = instance.dimension;
  SopProblem p;
  std::vector<double> w = instance.weights;
  if (w.size() != static_cast<size_t>(n) * static_cast<size_t>(n)) {
    return Error{"SOP " + instance.name + ": matrix has " + std::to_string(w.size()) +
                 " entries, expected " + std::to_string(n) + " x " + std::to_string(n)};
  }
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      double& v = w[static_cast<size_t>(j) * static_cast<size_t>(n) + static_cast<size_t>(i)];
      if (v == -1.0) {
        if (i == j) {
          return Error{"SOP " + instance.name + ": entry [" + std::to_string(j) + "][" +
                       std::to_string(i) + "] = -1 would make node " + std::to_string(i) +
                       " precede itself"};
        }
        p.precedences.push_back({i, j});
        v = 0.0;
      } else if (v < 0.0) {
        return Error{"SOP " + instance.name + ": entry [" + std::to_string(j) + "][" +
                     std::to_string(i) + "] = " + std::to_string(v) +
                     " is negative (only -1, a precedence mark, is allowed)"};
      }
    }
  }
  p.cost = CostMatrix::from_row_major(n, std::move(w)).value();
  return p;
}

void declare_config(SopSolverConfig& c, common::ConfigDeclarer& d) {
  d.name("SopSolverConfig");
  d.field("exact_max_nodes", c.exact_max_nodes, "nodes").in_range(0, 20);
  d.field("max_kicks", c.max_kicks, "kicks").at_least(0);
  d.field("kick_segment_max_nodes", c.kick_segment_max_nodes, "nodes").in_range(1, 100000);
  d.field("restart_stall_kicks", c.restart_stall_kicks, "kicks").at_least(1);
  d.field("restart_kicks", c.restart_kicks, "kicks").in_range(0, 1000);
  d.field("time_limit_s", c.time_limit_s, "s").at_least(0.0);
  d.field("seed", c.seed);
}

Result<SopSolver> SopSolver::create(const SopSolverConfig& config) {
  if (Status s = common::validate(config); !s.ok()) {
    return Error{"SopSolverConfig: " + s.error().message};
  }
  return SopSolver(config);
}

Status validate_sop_problem(const SopProblem& p) {
  const int n = p.cost.size();
  if (n == 0) return Error{"SOP: empty cost matrix"};
  if (Status s = p.cost.check_finite_off_diagonal(); !s.ok()) {
    return Error{"SOP: " + s.error().message};
  }
  std::vector<std::vector<int>> succ(static_cast<size_t>(n));
  std::vector<int> indeg(static_cast<size_t>(n), 0);
  for (const Precedence& q : p.precedences) {
    const std::string pair =
        "(" + std::to_string(q.before) + " before " + std::to_string(q.after) + ")";
    if (q.before < 0 || q.before >= n || q.after < 0 || q.after >= n) {
      return Error{"SOP: precedence " + pair + " names a node outside [0, " + std::to_string(n) +
                   ")"};
    }
    if (q.before == q.after) return Error{"SOP: precedence " + pair + " is a cycle"};
    if (q.after == 0) {
      return Error{"SOP: precedence " + pair + " is infeasible: node 0 is the start"};
    }
    if (q.before == n - 1) {
      return Error{"SOP: precedence " + pair + " is infeasible: node " + std::to_string(n - 1) +
                   " is the end"};
    }
    succ[static_cast<size_t>(q.before)].push_back(q.after);
    ++indeg[static_cast<size_t>(q.after)];
  }
  // Kahn's algorithm; whatever is left lies on or behind a cycle.
  std::vector<int> queue;
  for (int v = 0; v < n; ++v) {
    if (indeg[static_cast<size_t>(v)] == 0) queue.push_back(v);
  }
  for (size_t h = 0; h < queue.size(); ++h) {
    for (int w : succ[static_cast<size_t>(queue[h])]) {
      if (--indeg[static_cast<size_t>(w)] == 0) queue.push_back(w);
    }
  }
  if (queue.size() != static_cast<size_t>(n)) {
    std::vector<char> stuck(static_cast<size_t>(n), 1);
    for (int v : queue) stuck[static_cast<size_t>(v)] = 0;
    return Error{"SOP: precedences are cyclic (infeasible): " + describe_cycle(n, succ, stuck)};
  }
  return common::ok_status();
}

Status check_sop_order(const SopProblem& p, const std::vector<int>& order) {
  const int n = p.cost.size();
  if (!is_permutation_of_nodes(order, n)) {
    return Error{"SOP order: not a permutation of the " + std::to_string(n) + " nodes"};
  }
  if (order.front() != 0) return Error{"SOP order: starts at " + std::to_string(order.front())};
  if (order.back() != n - 1) return Error{"SOP order: ends at " + std::to_string(order.back())};
  std::vector<int> pos(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) pos[static_cast<size_t>(order[static_cast<size_t>(i)])] = i;
  for (const Precedence& q : p.precedences) {
    if (pos[static_cast<size_t>(q.before)] > pos[static_cast<size_t>(q.after)]) {
      return Error{"SOP order: " + std::to_string(q.before) + " must come before " +
                   std::to_string(q.after)};
    }
  }
  return common::ok_status();
}

double sop_path_cost(const CostMatrix& cost, const std::vector<int>& order) {
  return tour_length(cost, order, /*closed=*/false);
}

Result<SopResult> SopSolver::solve(const SopProblem& problem, const common::Clock& clock) const {
  if (Status s = validate_sop_problem(problem); !s.ok()) return s.error();
  const int n = problem.cost.size();
  const Costs c{problem.cost.row_major().data(), static_cast<size_t>(n)};
  const std::vector<std::vector<int>> pred = inner_predecessors(problem);
  const Budget budget(clock, config_.time_limit_s);

  SopResult result;
  auto finish = [&](std::vector<int> order) {
    result.cost = sop_path_cost(problem.cost, order);
    result.order = std::move(order);
    return result;
  };
  if (n <= std::max(config_.exact_max_nodes, 4)) {
    if (auto order = exact_dp(c, pred, budget)) {
      result.proven_optimal = true;
      result.stop_reason = "exact";
      return finish(std::move(*order));
    }
  }

  const double eps = solver_internal::improvement_epsilon(problem.cost);
  SopSearch ls(c, pred, eps);
  ls.set_order(greedy_order(c, pred));
  ls.improve(budget);
  std::vector<int> best_order = ls.order();
  double best = sop_path_cost(problem.cost, best_order);
  double cur = best;
  int64_t since_improve = 0;
  std::vector<int> saved;
  Rng rng(config_.seed);
  result.stop_reason = "max_kicks";
  while (result.kicks < config_.max_kicks) {
    if (budget.expired()) {
      result.stop_reason = "time_limit";
      break;
    }
    saved = ls.order();
    const std::optional<double> delta = ls.kick(rng, config_.kick_segment_max_nodes);
    if (!delta) {
      result.stop_reason = "no_feasible_kick";
      break;
    }
    ++result.kicks;
    const double next = cur + *delta - ls.improve(budget);
    since_improve = next < cur - eps ? 0 : since_improve + 1;
    if (next <= cur + eps) {
      cur = next;
      if (cur < best - eps) {
        best_order = ls.order();
        best = sop_path_cost(problem.cost, best_order);  // re-summed: no drift
        cur = best;
        result.kicks_at_best = result.kicks;
      }
    } else {
      ls.set_order(saved);
    }
    if (since_improve >= config_.restart_stall_kicks) {
      since_improve = 0;
      ls.set_order(best_order);
      for (int q = 0; q < config_.restart_kicks; ++q) ls.kick(rng, config_.kick_segment_max_nodes);
      ls.improve(budget);
      cur = sop_path_cost(problem.cost, ls.order());
    }
  }
  return finish(std::move(best_order));
}

}  // namespace sage::planning
