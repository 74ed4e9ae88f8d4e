#include "components/planning/atsp_solver.h"

#include "components/common/config.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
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


// Held-Karp over the nodes other than `base`: dp[mask][j] = cheapest path from base
// through exactly `mask`, ending at others[j]. Returns the optimal closed tour from base,
// or nullopt when the budget expires first.
std::optional<std::vector<int>> held_karp(const Costs& c, int base, const Budget& budget) {
  const int n = static_cast<int>(c.n);
  if (n == 1) return std::vector<int>{base};
  std::vector<int> others;
  for (int v = 0; v < n; ++v) {
    if (v != base) others.push_back(v);
  }
  const size_t m = others.size();
  const size_t full = (size_t{1} << m) - 1;
  std::vector<double> dp((full + 1) * m, kInf);
  for (size_t j = 0; j < m; ++j) dp[(size_t{1} << j) * m + j] = c(base, others[j]);
  for (size_t mask = 1; mask <= full; ++mask) {
    if ((mask & 1023) == 0 && budget.expired()) return std::nullopt;
    const double* row = &dp[mask * m];
    for (size_t j = 0; j < m; ++j) {
      if (!(mask >> j & 1)) continue;
      const double v = row[j];
      if (v == kInf) continue;
      const int from = others[j];
      for (size_t k = 0; k < m; ++k) {
        if (mask >> k & 1) continue;
        double& slot = dp[(mask | size_t{1} << k) * m + k];
        const double cand = v + c(from, others[k]);
        if (cand < slot) slot = cand;
      }
    }
  }
  size_t last = 0;
  double best = kInf;
  for (size_t j = 0; j < m; ++j) {
    const double v = dp[full * m + j] + c(others[j], base);
    if (v < best) {
      best = v;
      last = j;
    }
  }
  // Backtrack: the predecessor is the node whose extension reproduces the value.
  std::vector<int> rev;
  size_t mask = full;
  size_t j = last;
  while (true) {
    rev.push_back(others[j]);
    const size_t prev = mask ^ (size_t{1} << j);
    if (prev == 0) break;
    const double target = dp[mask * m + j];
    size_t pick = m;
    double err = kInf;
    for (size_t i = 0; i < m; ++i) {
      if (!(prev >> i & 1)) continue;
      const double e = std::abs(dp[prev * m + i] + c(others[i], others[j]) - target);
      if (e < err) {
        err = e;
        pick = i;
      }
    }
    mask = prev;
    j = pick;
  }
  std::vector<int> tour{base};
  tour.insert(tour.end(), rev.rbegin(), rev.rend());
  return tour;
}

double closed_length(const Costs& c, const std::vector<int>& t) {
  double len = 0.0;
  for (size_t i = 0; i < t.size(); ++i) len += c(t[i], t[(i + 1) % t.size()]);
  return len;
}

// Assignment problem (Hungarian algorithm, shortest augmenting paths with potentials,
// O(n^3)): the cheapest successor function succ[i] != i. Returns succ and its cost, a
// lower bound on every closed tour.
std::pair<std::vector<int>, double> solve_assignment(const Costs& c) {
  const int n = static_cast<int>(c.n);
  const auto N = c.n;
  double big = 1.0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i != j) big = std::max(big, std::abs(c(i, j)));
    }
  }
  big *= 4.0 * n;  // > any assignment without fixed points
  auto cost = [&](int i, int j) { return i == j ? big : c(i, j); };
  // 1-based rows / columns; col_row[j] = row assigned to column j; way = previous column.
  std::vector<double> u(N + 1, 0.0), v(N + 1, 0.0), minv(N + 1);
  std::vector<int> col_row(N + 1, 0), way(N + 1, 0);
  std::vector<char> used(N + 1);
  for (int i = 1; i <= n; ++i) {
    col_row[0] = i;
    size_t j0 = 0;
    std::fill(minv.begin(), minv.end(), kInf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const int i0 = col_row[j0];
      double delta = kInf;
      size_t j1 = 0;
      for (size_t j = 1; j <= N; ++j) {
        if (used[j]) continue;
        const double cur =
            cost(i0 - 1, static_cast<int>(j) - 1) - u[static_cast<size_t>(i0)] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = static_cast<int>(j0);
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (size_t j = 0; j <= N; ++j) {
        if (used[j]) {
          u[static_cast<size_t>(col_row[j])] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (col_row[j0] != 0);
    do {
      const auto j1 = static_cast<size_t>(way[j0]);
      col_row[j0] = col_row[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int> succ(N);
  double total = 0.0;
  for (size_t j = 1; j <= N; ++j) {
    const int row = col_row[j] - 1;
    succ[static_cast<size_t>(row)] = static_cast<int>(j) - 1;
    total += cost(row, static_cast<int>(j) - 1);
  }
  return {std::move(succ), total};
}

// Karp's patching: merge the cycles of a successor function into one tour, always
// joining the largest cycle with the cycle (and the pair of arcs) that costs least:
// arcs (a, a') in one cycle and (b, b') in the other become (a, b') and (b, a').
std::vector<int> patch_cycles(const Costs& c, std::vector<int> succ) {
  const size_t n = c.n;
  std::vector<int> cycle_of(n, -1);
  int cycles = 0;
  for (size_t v = 0; v < n; ++v) {
    if (cycle_of[v] >= 0) continue;
    for (int w = static_cast<int>(v); cycle_of[static_cast<size_t>(w)] < 0;
         w = succ[static_cast<size_t>(w)]) {
      cycle_of[static_cast<size_t>(w)] = cycles;
    }
    ++cycles;
  }
  std::vector<int> size(static_cast<size_t>(cycles), 0);
  for (int id : cycle_of) ++size[static_cast<size_t>(id)];
  while (cycles > 1) {
    const int big_id = static_cast<int>(std::max_element(size.begin(), size.end()) - size.begin());
    double best = kInf;
    int ba = -1, bb = -1;
    for (size_t a = 0; a < n; ++a) {
      if (cycle_of[a] != big_id) continue;
      const int a2 = succ[a];
      for (size_t b = 0; b < n; ++b) {
        if (cycle_of[b] == big_id || size[static_cast<size_t>(cycle_of[b])] == 0) continue;
        const int b2 = succ[b];
        const int ai = static_cast<int>(a), bi = static_cast<int>(b);
        const double d = c(ai, b2) + c(bi, a2) - c(ai, a2) - c(bi, b2);
        if (d < best) {
          best = d;
          ba = ai;
          bb = bi;
        }
      }
    }
    const int other = cycle_of[static_cast<size_t>(bb)];
    for (size_t v = 0; v < n; ++v) {
      if (cycle_of[v] == other) cycle_of[v] = big_id;
    }
    size[static_cast<size_t>(big_id)] += size[static_cast<size_t>(other)];
    size[static_cast<size_t>(other)] = 0;
    std::swap(succ[static_cast<size_t>(ba)], succ[static_cast<size_t>(bb)]);
    --cycles;
  }
  std::vector<int> tour;
  tour.reserve(n);
  int v = 0;
  for (size_t k = 0; k < n; ++k) {
    tour.push_back(v);
    v = succ[static_cast<size_t>(v)];
  }
  return tour;
}

std::vector<int> nearest_neighbour(const Costs& c, int start) {
  const int n = static_cast<int>(c.n);
  std::vector<char> used(c.n, 0);
  std::vector<int> tour{start};
  used[static_cast<size_t>(start)] = 1;
  int cur = start;
  for (int step = 1; step < n; ++step) {
    int pick = -1;
    double best = kInf;
    for (int v = 0; v < n; ++v) {
      if (used[static_cast<size_t>(v)]) continue;
      if (pick < 0 || c(cur, v) < best) {
        best = c(cur, v);
        pick = v;
      }
    }
    used[static_cast<size_t>(pick)] = 1;
    tour.push_back(pick);
    cur = pick;
  }
  return tour;
}

// Orientation-preserving local search on a closed tour stored as an array (n >= 4).
class SegmentSwapSearch {
 public:
  SegmentSwapSearch(const Costs& c, int neighbours, double eps)
      : c_(c), n_(static_cast<int>(c.n)), eps_(eps), pos_(c.n), buf_(c.n), queued_(c.n, 0) {
    k_ = std::min(neighbours, n_ - 1);
    nbr_.resize(c.n * static_cast<size_t>(k_));
    std::vector<int> order;
    for (int a = 0; a < n_; ++a) {
      order.clear();
      for (int v = 0; v < n_; ++v) {
        if (v != a) order.push_back(v);
      }
      std::stable_sort(order.begin(), order.end(),
                       [&](int x, int y) { return c_(a, x) < c_(a, y); });
      std::copy_n(order.begin(), k_, nbr_.begin() + static_cast<ptrdiff_t>(a) * k_);
    }
  }

  void set_tour(const std::vector<int>& t) {
    t_ = t;
    reindex();
  }
  const std::vector<int>& tour() const { return t_; }

  void activate_all() {
    for (int v : t_) activate(v);
  }

  // Applies improving moves until no queued node yields one (or the budget expires).
  // Returns the total gain (old length - new length).
  double improve(const Budget& budget) {
    double gain = 0.0;
    size_t steps = 0;
    // Every applied move gains > eps, so the search terminates; the cap only guards
    // against pathological rounding (never reached in practice).
    size_t moves_left = 1000 * static_cast<size_t>(n_) + 10000;
    while (head_ < queue_.size() && moves_left > 0) {
      if ((++steps & 63) == 0 && budget.expired()) break;
      const int a = queue_[head_++];
      queued_[static_cast<size_t>(a)] = 0;
      const double g = try_move(a);
      if (g > 0.0) --moves_left;
      gain += g;
      if (head_ > 4096 && head_ * 2 > queue_.size()) {  // compact the FIFO
        queue_.erase(queue_.begin(), queue_.begin() + static_cast<ptrdiff_t>(head_));
        head_ = 0;
      }
    }
    return gain;
  }

  // Random orientation-preserving double bridge A B C D E -> A D C B E. Returns the
  // length change (new - old).
  double kick(Rng& rng, int max_segment) {
    const int lmax = std::max(1, std::min(max_segment, (n_ - 1) / 3));
    const int l1 = rng.uniform(1, lmax), l2 = rng.uniform(1, lmax), l3 = rng.uniform(1, lmax);
    const int p = rng.uniform(0, n_ - 1);
    const int a = at(p), b0 = at(p + 1), b1 = at(p + l1), c0 = at(p + l1 + 1);
    const int c1 = at(p + l1 + l2), d0 = at(p + l1 + l2 + 1), d1 = at(p + l1 + l2 + l3);
    const int e0 = at(p + l1 + l2 + l3 + 1);
    const double delta = c_(a, d0) + c_(d1, c0) + c_(c1, b0) + c_(b1, e0) - c_(a, b0) - c_(b1, c0) -
                         c_(c1, d0) - c_(d1, e0);
    size_t w = 0;
    const int rest = n_ - l1 - l2 - l3;
    for (int i = 0; i < rest; ++i) buf_[w++] = at(p + l1 + l2 + l3 + 1 + i);  // E..A
    for (int i = 0; i < l3; ++i) buf_[w++] = at(p + l1 + l2 + 1 + i);         // D
    for (int i = 0; i < l2; ++i) buf_[w++] = at(p + l1 + 1 + i);              // C
    for (int i = 0; i < l1; ++i) buf_[w++] = at(p + 1 + i);                   // B
    commit();
    for (int v : {a, b0, b1, c0, c1, d0, d1, e0}) activate(v);
    return delta;
  }

 private:
  int at(int i) const { return t_[static_cast<size_t>(((i % n_) + n_) % n_)]; }
  int pos(int v) const { return pos_[static_cast<size_t>(v)]; }

  void activate(int v) {
    if (queued_[static_cast<size_t>(v)]) return;
    queued_[static_cast<size_t>(v)] = 1;
    queue_.push_back(v);
  }

  void commit() {
    t_.assign(buf_.begin(), buf_.end());
    reindex();
  }

  // Positions and the prefix sums of forward / backward edge costs along the tour.
  void reindex() {
    fwd_.resize(static_cast<size_t>(n_) + 1);
    bwd_.resize(static_cast<size_t>(n_) + 1);
    fwd_[0] = bwd_[0] = 0.0;
    for (int i = 0; i < n_; ++i) {
      const int u = t_[static_cast<size_t>(i)];
      const int w = t_[static_cast<size_t>(i + 1 == n_ ? 0 : i + 1)];
      pos_[static_cast<size_t>(u)] = i;
      fwd_[static_cast<size_t>(i) + 1] = fwd_[static_cast<size_t>(i)] + c_(u, w);
      bwd_[static_cast<size_t>(i) + 1] = bwd_[static_cast<size_t>(i)] + c_(w, u);
    }
  }

  // Sum over the tour edges t[q] -> t[q+1], q = s .. e-1 (cyclic, s != e), of
  // (forward - backward) cost: what reversing the path t[s..e] saves inside it.
  double reversal_saving(int s, int e) const {
    const auto S = static_cast<size_t>(s), E = static_cast<size_t>(e);
    if (s <= e) return (fwd_[E] - fwd_[S]) - (bwd_[E] - bwd_[S]);
    const auto N = static_cast<size_t>(n_);
    return (fwd_[N] - fwd_[S] + fwd_[E]) - (bwd_[N] - bwd_[S] + bwd_[E]);
  }

  // For each candidate successor v of a = t[i] with c(a, v) < c(a, a+), two moves:
  //  - segment swap (no reversal), cuts after a, bj = pred(v) and tk:
  //      ..a | a+..bj | v..tk | tk1..  ->  a -> v..tk -> a+..bj -> tk1  (best k);
  //  - 2-opt: a -> v, a+ -> v+, the path a+..v reversed; its internal cost change is
  //    O(1) from the prefix sums (valid for asymmetric costs).
  // Applies the better one if it gains; returns the gain, 0 if none.
  double try_move(int a) {
    const int i = pos(a);
    const int ap = at(i + 1);
    const double d_a = c_(a, ap);
    const int* cand = &nbr_[static_cast<size_t>(a) * static_cast<size_t>(k_)];
    for (int r = 0; r < k_; ++r) {
      const int v = cand[r];
      const double g1 = d_a - c_(a, v);
      if (g1 <= eps_) break;  // candidates are sorted by c(a, v)
      if (v == ap) continue;
      const int jv = pos(v);
      const int bj = at(jv - 1);
      const int vn = at(jv + 1);
      const double g2 = g1 + c_(bj, v);
      double best = eps_;
      int best_k = -1;
      // C = t[jv..k]; the rest t[k+1..i] must keep a, so k stops before i.
      for (int k = jv; k != i; k = (k + 1 == n_ ? 0 : k + 1)) {
        const int tk = t_[static_cast<size_t>(k)];
        const int tk1 = t_[static_cast<size_t>(k + 1 == n_ ? 0 : k + 1)];
        const double g = g2 + c_(tk, tk1) - c_(tk, ap) - c_(bj, tk1);
        if (g > best) {
          best = g;
          best_k = k;
        }
      }
      const double g_2opt = g1 + c_(v, vn) - c_(ap, vn) + reversal_saving((i + 1) % n_, jv);
      size_t w = 0;
      if (g_2opt > best) {
        // New cyclic order: v+ .. a, then v .. a+ (reversed).
        const int len_seg = ((jv - (i + 1)) % n_ + n_) % n_ + 1;
        for (int s = 0; s < n_ - len_seg; ++s) buf_[w++] = at(jv + 1 + s);
        for (int s = 0; s < len_seg; ++s) buf_[w++] = at(jv - s);
        commit();
        for (int x : {a, ap, v, vn}) activate(x);
        return g_2opt;
      }
      if (best_k < 0) continue;
      const int tk = at(best_k), tk1 = at(best_k + 1);
      // New cyclic order: tk1 .. a, v .. tk, ap .. bj.
      const int len_c = ((best_k - jv) % n_ + n_) % n_ + 1;
      const int len_b = ((jv - 1 - (i + 1)) % n_ + n_) % n_ + 1;
      const int len_r = n_ - len_b - len_c;
      for (int s = 0; s < len_r; ++s) buf_[w++] = at(best_k + 1 + s);
      for (int s = 0; s < len_c; ++s) buf_[w++] = at(jv + s);
      for (int s = 0; s < len_b; ++s) buf_[w++] = at(i + 1 + s);
      commit();
      for (int x : {a, ap, bj, v, tk, tk1}) activate(x);
      return best;
    }
    return 0.0;
  }

  Costs c_;
  int n_;
  double eps_;
  int k_ = 0;
  std::vector<int> nbr_;  // n x k_ cheapest successors, ascending cost
  std::vector<int> t_, pos_, buf_;
  std::vector<double> fwd_, bwd_;  // prefix sums of c(t[q], t[q+1]) and c(t[q+1], t[q])
  std::vector<int> queue_;
  size_t head_ = 0;
  std::vector<char> queued_;
};

}  // namespace

// ---------------------------------------------------------------- CostMatrix

CostMatrix::CostMatrix(int n, double fill)
    : n_(std::max(n, 0)), c_(static_cast<size_t>(n_) * static_cast<size_t>(n_), fill) {}

Result<CostMatrix> CostMatrix::from_row_major(int n, std::vector<double> values) {
  if (n < 0) return Error{"cost matrix: negative size " + std::to_string(n)};
  const size_t want = static_cast<size_t>(n) * static_cast<size_t>(n);
  if (values.size() != want) {
    return Error{"cost matrix: " + std::to_string(n) + " x " + std::to_string(n) + " needs " +
                 std::to_string(want) + " values, got " + std::to_string(values.size())};
  }
  CostMatrix m;
  m.n_ = n;
  m.c_ = std::move(values);
  return m;
}

Status CostMatrix::check_finite_off_diagonal() const {
  for (int i = 0; i < n_; ++i) {
    for (int j = 0; j < n_; ++j) {
      if (i != j && !std::isfinite((*this)(i, j))) {
        return Error{"cost matrix: entry (" + std::to_string(i) + ", " + std::to_string(j) +
                     ") is " + std::to_string((*this)(i, j)) + "; costs must be finite"};
      }
    }
  }
  return common::ok_status();
}

double solver_internal::improvement_epsilon(const CostMatrix& cost) {
  double m = 1.0;
  for (int i = 0; i < cost.size(); ++i) {
    for (int j = 0; j < cost.size(); ++j) {
      if (i != j) m = std::max(m, std::abs(cost(i, j)));
    }
  }
  return 1e-9 * m;
}

double tour_length(const CostMatrix& cost, const std::vector<int>& tour, bool closed) {
  double len = 0.0;
  for (size_t i = 0; i + 1 < tour.size(); ++i) len += cost(tour[i], tour[i + 1]);
  if (closed && tour.size() > 1) len += cost(tour.back(), tour.front());
  return len;
}

bool is_permutation_of_nodes(const std::vector<int>& tour, int n) {
  if (n < 0 || tour.size() != static_cast<size_t>(n)) return false;
  std::vector<char> seen(static_cast<size_t>(n), 0);
  for (int v : tour) {
    if (v < 0 || v >= n || seen[static_cast<size_t>(v)]) return false;
    seen[static_cast<size_t>(v)] = 1;
  }
  return true;
}

// ---------------------------------------------------------------- AtspSolver

void declare_config(AtspSolverConfig& c, common::ConfigDeclarer& d) {
  d.name("AtspSolverConfig");
  d.field("exact_max_nodes", c.exact_max_nodes, "nodes").in_range(0, 20);
  d.field("neighbour_count", c.neighbour_count, "nodes").in_range(1, 1000);
  d.field("assignment_max_nodes", c.assignment_max_nodes, "nodes").at_least(0);
  d.field("max_kicks", c.max_kicks, "kicks").at_least(0);
  d.field("kick_segment_max_nodes", c.kick_segment_max_nodes, "nodes").in_range(1, 100000);
  d.field("restart_stall_kicks", c.restart_stall_kicks, "kicks").at_least(1);
  d.field("restart_kicks", c.restart_kicks, "kicks").in_range(0, 1000);
  d.field("restart_max_nodes", c.restart_max_nodes, "nodes").at_least(0);
  d.field("time_limit_s", c.time_limit_s, "s").at_least(0.0);
  d.field("seed", c.seed);
}

Result<AtspSolver> AtspSolver::create(const AtspSolverConfig& config) {
  if (Status s = common::validate(config); !s.ok()) {
    return Error{"AtspSolverConfig: " + s.error().message};
  }
  return AtspSolver(config);
}

Result<AtspResult> AtspSolver::solve(const CostMatrix& cost, const common::Clock& clock,
                                     AtspMode mode, int start) const {
  const int n = cost.size();
  if (n == 0) return Error{"ATSP: empty cost matrix"};
  if (start < 0 || start >= n) {
    return Error{"ATSP: start node " + std::to_string(start) + " out of range [0, " +
                 std::to_string(n) + ")"};
  }
  if (Status s = cost.check_finite_off_diagonal(); !s.ok())
    return Error{"ATSP: " + s.error().message};

  const bool open = mode == AtspMode::kOpenPath;
  // Open path = closed tour where returning to the start is free.
  std::vector<double> work = cost.row_major();
  if (open) {
    for (int i = 0; i < n; ++i) {
      work[static_cast<size_t>(i) * static_cast<size_t>(n) + static_cast<size_t>(start)] = 0.0;
    }
  }
  const Costs c{work.data(), static_cast<size_t>(n)};
  const Budget budget(clock, config_.time_limit_s);

  AtspResult result;
  auto finish = [&](std::vector<int> tour) {
    std::rotate(tour.begin(), std::find(tour.begin(), tour.end(), start), tour.end());
    result.length = tour_length(cost, tour, !open);
    result.tour = std::move(tour);
    return result;
  };

  if (n <= std::max(config_.exact_max_nodes, 3)) {
    if (auto tour = held_karp(c, start, budget)) {
      result.proven_optimal = true;
      result.stop_reason = "exact";
      return finish(std::move(*tour));
    }
    // Budget expired inside the DP (only possible for larger exact_max_nodes): fall back.
  }

  const double eps = solver_internal::improvement_epsilon(cost);
  SegmentSwapSearch ls(c, config_.neighbour_count, eps);
  // Start: the better local optimum from nearest neighbour and from the patched
  // assignment (strong on unstructured costs, where nearest neighbour is weak).
  ls.set_tour(nearest_neighbour(c, start));
  ls.activate_all();
  ls.improve(budget);
  std::vector<int> best_tour = ls.tour();
  double best = closed_length(c, best_tour);
  if (n <= config_.assignment_max_nodes && !budget.expired()) {
    auto [succ, bound] = solve_assignment(c);
    result.lower_bound = bound;
    ls.set_tour(patch_cycles(c, std::move(succ)));
    ls.activate_all();
    ls.improve(budget);
    const double len = closed_length(c, ls.tour());
    if (len < best) {
      best = len;
      best_tour = ls.tour();
    } else {
      ls.set_tour(best_tour);
    }
  }
  double cur = best;
  std::vector<int> saved;
  Rng rng(config_.seed);
  result.stop_reason = "max_kicks";
  int64_t since_improve = 0;
  const bool restarts = n <= config_.restart_max_nodes;
  while (result.kicks < config_.max_kicks) {
    if (budget.expired()) {
      result.stop_reason = "time_limit";
      break;
    }
    ++result.kicks;
    saved = ls.tour();
    double next = cur + ls.kick(rng, config_.kick_segment_max_nodes);
    next -= ls.improve(budget);
    since_improve = next < cur - eps ? 0 : since_improve + 1;
    if (next <= cur + eps) {
      cur = next;
      if (cur < best - eps) {
        best_tour = ls.tour();
        best = closed_length(c, best_tour);  // re-summed: no drift
        cur = best;
        result.kicks_at_best = result.kicks;
      }
    } else {
      ls.set_tour(saved);
    }
    if (restarts && since_improve >= config_.restart_stall_kicks) {
      since_improve = 0;
      ls.set_tour(best_tour);
      for (int q = 0; q < config_.restart_kicks; ++q) ls.kick(rng, config_.kick_segment_max_nodes);
      ls.improve(budget);
      cur = closed_length(c, ls.tour());
    }
  }
  return finish(std::move(best_tour));
}

}  // namespace sage::planning
