#include "sim/eval/paired.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace sage::sim::eval {
namespace {

// One run with one threshold (1.0 m): t_first = nullopt means no target reached.
RunResult run(std::string scene, std::string query, std::string planner, int trial,
              std::optional<double> t_first, double duration, int reached, int total,
              bool at_start = false) {
  RunResult r;
  r.scene = std::move(scene);
  r.query = std::move(query);
  r.planner = std::move(planner);
  r.trial = trial;
  r.seed = 100 + static_cast<uint64_t>(trial);
  r.completed = true;
  r.duration_s = duration;
  r.path_m = duration * 1.1;
  r.total = total;
  r.thresholds = {{1.0, at_start ? std::optional<double>(0.0) : t_first, at_start, reached}};
  return r;
}

TEST(PairedValues, CensoredTFirstCountsTheDurationAndSkipsAtStartAndNoTarget) {
  EXPECT_EQ(censored_t_first(run("m", "q", "p", 0, 12.5, 80.0, 1, 2), 1.0), 12.5);
  EXPECT_EQ(censored_t_first(run("m", "q", "p", 0, std::nullopt, 80.0, 0, 2), 1.0), 80.0);
  EXPECT_FALSE(censored_t_first(run("m", "q", "p", 0, 0.0, 80.0, 1, 2, true), 1.0).has_value());
  EXPECT_FALSE(censored_t_first(run("m", "q", "p", 0, std::nullopt, 80.0, 0, 0), 1.0).has_value());
  EXPECT_FALSE(censored_t_first(run("m", "q", "p", 0, 3.0, 80.0, 1, 2), 1.5).has_value());
  EXPECT_DOUBLE_EQ(*reach_ratio(run("m", "q", "p", 0, 3.0, 80.0, 1, 4), 1.0), 0.25);
  EXPECT_FALSE(reach_ratio(run("m", "q", "p", 0, 3.0, 80.0, 0, 0), 1.0).has_value());
}

TEST(PairedValues, Median) {
  EXPECT_FALSE(median({}).has_value());
  EXPECT_EQ(median({3.0}), 3.0);
  EXPECT_EQ(median({5.0, 1.0, 3.0}), 3.0);
  EXPECT_EQ(median({4.0, 1.0, 3.0, 2.0}), 2.5);
}

// The exact bootstrap distribution of the mean of 4 values: all 4^4 resamples, equally
// likely. The Monte-Carlo percentiles must agree with its percentiles.
TEST(Bootstrap, MonteCarloPercentilesMatchTheExactBootstrapDistribution) {
  const std::vector<double> x = {-3.0, 1.0, 2.0, 8.0};
  std::vector<double> exact;
  for (int a = 0; a < 4; ++a)
    for (int b = 0; b < 4; ++b)
      for (int c = 0; c < 4; ++c)
        for (int d = 0; d < 4; ++d) exact.push_back((x[a] + x[b] + x[c] + x[d]) / 4.0);
  std::sort(exact.begin(), exact.end());
  auto pct = [&](double q) {
    const double h = q * static_cast<double>(exact.size() - 1);
    const size_t i = static_cast<size_t>(h);
    return exact[i] + (h - static_cast<double>(i)) * (exact[std::min(i + 1, exact.size() - 1)] - exact[i]);
  };
  BootstrapOptions o;
  o.samples = 40000;
  const MeanCi ci = bootstrap_mean(x, o);
  EXPECT_EQ(ci.n, 4);
  EXPECT_DOUBLE_EQ(*ci.mean, 2.0);
  EXPECT_NEAR(*ci.lo, pct(0.025), 0.15);
  EXPECT_NEAR(*ci.hi, pct(0.975), 0.15);
  EXPECT_LT(*ci.lo, *ci.mean);
  EXPECT_GT(*ci.hi, *ci.mean);
  // Same inputs, same figures (fixed-seed stream).
  const MeanCi again = bootstrap_mean(x, o);
  EXPECT_EQ(*again.lo, *ci.lo);
  EXPECT_EQ(*again.hi, *ci.hi);
}

TEST(Bootstrap, DegenerateCases) {
  EXPECT_EQ(bootstrap_mean({}).n, 0);
  EXPECT_FALSE(bootstrap_mean({}).mean.has_value());
  const std::vector<double> one = {4.0};
  const MeanCi c1 = bootstrap_mean(one);
  EXPECT_EQ(*c1.lo, 4.0);
  EXPECT_EQ(*c1.hi, 4.0);
  const std::vector<double> same = {2.5, 2.5, 2.5};
  const MeanCi c3 = bootstrap_mean(same);
  EXPECT_DOUBLE_EQ(*c3.lo, 2.5);
  EXPECT_DOUBLE_EQ(*c3.hi, 2.5);
  const MeanCi p = bootstrap_pooled_mean({{}, {1.0, 3.0}, {5.0}});
  EXPECT_EQ(p.n, 3);
  EXPECT_DOUBLE_EQ(*p.mean, 3.0);
}

// Two-stage bootstrap: clusters that disagree widen the pooled interval beyond the one of
// the same values treated as one sample only when clusters differ; identical clusters of a
// constant give a point.
TEST(Bootstrap, PooledIntervalReflectsSpreadBetweenClusters) {
  const MeanCi point = bootstrap_pooled_mean({{1.0, 1.0}, {1.0, 1.0}, {1.0}});
  EXPECT_DOUBLE_EQ(*point.lo, 1.0);
  EXPECT_DOUBLE_EQ(*point.hi, 1.0);
  // Each cluster constant, clusters far apart: within-cluster resampling alone gives a
  // point; the cluster stage gives a wide interval.
  const MeanCi wide = bootstrap_pooled_mean({{-10.0, -10.0, -10.0}, {10.0, 10.0, 10.0}});
  EXPECT_DOUBLE_EQ(*wide.mean, 0.0);
  EXPECT_LE(*wide.lo, -9.9);
  EXPECT_GE(*wide.hi, 9.9);
}

TEST(PairedComparisons, PairsBySeedPoolsAndCounts) {
  std::vector<RunResult> runs = {
      // Pair A: sage faster by 5 and 3 s (censored at 60 when falcon never reached).
      run("A", "chair", "sage", 0, 10.0, 50.0, 2, 2), run("A", "chair", "sage", 1, 20.0, 50.0, 1, 2),
      run("A", "chair", "falcon", 0, 15.0, 40.0, 1, 2),
      run("A", "chair", "falcon", 1, 23.0, 45.0, 2, 2),
      // Pair B: trial 0 at start (left out of T_1st); trial 1: sage never reaches (censored
      // at its duration 70) vs falcon 30 -> +40.
      run("B", "tv", "sage", 0, 0.0, 60.0, 1, 1, true),
      run("B", "tv", "sage", 1, std::nullopt, 70.0, 0, 1),
      run("B", "tv", "falcon", 0, 0.0, 50.0, 1, 1, true),
      run("B", "tv", "falcon", 1, 30.0, 50.0, 1, 1),
      // Not paired: another seed.
      run("B", "tv", "falcon", 2, 1.0, 1.0, 1, 1)};
  runs.back().seed = 999;
  const auto cs = paired_comparisons(runs, "SAGE");
  ASSERT_EQ(cs.size(), 3u);  // A, B, pooled
  EXPECT_EQ(cs[0].scene, "A");
  EXPECT_EQ(cs[0].trials, 2);
  EXPECT_EQ(cs[1].trials, 2);
  EXPECT_TRUE(cs[2].pooled());
  EXPECT_EQ(cs[2].trials, 4);
  auto stat = [](const PairedComparison& c, PairedMetric m) {
    for (const auto& s : c.stats)
      if (s.metric == m) return s;
    return PairedStat{};
  };
  const PairedStat a = stat(cs[0], PairedMetric::kTFirstCensored);
  EXPECT_EQ(a.diff.n, 2);
  EXPECT_DOUBLE_EQ(*a.diff.mean, -4.0);
  EXPECT_DOUBLE_EQ(*a.planner_mean, 15.0);
  EXPECT_DOUBLE_EQ(*a.baseline_mean, 19.0);
  const PairedStat b = stat(cs[1], PairedMetric::kTFirstCensored);
  EXPECT_EQ(b.diff.n, 1);
  EXPECT_DOUBLE_EQ(*b.diff.mean, 40.0);
  const PairedStat p = stat(cs[2], PairedMetric::kTFirstCensored);
  EXPECT_EQ(p.diff.n, 3);
  EXPECT_DOUBLE_EQ(*p.diff.mean, (-5.0 - 3.0 + 40.0) / 3.0);
  EXPECT_EQ(p.pairs, 2);
  EXPECT_EQ(p.pairs_lower, 1);
  EXPECT_EQ(p.pairs_higher, 1);
  // R/T: A: (1 - 0.5) and (0.5 - 1) -> 0; B: 0 and -1 -> -0.5.
  EXPECT_DOUBLE_EQ(*stat(cs[0], PairedMetric::kReachRatio).diff.mean, 0.0);
  EXPECT_DOUBLE_EQ(*stat(cs[1], PairedMetric::kReachRatio).diff.mean, -0.5);
  EXPECT_DOUBLE_EQ(*stat(cs[0], PairedMetric::kDuration).diff.mean, 7.5);
  const std::string pooled = paired_pooled_table(cs);
  EXPECT_NE(pooled.find("| 1.0 m | falcon | 2 | 4 | +10.67 ["), std::string::npos) << pooled;
  EXPECT_NE(pooled.find("| 1/2 |"), std::string::npos) << pooled;
  const std::string pairs = paired_pairs_table(cs);
  EXPECT_NE(pairs.find("| 1.0 m | falcon | A | chair | 2 | -4.00 ["), std::string::npos) << pairs;
  EXPECT_NE(pairs.find("| 1.0 m | falcon | B | tv | 2 | +40.00 |"), std::string::npos) << pairs;
  const auto j = to_json(cs[2]);
  EXPECT_TRUE(j["scene"].is_null());
  EXPECT_EQ(j["stats"][0]["metric"], "t_first_censored_s");
  EXPECT_EQ(j["stats"][0]["pairs_lower"], 1);
  EXPECT_TRUE(paired_comparisons(runs, "nobody").empty());
}

}  // namespace
}  // namespace sage::sim::eval
