#include "components/planning/sop_solver.h"

#include <cmath>
#include <filesystem>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "components/planning/testing/reference_solvers.h"
#include "components/planning/tsplib.h"

namespace sage::planning {
namespace {

namespace fs = std::filesystem;
using testing::brute_force_sop;
using testing::random_sop;
using testing::TickingClock;

const common::ManualClock kClock;

SopSolver make_solver(SopSolverConfig cfg = {}) { return SopSolver::create(cfg).value(); }

SopSolverConfig heuristic_only() {
  SopSolverConfig cfg;
  cfg.exact_max_nodes = 0;
  return cfg;
}

SopResult solve_ok(const SopSolver& s, const SopProblem& p, const common::Clock& clock = kClock) {
  auto r = s.solve(p, clock);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return r.ok() ? r.value() : SopResult{};
}

void expect_feasible(const SopProblem& p, const SopResult& r) {
  const common::Status s = check_sop_order(p, r.order);
  EXPECT_TRUE(s.ok()) << s.error().message;
  EXPECT_NEAR(r.cost, sop_path_cost(p.cost, r.order), 1e-9 * (1.0 + std::abs(r.cost)));
}

// Random SOP with a random cost matrix and dense random precedences (hidden order).
SopProblem dense_random_sop(int n, uint32_t seed, double density) {
  SopProblem p;
  p.cost = testing::random_uniform_matrix(n, seed);
  std::mt19937 rng(seed + 17u);
  std::vector<int> hidden(static_cast<size_t>(std::max(0, n - 2)));
  std::iota(hidden.begin(), hidden.end(), 1);
  std::shuffle(hidden.begin(), hidden.end(), rng);
  std::bernoulli_distribution keep(density);
  for (size_t a = 0; a < hidden.size(); ++a) {
    for (size_t b = a + 1; b < hidden.size(); ++b) {
      if (keep(rng)) p.precedences.push_back({hidden[a], hidden[b]});
    }
  }
  return p;
}

TEST(SopSolver, FromTsplibReadsPrecedenceMarks) {
  const char* text =
      "NAME: t\nTYPE: SOP\nDIMENSION: 4\nEDGE_WEIGHT_TYPE: EXPLICIT\n"
      "EDGE_WEIGHT_FORMAT: FULL_MATRIX\nEDGE_WEIGHT_SECTION\n4\n"
      "0 1 2 100\n-1 0 3 1\n-1 -1 0 1\n-1 -1 -1 0\nEOF\n";
  auto inst = parse_tsplib(text, "t.sop");
  ASSERT_TRUE(inst.ok()) << inst.error().message;
  auto p = sop_problem_from_tsplib(*inst);
  ASSERT_TRUE(p.ok()) << p.error().message;
  // [j][i] = -1: i before j. Row 2 has -1 at columns 0 and 1: 1 must precede 2.
  bool has_1_before_2 = false;
  for (const Precedence& q : p->precedences) has_1_before_2 |= q.before == 1 && q.after == 2;
  EXPECT_TRUE(has_1_before_2);
  EXPECT_EQ(p->precedences.size(), 6u);
  EXPECT_EQ(p->cost(2, 1), 0.0);  // the mark is not a cost
  const SopResult r = solve_ok(make_solver(), *p);
  EXPECT_EQ(r.order, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_DOUBLE_EQ(r.cost, 1.0 + 3.0 + 1.0);

  TsplibInstance neg = *inst;
  neg.weights[1] = -2.0;
  auto e = sop_problem_from_tsplib(neg);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.error().message.find("negative"), std::string::npos) << e.error().message;
  TsplibInstance self = *inst;
  self.weights[5] = -1.0;  // [1][1]
  EXPECT_FALSE(sop_problem_from_tsplib(self).ok());
}

TEST(SopSolver, RejectsInvalidProblems) {
  SopProblem p;
  p.cost = testing::random_uniform_matrix(6, 1);
  const SopSolver s = make_solver();
  auto err = [&](const std::vector<Precedence>& prec) {
    p.precedences = prec;
    auto r = s.solve(p, kClock);
    EXPECT_FALSE(r.ok());
    return r.ok() ? std::string() : r.error().message;
  };
  const std::string cycle = err({{1, 2}, {2, 3}, {3, 1}, {4, 2}});
  EXPECT_NE(cycle.find("cyclic"), std::string::npos) << cycle;
  EXPECT_NE(cycle.find("1 -> 2 -> 3 -> 1"), std::string::npos) << cycle;
  EXPECT_NE(err({{2, 2}}).find("cycle"), std::string::npos);
  EXPECT_NE(err({{3, 0}}).find("start"), std::string::npos);
  EXPECT_NE(err({{5, 2}}).find("end"), std::string::npos);
  EXPECT_NE(err({{1, 6}}).find("outside"), std::string::npos);
  EXPECT_NE(err({{-1, 2}}).find("outside"), std::string::npos);
  p.precedences.clear();
  p.cost.set(1, 2, std::numeric_limits<double>::quiet_NaN());
  EXPECT_FALSE(s.solve(p, kClock).ok());
  EXPECT_FALSE(s.solve(SopProblem{}, kClock).ok());
  SopSolverConfig bad;
  bad.exact_max_nodes = 21;
  EXPECT_FALSE(SopSolver::create(bad).ok());
  bad = {};
  bad.restart_stall_kicks = 0;
  EXPECT_FALSE(SopSolver::create(bad).ok());
}

TEST(SopSolver, CheckOrderNamesTheViolation) {
  SopProblem p;
  p.cost = CostMatrix(5, 1.0);
  p.precedences = {{3, 1}};
  EXPECT_TRUE(check_sop_order(p, {0, 3, 1, 2, 4}).ok());
  auto e = check_sop_order(p, {0, 1, 3, 2, 4});
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.error().message.find("3 must come before 1"), std::string::npos);
  EXPECT_FALSE(check_sop_order(p, {1, 0, 3, 2, 4}).ok());
  EXPECT_FALSE(check_sop_order(p, {0, 3, 1, 4, 2}).ok());
  EXPECT_FALSE(check_sop_order(p, {0, 3, 3, 2, 4}).ok());
  EXPECT_FALSE(check_sop_order(p, {0, 3, 1, 2}).ok());
}

TEST(SopSolver, TinyInstances) {
  const SopSolver s = make_solver(heuristic_only());
  SopProblem one{CostMatrix(1, 0.0), {}};
  EXPECT_EQ(solve_ok(s, one).order, std::vector<int>{0});
  SopProblem two{CostMatrix(2, 4.0), {}};
  const SopResult r2 = solve_ok(s, two);
  EXPECT_EQ(r2.order, (std::vector<int>{0, 1}));
  EXPECT_DOUBLE_EQ(r2.cost, 4.0);
  for (int n = 3; n <= 6; ++n) {
    const SopProblem p = random_sop(n, 10u + static_cast<uint32_t>(n), 2, 1);
    const SopResult r = solve_ok(s, p);
    expect_feasible(p, r);
    EXPECT_NEAR(r.cost, brute_force_sop(p).length, 1e-9);
  }
}

TEST(SopSolver, ExactEqualsBruteForce) {
  const SopSolver s = make_solver();
  int checked = 0;
  for (int n = 3; n <= 10; ++n) {
    for (uint32_t k = 0; k < 6; ++k) {
      const uint32_t seed = 50u * static_cast<uint32_t>(n) + k;
      const SopProblem p = k % 2 ? dense_random_sop(n, seed, 0.1 * k)
                                 : random_sop(n, seed, static_cast<int>(k), static_cast<int>(k));
      const SopResult r = solve_ok(s, p);
      expect_feasible(p, r);
      EXPECT_TRUE(r.proven_optimal);
      const double opt = brute_force_sop(p).length;
      EXPECT_NEAR(r.cost, opt, 1e-9 * (1.0 + opt)) << "n=" << n << " k=" << k;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 48);
}

TEST(SopSolver, HeuristicMatchesBruteForceOnSmallInstances) {
  const SopSolver s = make_solver(heuristic_only());
  for (int n = 6; n <= 11; ++n) {
    for (uint32_t k = 0; k < 5; ++k) {
      const uint32_t seed = 900u * static_cast<uint32_t>(n) + k;
      const SopProblem p = k % 2 ? dense_random_sop(n, seed, 0.15) : random_sop(n, seed, 3, 2);
      const SopResult r = solve_ok(s, p);
      expect_feasible(p, r);
      EXPECT_FALSE(r.proven_optimal);
      const double opt = brute_force_sop(p).length;
      EXPECT_GE(r.cost, opt - 1e-9 * (1.0 + opt));
      EXPECT_LE(r.cost, opt + 1e-9 * (1.0 + opt)) << "n=" << n << " k=" << k;
    }
  }
}

TEST(SopSolver, HeuristicAlwaysRespectsPrecedences) {
  SopSolverConfig cfg = heuristic_only();
  cfg.max_kicks = 200;
  const SopSolver s = make_solver(cfg);
  for (uint32_t k = 0; k < 30; ++k) {
    const int n = 20 + static_cast<int>(k % 4) * 15;
    const SopProblem p = dense_random_sop(n, 7000u + k, 0.02 * (k % 10));
    const SopResult r = solve_ok(s, p);
    expect_feasible(p, r);
  }
}

TEST(SopSolver, TotalOrderHasOneFeasiblePath) {
  SopProblem p;
  p.cost = testing::random_uniform_matrix(25, 3);
  std::vector<int> order(25);
  std::iota(order.begin(), order.end(), 0);
  std::mt19937 rng(5);
  std::shuffle(order.begin() + 1, order.end() - 1, rng);
  for (size_t i = 1; i + 2 < order.size(); ++i) p.precedences.push_back({order[i], order[i + 1]});
  const SopResult r = solve_ok(make_solver(heuristic_only()), p);
  EXPECT_EQ(r.order, order);
  EXPECT_EQ(r.stop_reason, "no_feasible_kick");
}

TEST(SopSolver, DeterministicForASeed) {
  const SopProblem p = random_sop(40, 21, 8, 12);
  SopSolverConfig cfg = heuristic_only();
  cfg.max_kicks = 300;
  cfg.seed = 7;
  const SopResult a = solve_ok(make_solver(cfg), p);
  const SopResult b = solve_ok(make_solver(cfg), p);
  expect_feasible(p, a);
  EXPECT_EQ(a.order, b.order);
  EXPECT_EQ(a.cost, b.cost);
  EXPECT_EQ(a.kicks, 300);
  EXPECT_EQ(a.stop_reason, "max_kicks");
}

TEST(SopSolver, TimeBudgetStillReturnsAFeasibleOrder) {
  const SopProblem p = random_sop(60, 8, 10, 20);
  const TickingClock clock(common::Duration::from_milliseconds(1));
  SopSolverConfig cfg = heuristic_only();
  cfg.max_kicks = 1000000;
  for (double limit_s : {0.0, 0.002, 0.02}) {
    cfg.time_limit_s = limit_s;
    const SopResult r = solve_ok(make_solver(cfg), p, clock);
    expect_feasible(p, r);
    EXPECT_EQ(r.stop_reason, "time_limit");
  }
  // The DP stops at the deadline and the heuristic answers instead.
  SopSolverConfig exact;
  exact.exact_max_nodes = 20;
  exact.time_limit_s = 0.003;
  const SopProblem p20 = random_sop(20, 9, 3, 2);
  const SopResult r = solve_ok(make_solver(exact), p20, clock);
  expect_feasible(p20, r);
  EXPECT_FALSE(r.proven_optimal);
}

TEST(SopSolver, TsplibInstances) {
  const fs::path dir = fs::path(SAGE_SHARED_DATA_DIR) / "tsplib" / "sop";
  if (!fs::is_directory(dir)) GTEST_SKIP() << "no reference data at " << dir;
  auto best = load_known_values_csv((dir / "best_known.csv").string());
  ASSERT_TRUE(best.ok()) << best.error().message;
  SopSolverConfig cfg;
  cfg.max_kicks = 10000;
  const SopSolver s = make_solver(cfg);
  for (const auto& [name, known] : *best) {
    auto inst = load_tsplib_file((dir / (name + ".sop")).string());
    ASSERT_TRUE(inst.ok()) << inst.error().message;
    auto p = sop_problem_from_tsplib(*inst);
    ASSERT_TRUE(p.ok()) << p.error().message;
    const SopResult r = solve_ok(s, *p);
    expect_feasible(*p, r);
    if (r.proven_optimal) {
      EXPECT_DOUBLE_EQ(r.cost, known) << name;  // ESC07, ESC11: the DP proves the known value
    } else {
      EXPECT_GE(r.cost, known - 1e-9) << name << " beats the literature?";
      EXPECT_LE(r.cost, known * 1.01) << name;  // within 1 % of the best known
    }
  }
}

}  // namespace
}  // namespace sage::planning
