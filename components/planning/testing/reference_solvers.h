// Reference implementations for the ATSP and SOP solvers (tests and benchmarks only):
// brute-force oracles over every permutation (std::next_permutation, so n <= ~11), the
// assignment-problem lower bound of an ATSP (Hungarian algorithm, written independently
// of the solver's), the random instance generators the tests and the benchmark share,
// and a clock that advances on every read.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

#include "components/common/clock.h"
#include "components/planning/atsp_solver.h"
#include "components/planning/sop_solver.h"

namespace sage::planning::testing {

// Advances by `step` every time it is read: a deterministic stand-in for a busy wall
// clock, to exercise time budgets without timing.
class TickingClock final : public common::Clock {
 public:
  explicit TickingClock(common::Duration step) : step_(step) {}
  common::Time now() const override {
    t_ += step_;
    return t_;
  }
  bool is_simulated() const override { return true; }
  bool wait_until(common::Time t, common::Duration) const override { return now() >= t; }
  void interrupt() override {}

 private:
  common::Duration step_;
  mutable common::Time t_;
};

struct BruteForceResult {
  std::vector<int> order;
  double length = std::numeric_limits<double>::infinity();
};

// Optimal closed tour (from `start`, returning) or open path (from `start`, free end).
inline BruteForceResult brute_force_atsp(const CostMatrix& c, bool closed, int start = 0) {
  const int n = c.size();
  std::vector<int> rest;
  for (int v = 0; v < n; ++v) {
    if (v != start) rest.push_back(v);
  }
  BruteForceResult best;
  do {
    double len = 0.0;
    int prev = start;
    for (int v : rest) {
      len += c(prev, v);
      prev = v;
    }
    if (closed && n > 1) len += c(prev, start);
    if (len < best.length) {
      best.length = len;
      best.order = {start};
      best.order.insert(best.order.end(), rest.begin(), rest.end());
    }
  } while (std::next_permutation(rest.begin(), rest.end()));
  return best;
}

// Optimal feasible SOP path; length = +inf if no order is feasible.
inline BruteForceResult brute_force_sop(const SopProblem& p) {
  const int n = p.cost.size();
  BruteForceResult best;
  if (n == 1) {
    best.order = {0};
    best.length = 0.0;
    return best;
  }
  std::vector<int> inner;
  for (int v = 1; v < n - 1; ++v) inner.push_back(v);
  std::vector<int> pos(static_cast<size_t>(n));
  do {
    pos[0] = 0;
    for (size_t i = 0; i < inner.size(); ++i)
      pos[static_cast<size_t>(inner[i])] = static_cast<int>(i) + 1;
    pos[static_cast<size_t>(n - 1)] = n - 1;
    bool ok = true;
    for (const Precedence& q : p.precedences) {
      if (pos[static_cast<size_t>(q.before)] > pos[static_cast<size_t>(q.after)]) {
        ok = false;
        break;
      }
    }
    if (!ok) continue;
    double len = 0.0;
    int prev = 0;
    for (int v : inner) {
      len += p.cost(prev, v);
      prev = v;
    }
    len += p.cost(prev, n - 1);
    if (len < best.length) {
      best.length = len;
      best.order = {0};
      best.order.insert(best.order.end(), inner.begin(), inner.end());
      best.order.push_back(n - 1);
    }
  } while (std::next_permutation(inner.begin(), inner.end()));
  return best;
}

// Assignment-problem lower bound of a closed ATSP tour: min sum c(i, s(i)) over
// permutations s without fixed points (every tour is such a permutation). O(n^3)
// shortest augmenting paths with potentials; the diagonal is replaced by a prohibitive
// cost. Tight (< ~1 %) on random uniform matrices, loose on structured ones.
inline double assignment_lower_bound(const CostMatrix& c) {
  const int n = c.size();
  if (n < 2) return 0.0;
  double big = 1.0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i != j) big = std::max(big, std::abs(c(i, j)));
    }
  }
  big *= 4.0 * n;
  auto cost = [&](int i, int j) { return i == j ? big : c(i, j); };
  const auto N = static_cast<size_t>(n);
  const double inf = std::numeric_limits<double>::infinity();
  // 1-based rows/columns; p[j] = row assigned to column j, way[j] = previous column.
  std::vector<double> u(N + 1, 0.0), v(N + 1, 0.0);
  std::vector<int> p(N + 1, 0), way(N + 1, 0);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::vector<double> minv(N + 1, inf);
    std::vector<char> used(N + 1, 0);
    do {
      used[static_cast<size_t>(j0)] = 1;
      const int i0 = p[static_cast<size_t>(j0)];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= n; ++j) {
        const auto J = static_cast<size_t>(j);
        if (used[J]) continue;
        const double cur = cost(i0 - 1, j - 1) - u[static_cast<size_t>(i0)] - v[J];
        if (cur < minv[J]) {
          minv[J] = cur;
          way[J] = j0;
        }
        if (minv[J] < delta) {
          delta = minv[J];
          j1 = j;
        }
      }
      for (int j = 0; j <= n; ++j) {
        const auto J = static_cast<size_t>(j);
        if (used[J]) {
          u[static_cast<size_t>(p[J])] += delta;
          v[J] -= delta;
        } else {
          minv[J] -= delta;
        }
      }
      j0 = j1;
    } while (p[static_cast<size_t>(j0)] != 0);
    do {
      const int j1 = way[static_cast<size_t>(j0)];
      p[static_cast<size_t>(j0)] = p[static_cast<size_t>(j1)];
      j0 = j1;
    } while (j0 != 0);
  }
  double total = 0.0;
  for (int j = 1; j <= n; ++j) total += cost(p[static_cast<size_t>(j)] - 1, j - 1);
  return total;
}

// "Euclidean-ish asymmetric" instance like an exploration cost matrix: points in a
// 20 x 20 x 3 m box, cost = distance x (1 + up to 30 % random per ordered pair) + 2 s per
// metre of climb. With `open_path_row0`, column 0 is 0 (FALCON's open-path trick).
inline CostMatrix random_exploration_matrix(int n, uint32_t seed, bool open_path_row0 = false) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> xy(0.0, 20.0), z(0.0, 3.0), u(0.0, 1.0);
  std::vector<double> px(static_cast<size_t>(n)), py(px), pz(px);
  for (int i = 0; i < n; ++i) {
    px[static_cast<size_t>(i)] = xy(rng);
    py[static_cast<size_t>(i)] = xy(rng);
    pz[static_cast<size_t>(i)] = z(rng);
  }
  CostMatrix c(n, 0.0);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      const size_t a = static_cast<size_t>(i), b = static_cast<size_t>(j);
      const double d = std::hypot(px[a] - px[b], py[a] - py[b], pz[a] - pz[b]);
      c.set(i, j, d * (1.0 + 0.3 * u(rng)) + 2.0 * std::max(0.0, pz[b] - pz[a]));
    }
  }
  if (open_path_row0) {
    for (int i = 0; i < n; ++i) c.set(i, 0, 0.0);
  }
  return c;
}

// Uniform random costs in [0, 100) (no structure; hardest for neighbour lists).
inline CostMatrix random_uniform_matrix(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 100.0);
  CostMatrix c(n, 0.0);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i != j) c.set(i, j, u(rng));
    }
  }
  return c;
}

// SOP with an exploration-like structure: a chain of `chain` random inner nodes that
// must be visited in a random order (the coverage path), plus `extra` random
// precedences consistent with one hidden random order (so always acyclic). Costs from
// random_exploration_matrix.
inline SopProblem random_sop(int n, uint32_t seed, int chain, int extra) {
  SopProblem p;
  p.cost = random_exploration_matrix(n, seed);
  std::mt19937 rng(seed * 7919u + 1u);
  const int inner = std::max(0, n - 2);
  std::vector<int> hidden(static_cast<size_t>(inner));  // a feasible order of inner nodes
  std::iota(hidden.begin(), hidden.end(), 1);
  std::shuffle(hidden.begin(), hidden.end(), rng);
  std::vector<size_t> idx(hidden.size());
  std::iota(idx.begin(), idx.end(), size_t{0});
  std::shuffle(idx.begin(), idx.end(), rng);
  idx.resize(std::min(static_cast<size_t>(std::max(chain, 0)), idx.size()));
  std::sort(idx.begin(), idx.end());
  for (size_t i = 0; i + 1 < idx.size(); ++i)
    p.precedences.push_back({hidden[idx[i]], hidden[idx[i + 1]]});
  if (inner >= 2) {
    std::uniform_int_distribution<size_t> pick(0, hidden.size() - 1);
    for (int e = 0; e < extra; ++e) {
      size_t a = pick(rng), b = pick(rng);
      if (a == b) continue;
      if (a > b) std::swap(a, b);
      p.precedences.push_back({hidden[a], hidden[b]});
    }
  }
  return p;
}

}  // namespace sage::planning::testing
