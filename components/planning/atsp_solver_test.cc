#include "components/planning/atsp_solver.h"

#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "components/planning/testing/reference_solvers.h"
#include "components/planning/tsplib.h"

namespace sage::planning {
namespace {

namespace fs = std::filesystem;
using testing::brute_force_atsp;
using testing::random_exploration_matrix;
using testing::random_uniform_matrix;
using testing::TickingClock;

const common::ManualClock kClock;  // never advances: only the kick cap stops the ILS

AtspSolver make_solver(AtspSolverConfig cfg = {}) { return AtspSolver::create(cfg).value(); }

AtspResult solve_ok(const AtspSolver& s, const CostMatrix& c, AtspMode mode, int start = 0,
                    const common::Clock& clock = kClock) {
  auto r = s.solve(c, clock, mode, start);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return r.ok() ? r.value() : AtspResult{};
}

// Structural checks every result must pass.
void expect_valid(const CostMatrix& c, const AtspResult& r, AtspMode mode, int start) {
  ASSERT_TRUE(is_permutation_of_nodes(r.tour, c.size()));
  EXPECT_EQ(r.tour.front(), start);
  EXPECT_NEAR(r.length, tour_length(c, r.tour, mode == AtspMode::kClosedTour),
              1e-9 * (1.0 + std::abs(r.length)));
}

TEST(AtspSolver, RejectsBadConfigAndInput) {
  AtspSolverConfig bad;
  bad.neighbour_count = 0;
  EXPECT_FALSE(AtspSolver::create(bad).ok());
  bad = {};
  bad.exact_max_nodes = 25;
  auto e = AtspSolver::create(bad);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.error().message.find("exact_max_nodes"), std::string::npos) << e.error().message;
  bad = {};
  bad.time_limit_s = -1.0;
  EXPECT_FALSE(AtspSolver::create(bad).ok());

  const AtspSolver s = make_solver();
  EXPECT_FALSE(s.solve(CostMatrix(), kClock).ok());
  CostMatrix c = random_uniform_matrix(5, 1);
  EXPECT_FALSE(s.solve(c, kClock, AtspMode::kClosedTour, 5).ok());
  EXPECT_FALSE(s.solve(c, kClock, AtspMode::kClosedTour, -1).ok());
  c.set(2, 3, std::numeric_limits<double>::quiet_NaN());
  auto r = s.solve(c, kClock);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("(2, 3)"), std::string::npos) << r.error().message;
  c.set(2, 3, std::numeric_limits<double>::infinity());
  EXPECT_FALSE(s.solve(c, kClock).ok());
  EXPECT_FALSE(CostMatrix::from_row_major(3, std::vector<double>(8, 0.0)).ok());
}

TEST(AtspSolver, DiagonalIsNeverRead) {
  CostMatrix c = random_uniform_matrix(11, 3);
  const double best = brute_force_atsp(c, true).length;
  for (int i = 0; i < 11; ++i) c.set(i, i, std::numeric_limits<double>::quiet_NaN());
  AtspSolverConfig heuristic;
  heuristic.exact_max_nodes = 0;
  for (const AtspSolver& s : {make_solver(), make_solver(heuristic)}) {
    const AtspResult r = solve_ok(s, c, AtspMode::kClosedTour);
    expect_valid(c, r, AtspMode::kClosedTour, 0);
    EXPECT_NEAR(r.length, best, 1e-9 * best);
  }
}

TEST(AtspSolver, TinyInstances) {
  const AtspSolver s = make_solver();
  CostMatrix one(1, 5.0);
  AtspResult r = solve_ok(s, one, AtspMode::kClosedTour);
  EXPECT_EQ(r.tour, std::vector<int>{0});
  EXPECT_EQ(r.length, 0.0);
  CostMatrix two(2, 0.0);
  two.set(0, 1, 3.0);
  two.set(1, 0, 4.0);
  EXPECT_DOUBLE_EQ(solve_ok(s, two, AtspMode::kClosedTour).length, 7.0);
  r = solve_ok(s, two, AtspMode::kOpenPath, 1);
  EXPECT_EQ(r.tour, (std::vector<int>{1, 0}));
  EXPECT_DOUBLE_EQ(r.length, 4.0);
  // n = 3..5 with the heuristic alone (exact_max_nodes = 0; n <= 3 is always exact).
  AtspSolverConfig heuristic;
  heuristic.exact_max_nodes = 0;
  const AtspSolver h = make_solver(heuristic);
  for (int n = 3; n <= 5; ++n) {
    const CostMatrix c = random_uniform_matrix(n, 40u + static_cast<uint32_t>(n));
    for (AtspMode mode : {AtspMode::kClosedTour, AtspMode::kOpenPath}) {
      const AtspResult hr = solve_ok(h, c, mode, n - 1);
      expect_valid(c, hr, mode, n - 1);
      EXPECT_NEAR(hr.length, brute_force_atsp(c, mode == AtspMode::kClosedTour, n - 1).length,
                  1e-9);
    }
  }
}

TEST(AtspSolver, FindsTheHiddenCheapCycle) {
  // Arcs along a random cyclic order cost 1, all others 10: the optimum is that order.
  for (int n : {8, 30, 70}) {
    std::mt19937 rng(static_cast<uint32_t>(n));
    std::vector<int> order(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) order[static_cast<size_t>(i)] = i;
    std::shuffle(order.begin(), order.end(), rng);
    CostMatrix c(n, 10.0);
    for (int i = 0; i < n; ++i) {
      c.set(order[static_cast<size_t>(i)], order[static_cast<size_t>((i + 1) % n)], 1.0);
    }
    const AtspSolver s = make_solver();
    const AtspResult closed = solve_ok(s, c, AtspMode::kClosedTour);
    expect_valid(c, closed, AtspMode::kClosedTour, 0);
    EXPECT_DOUBLE_EQ(closed.length, n);
    const AtspResult open = solve_ok(s, c, AtspMode::kOpenPath, order[0]);
    expect_valid(c, open, AtspMode::kOpenPath, order[0]);
    EXPECT_DOUBLE_EQ(open.length, n - 1);
    EXPECT_EQ(open.tour, order);
  }
}

TEST(AtspSolver, ExactEqualsBruteForce) {
  const AtspSolver s = make_solver();
  for (int n = 2; n <= 9; ++n) {
    for (uint32_t k = 0; k < 6; ++k) {
      const uint32_t seed = 100u * static_cast<uint32_t>(n) + k;
      const CostMatrix c =
          k % 2 ? random_uniform_matrix(n, seed) : random_exploration_matrix(n, seed);
      const int start = static_cast<int>(k) % n;
      for (AtspMode mode : {AtspMode::kClosedTour, AtspMode::kOpenPath}) {
        const bool closed = mode == AtspMode::kClosedTour;
        const AtspResult r = solve_ok(s, c, mode, start);
        expect_valid(c, r, mode, start);
        EXPECT_TRUE(r.proven_optimal);
        EXPECT_EQ(r.stop_reason, "exact");
        const double opt = brute_force_atsp(c, closed, start).length;
        EXPECT_NEAR(r.length, opt, 1e-9 * (1.0 + opt)) << "n=" << n << " k=" << k;
      }
    }
  }
}

TEST(AtspSolver, NegativeCostsAreFine) {
  CostMatrix c = random_uniform_matrix(8, 77);
  for (int i = 0; i < 8; ++i) c.set(i, (i + 3) % 8, -50.0);
  const double opt = brute_force_atsp(c, true).length;
  AtspSolverConfig heuristic;
  heuristic.exact_max_nodes = 0;
  EXPECT_NEAR(solve_ok(make_solver(), c, AtspMode::kClosedTour).length, opt, 1e-9);
  EXPECT_NEAR(solve_ok(make_solver(heuristic), c, AtspMode::kClosedTour).length, opt, 1e-9);
}

TEST(AtspSolver, HeuristicMatchesBruteForceOnSmallInstances) {
  AtspSolverConfig cfg;
  cfg.exact_max_nodes = 0;  // force the iterated local search
  const AtspSolver s = make_solver(cfg);
  int checked = 0;
  for (int n = 6; n <= 10; ++n) {
    for (uint32_t k = 0; k < 5; ++k) {
      const uint32_t seed = 1000u * static_cast<uint32_t>(n) + k;
      const CostMatrix c =
          k % 2 ? random_uniform_matrix(n, seed) : random_exploration_matrix(n, seed);
      for (AtspMode mode : {AtspMode::kClosedTour, AtspMode::kOpenPath}) {
        const bool closed = mode == AtspMode::kClosedTour;
        const AtspResult r = solve_ok(s, c, mode, 0);
        expect_valid(c, r, mode, 0);
        EXPECT_FALSE(r.proven_optimal);
        const double opt = brute_force_atsp(c, closed, 0).length;
        EXPECT_GE(r.length, opt - 1e-9 * (1.0 + opt));  // sanity: never below the optimum
        EXPECT_LE(r.length, opt + 1e-9 * (1.0 + opt)) << "n=" << n << " k=" << k;
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 50);
}

TEST(AtspSolver, OpenPathIsNeverLongerThanClosedTour) {
  const AtspSolver s = make_solver();
  for (int n : {7, 12, 25, 50}) {
    const CostMatrix c = random_exploration_matrix(n, 5u + static_cast<uint32_t>(n));
    const AtspResult closed = solve_ok(s, c, AtspMode::kClosedTour);
    const AtspResult open = solve_ok(s, c, AtspMode::kOpenPath);
    expect_valid(c, open, AtspMode::kOpenPath, 0);
    // The closed tour without its last arc is an open path from 0.
    EXPECT_LE(open.length, tour_length(c, closed.tour, false) + 1e-9);
    EXPECT_LT(open.length, closed.length);
  }
}

TEST(AtspSolver, AssignmentLowerBoundIsTheBestFixedPointFreePermutation) {
  AtspSolverConfig cfg;
  cfg.exact_max_nodes = 0;
  const AtspSolver s = make_solver(cfg);
  for (uint32_t k = 0; k < 5; ++k) {
    const CostMatrix c = random_uniform_matrix(7, 300u + k);
    // Brute force over successor functions without fixed points.
    std::vector<int> succ{0, 1, 2, 3, 4, 5, 6};
    double ap = std::numeric_limits<double>::infinity();
    do {
      double v = 0.0;
      bool ok = true;
      for (int i = 0; i < 7 && ok; ++i) {
        ok = succ[static_cast<size_t>(i)] != i;
        v += c(i, succ[static_cast<size_t>(i)]);
      }
      if (ok) ap = std::min(ap, v);
    } while (std::next_permutation(succ.begin(), succ.end()));
    const AtspResult r = solve_ok(s, c, AtspMode::kClosedTour);
    ASSERT_TRUE(r.lower_bound.has_value());
    EXPECT_NEAR(*r.lower_bound, ap, 1e-9);
    EXPECT_NEAR(testing::assignment_lower_bound(c), ap, 1e-9);
    EXPECT_LE(*r.lower_bound, r.length + 1e-9);
  }
}

TEST(AtspSolver, DeterministicForASeed) {
  const CostMatrix c = random_exploration_matrix(60, 9);
  AtspSolverConfig cfg;
  cfg.max_kicks = 500;
  cfg.seed = 42;
  const AtspResult a = solve_ok(make_solver(cfg), c, AtspMode::kOpenPath);
  const AtspResult b = solve_ok(make_solver(cfg), c, AtspMode::kOpenPath);
  EXPECT_EQ(a.tour, b.tour);
  EXPECT_EQ(a.length, b.length);
  EXPECT_EQ(a.kicks, 500);
  EXPECT_EQ(a.kicks_at_best, b.kicks_at_best);
  EXPECT_EQ(a.stop_reason, "max_kicks");
  // A kick cap of zero still returns the locally optimal start tour.
  cfg.max_kicks = 0;
  const AtspResult z = solve_ok(make_solver(cfg), c, AtspMode::kOpenPath);
  expect_valid(c, z, AtspMode::kOpenPath, 0);
  EXPECT_GE(z.length, a.length);
}

TEST(AtspSolver, TimeBudgetDegradesGracefully) {
  const CostMatrix c = random_exploration_matrix(80, 17);
  AtspSolverConfig cfg;
  cfg.max_kicks = 1000000;
  cfg.time_limit_s = 0.005;
  // Each clock read advances 1 ms: the budget runs out after a handful of reads.
  const TickingClock clock(common::Duration::from_milliseconds(1));
  const AtspResult r = solve_ok(make_solver(cfg), c, AtspMode::kOpenPath, 3, clock);
  expect_valid(c, r, AtspMode::kOpenPath, 3);
  EXPECT_EQ(r.stop_reason, "time_limit");
  EXPECT_LT(r.kicks, 10);
  // A zero budget still returns a tour.
  cfg.time_limit_s = 0.0;
  const AtspResult z = solve_ok(make_solver(cfg), c, AtspMode::kClosedTour, 0, clock);
  expect_valid(c, z, AtspMode::kClosedTour, 0);
  EXPECT_EQ(z.kicks, 0);
  // The exact DP gives up too and falls back to the heuristic.
  cfg.exact_max_nodes = 18;
  cfg.time_limit_s = 0.003;
  const CostMatrix c18 = random_exploration_matrix(18, 4);
  const AtspResult hk = solve_ok(make_solver(cfg), c18, AtspMode::kClosedTour, 0, clock);
  expect_valid(c18, hk, AtspMode::kClosedTour, 0);
  EXPECT_FALSE(hk.proven_optimal);
}

TEST(AtspSolver, ReachesTsplibOptima) {
  const fs::path dir = fs::path(SAGE_SHARED_DATA_DIR) / "tsplib" / "atsp";
  if (!fs::is_directory(dir)) GTEST_SKIP() << "no reference data at " << dir;
  auto optima = load_known_values_csv((dir / "optima.csv").string());
  ASSERT_TRUE(optima.ok()) << optima.error().message;
  AtspSolverConfig cfg;
  cfg.max_kicks = 20000;  // generous: the worst seen over 20 seeds is ~2600 (ft53)
  const AtspSolver s = make_solver(cfg);
  for (const auto& [name, opt] : *optima) {
    auto inst = load_tsplib_file((dir / (name + ".atsp")).string());
    ASSERT_TRUE(inst.ok()) << inst.error().message;
    const CostMatrix c = CostMatrix::from_row_major(inst->dimension, inst->weights).value();
    const AtspResult r = solve_ok(s, c, AtspMode::kClosedTour);
    expect_valid(c, r, AtspMode::kClosedTour, 0);
    EXPECT_DOUBLE_EQ(r.length, opt) << name;
  }
}

}  // namespace
}  // namespace sage::planning
