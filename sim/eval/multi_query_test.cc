#include "sim/eval/multi_query.h"

#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace sage::sim::eval {
namespace {

// One run with one threshold (1.0 m); t_first nullopt = no target reached.
RunResult run(std::string scene, std::string query, std::string planner, int trial,
              std::optional<double> t_first, double duration, int total = 2,
              bool at_start = false) {
  RunResult r;
  r.scene = std::move(scene);
  r.query = std::move(query);
  r.planner = std::move(planner);
  r.trial = trial;
  r.seed = 100 + static_cast<uint64_t>(trial);
  r.completed = true;
  r.duration_s = duration;
  r.total = total;
  r.thresholds = {
      {1.0, at_start ? std::optional<double>(0.0) : t_first, at_start, t_first ? 1 : 0}};
  return r;
}

// Hand-computed figures: one mission of 100 s for bed + sofa vs 80 + 70 s alone; T_all is the
// later of the multi mission's first reaches (30, 50 -> 50) vs the sum alone (20 + 25 = 45).
TEST(MultiQuery, OneMissionAgainstTheSumOfTheSingleOnes) {
  std::vector<RunResult> runs = {
      run("house", "bed", "SAGE+multi", 0, 30.0, 100.0),
      run("house", "sofa", "SAGE+multi", 0, 50.0, 100.0),
      run("house", "bed", "SAGE", 0, 20.0, 80.0),
      run("house", "sofa", "SAGE", 0, 25.0, 70.0),
      // Trial 1: the sofa is never reached by the multi mission (censored at 90 s), and a
      // query without a target (tv) is left out of T_all but its single mission's duration
      // counts.
      run("house", "bed", "SAGE+multi", 1, 10.0, 90.0),
      run("house", "sofa", "SAGE+multi", 1, std::nullopt, 90.0),
      run("house", "tv", "SAGE+multi", 1, std::nullopt, 90.0, 0),
      run("house", "bed", "SAGE", 1, 15.0, 60.0),
      run("house", "sofa", "SAGE", 1, 40.0, 70.0),
      run("house", "tv", "SAGE", 1, std::nullopt, 65.0, 0),
      // Trial 2: the single sofa mission is missing: the group is left out.
      run("house", "bed", "SAGE+multi", 2, 10.0, 90.0),
      run("house", "sofa", "SAGE+multi", 2, 10.0, 90.0),
      run("house", "bed", "SAGE", 2, 15.0, 60.0),
      run("house", "bed", "FALCON", 0, 5.0, 50.0),
  };
  auto c = multi_query_comparison(runs, "sage+multi", "sage");
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->scenes, 1);
  EXPECT_EQ(c->queries, (std::vector<std::string>{"bed", "sofa", "tv"}));
  ASSERT_EQ(c->stats.size(), 2u);
  const auto& d = c->stats[0];
  EXPECT_EQ(d.metric, "duration_s");
  EXPECT_EQ(d.groups, 2);
  EXPECT_DOUBLE_EQ(*d.multi_mean, 95.0);                    // (100 + 90) / 2
  EXPECT_DOUBLE_EQ(*d.single_mean, (150.0 + 195.0) / 2.0);  // 80 + 70, 60 + 70 + 65
  EXPECT_DOUBLE_EQ(*d.diff.mean, ((100.0 - 150.0) + (90.0 - 195.0)) / 2.0);
  const auto& t = c->stats[1];
  EXPECT_EQ(t.metric, "t_all_s");
  EXPECT_DOUBLE_EQ(t.threshold_m, 1.0);
  EXPECT_EQ(t.groups, 2);
  EXPECT_DOUBLE_EQ(*t.multi_mean, (50.0 + 90.0) / 2.0);
  EXPECT_DOUBLE_EQ(*t.single_mean, (45.0 + 55.0) / 2.0);
  EXPECT_LE(*t.diff.lo, *t.diff.mean);
  EXPECT_GE(*t.diff.hi, *t.diff.mean);
  const std::string md = multi_query_table(*c);
  EXPECT_NE(md.find("| duration (s; single: the sum) | 2 | 95.0 | 172.5 | -77.5"),
            std::string::npos)
      << md;
  EXPECT_EQ(to_json(*c)["stats"][1]["threshold_m"], 1.0);
  // Nothing to compare.
  EXPECT_FALSE(multi_query_comparison(runs, "semantics+multi", "semantics").has_value());
}

}  // namespace
}  // namespace sage::sim::eval
