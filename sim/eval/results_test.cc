#include "sim/eval/results.h"

#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace sage::sim::eval {
namespace {

RunResult run(std::string scene, std::string query, std::string planner, int trial, double path,
              int reached1, int reached15, int total) {
  RunResult r;
  r.scene = std::move(scene);
  r.query = std::move(query);
  r.planner = std::move(planner);
  r.trial = trial;
  r.seed = 1000 + static_cast<uint64_t>(trial);
  r.completed = true;
  r.duration_s = path * 0.8;
  r.path_m = path;
  r.explored_m3 = 250.0 + trial;
  r.explored_gt_m3 = 255.0;
  r.reachable_m3 = 280.0;
  r.wall_s = 12.25;
  r.total = total;
  r.thresholds = {
      {1.0, reached1 > 0 ? std::optional<double>(5.0 + trial) : std::nullopt, false, reached1},
      {1.5, reached15 > 0 ? std::optional<double>(3.0) : std::nullopt, false, reached15}};
  r.replan_ms.mean = 12.3456;
  r.replan_ms.p95 = 20.0;
  r.replan_ms.max = 31.0;
  return r;
}

std::vector<RunResult> hand_made_runs() {
  return {run("map1", "chair", "SAGE", 0, 90.0, 11, 11, 11),
          run("map1", "chair", "SAGE", 1, 100.0, 8, 11, 11),
          run("map1", "chair", "FALCON", 0, 70.0, 6, 9, 11),
          run("map1", "chair", "FALCON", 1, 80.0, 7, 9, 11),
          run("map1", "bed", "SAGE", 0, 60.0, 4, 4, 4),
          run("map2", "picture", "SAGE", 0, 50.0, 0, 3, 20)};
}

TEST(EvalSummary, GroupsMeansAllCountsAndPathRatio) {
  const std::vector<SummaryRow> rows = summarize(hand_made_runs());
  ASSERT_EQ(rows.size(), 4u);
  const SummaryRow& sage = rows[0];
  EXPECT_EQ(sage.planner, "SAGE");
  EXPECT_EQ(sage.runs, 2);
  EXPECT_DOUBLE_EQ(sage.path_m, 95.0);
  ASSERT_TRUE(sage.p_over_pf.has_value());
  EXPECT_NEAR(*sage.p_over_pf, 95.0 / 75.0, 1e-12);
  ASSERT_EQ(sage.thresholds.size(), 2u);
  EXPECT_DOUBLE_EQ(sage.thresholds[0].reached, 9.5);
  EXPECT_EQ(sage.thresholds[0].all, 1);
  EXPECT_EQ(sage.thresholds[1].all, 2);
  EXPECT_DOUBLE_EQ(*sage.thresholds[0].t_first_s, 5.5);
  EXPECT_EQ(sage.thresholds[0].t_first_n, 2);
  const SummaryRow& falcon = rows[1];
  EXPECT_NEAR(*falcon.p_over_pf, 1.0, 1e-12);
  EXPECT_EQ(falcon.thresholds[0].all, 0);
  // No FALCON "bed" runs: FALCON is query-agnostic, its map1 runs are the reference.
  const SummaryRow& bed = rows[2];
  EXPECT_EQ(bed.query, "bed");
  EXPECT_NEAR(*bed.p_over_pf, 60.0 / 75.0, 1e-12);
  EXPECT_EQ(bed.thresholds[0].all, 1);
  // No FALCON on map2.
  EXPECT_FALSE(rows[3].p_over_pf.has_value());
  EXPECT_FALSE(rows[3].thresholds[0].t_first_s.has_value());
  EXPECT_EQ(rows[3].thresholds[0].t_first_n, 0);
}

TEST(EvalResultsJson, ShapeAndKeyOrder) {
  const nlohmann::ordered_json doc = nlohmann::ordered_json::parse(results_json(hand_made_runs()));
  std::vector<std::string> top;
  for (auto it = doc.begin(); it != doc.end(); ++it) top.push_back(it.key());
  EXPECT_EQ(top, (std::vector<std::string>{"runs", "summary", "paired"}));
  const auto& r = doc["runs"][0];
  std::vector<std::string> keys;
  for (auto it = r.begin(); it != r.end(); ++it) keys.push_back(it.key());
  EXPECT_EQ(keys, (std::vector<std::string>{"scene",
                                            "query",
                                            "planner",
                                            "trial",
                                            "seed",
                                            "completed",
                                            "collisions",
                                            "duration_s",
                                            "path_m",
                                            "explored_m3",
                                            "explored_gt_m3",
                                            "reachable_m3",
                                            "reachable_covered",
                                            "wall_s",
                                            "t_first_s",
                                            "t_first_at_start",
                                            "reached",
                                            "total",
                                            "replan_ms",
                                            "patches_fused",
                                            "patches_rejected"}));
  EXPECT_EQ(r["t_first_s"]["1.0"], 5.0);
  EXPECT_EQ(r["t_first_s"]["1.5"], 3.0);
  EXPECT_EQ(r["reached"]["1.0"], 11);
  EXPECT_TRUE(doc["runs"][5]["t_first_s"]["1.0"].is_null());
  EXPECT_EQ(r["replan_ms"]["mean"], 12.346);  // rounded to 1e-3
  const auto& s = doc["summary"][0];
  for (const char* k :
       {"scene", "query", "planner", "runs", "duration_s", "path_m", "explored_m3",
        "explored_gt_m3", "reachable_m3", "reachable_covered", "min_reachable_covered", "t_first_s",
        "t_first_n", "reached", "total", "p_over_pf", "all"}) {
    EXPECT_TRUE(s.contains(k)) << k;
  }
  EXPECT_EQ(s["all"]["1.0"], 1);
  EXPECT_EQ(s["all"]["1.5"], 2);
  EXPECT_DOUBLE_EQ(s["p_over_pf"].get<double>(), 1.267);
  EXPECT_TRUE(doc["summary"][3]["p_over_pf"].is_null());
}

TEST(EvalResultsJson, ByteIdenticalAndRoundTrips) {
  const std::string a = results_json(hand_made_runs());
  const std::string b = results_json(hand_made_runs());
  EXPECT_EQ(a, b);
  EXPECT_NE(a.find("\"path_m\": 90.0"), std::string::npos) << a.substr(0, 600);
  auto parsed = parse_runs_json(a);
  ASSERT_TRUE(parsed.ok()) << parsed.error().message;
  ASSERT_EQ(parsed->size(), 6u);
  // Re-serialising what was parsed gives the same text (values are already rounded).
  EXPECT_EQ(results_json(*parsed), a);
  EXPECT_FALSE(parse_runs_json("{\"runs\": [{\"scene\": 1}]}").ok());
  EXPECT_FALSE(parse_runs_json("not json").ok());
}

TEST(EvalResultsJson, ThresholdKeys) {
  EXPECT_EQ(threshold_key(1.0), "1.0");
  EXPECT_EQ(threshold_key(1.5), "1.5");
  EXPECT_EQ(threshold_key(1.25), "1.25");
  EXPECT_EQ(threshold_key(2.0), "2.0");
}

TEST(EvalMarkdownTable, PaperColumns) {
  std::vector<RunResult> runs = hand_made_runs();
  runs[5].thresholds[1].within_at_start = true;  // map2 picture: target within 1.5 m at start
  runs[5].thresholds[1].t_first_s = 0.0;
  const std::string md = markdown_table(summarize(runs));
  EXPECT_EQ(md.substr(0, md.find('\n')),
            "| Map | Query | Method | Dur. | Path (m) | P/P_F | Vol. | T_1st 1.0 m | T_1st cens. "
            "1.0 m | R/T 1.0 m | All 1.0 m | T_1st 1.5 m | T_1st cens. 1.5 m | R/T 1.5 m | "
            "All 1.5 m |");
  EXPECT_NE(md.find("| map1 | chair | SAGE | 76.00 | 95.00 | 1.27 | 250.50 | 5.50 | 5.50 | 9.5/11 "
                    "| 1 | 3.00 | 3.00 | 11.0/11 | 2 |"),
            std::string::npos)
      << md;
  // 1.0 m: nothing reached -> the paper's T_1st n/a, the censored one the duration (40 s).
  EXPECT_NE(md.find("| map2 | picture | SAGE | 40.00 | 50.00 | -- | 250.00 | n/a | 40.00 | 0.0/20 "
                    "| 0 | -- | -- | 3.0/20 | 0 |"),
            std::string::npos)
      << md;
}

}  // namespace
}  // namespace sage::sim::eval

namespace sage::sim::eval {
namespace {
TEST(EvalCoverageTable, MeanMinAndWorstReplanPerGroup) {
  RunResult a, b;
  a.scene = b.scene = "s";
  a.query = b.query = "chair";
  a.planner = b.planner = "falcon";
  a.completed = true;
  a.reachable_covered = 0.99;
  b.reachable_covered = 0.95;
  a.replan_ms.p95 = 12.0;
  b.replan_ms.p95 = 20.0;
  b.replan_ms.max = 31.0;
  const auto rows = summarize({a, b});
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_DOUBLE_EQ(rows[0].reachable_covered, 0.97);
  EXPECT_DOUBLE_EQ(rows[0].min_reachable_covered, 0.95);
  EXPECT_EQ(rows[0].replan_p95_ms, 20.0);
  const std::string t = coverage_table(rows);
  EXPECT_NE(t.find("| s | chair | falcon | 2 | 1 | 0.0 | 97.0 | 95.0 | 20.0 | 31.0 | -- |"),
            std::string::npos)
      << t;
}
}  // namespace
}  // namespace sage::sim::eval

namespace sage::sim::eval {
namespace {

// The pairwise table of the paper ("sage_reach_ratios") on hand-made groups: the win counts
// and ratios computed by hand below.
TEST(EvalTables, SceneLabelsShortenProcthorPaths) {
  EXPECT_EQ(scene_label("procthor:../shared/data/procthor/houses/mq_temp_4room.json,"
                        "assets=../shared/data/procthor/asset-database.json"),
            "procthor:mq_temp_4room");
  EXPECT_EQ(scene_label("procthor:house.json"), "procthor:house");
  EXPECT_EQ(scene_label("builtin:apartment"), "builtin:apartment");
  EXPECT_EQ(scene_label("gen:7"), "gen:7");
}

TEST(EvalPairwiseTable, WinCountsAndMeanRatios) {
  std::vector<RunResult> runs = {
      // map1 chair: SAGE first reach 5 / 5 s (mean 5.5 with trial 1 -> 6), FALCON 5 / 6 s.
      run("map1", "chair", "sage", 0, 90.0, 11, 11, 11),
      run("map1", "chair", "sage", 1, 100.0, 8, 11, 11),
      run("map1", "chair", "falcon", 0, 70.0, 6, 9, 11),
      run("map1", "chair", "falcon", 1, 80.0, 7, 9, 11),
      // map1 bed: SAGE path 60, FALCON 50; R/T 4 vs 4 at 1 m (tie: left out).
      run("map1", "bed", "sage", 0, 60.0, 4, 4, 4), run("map1", "bed", "falcon", 0, 50.0, 4, 3, 4)};
  const std::string t = pairwise_table(summarize(runs), "sage");
  // 1 m: T_1st sage 5.5 vs falcon 5.5 on chair (tie), 5 vs 5 on bed (tie): 0/0 decided.
  // All: chair 1 vs 0 (win), bed 1 vs 1 (tie) -> 1/1. R/T: chair 9.5 vs 6.5 (win), bed tie
  // -> 1/1. Dur ratio = path ratio (duration = 0.8 path): (95/75 + 60/50) / 2.
  const double path = (95.0 / 75.0 + 60.0 / 50.0) / 2.0;
  char ratio[16];
  std::snprintf(ratio, sizeof(ratio), "%.2f", path);
  const std::string r(ratio);
  EXPECT_NE(t.find("| 1.0 m | falcon | 2 | 0/0 | 1/1 | 1/1 | " + r + " | " + r + " | "),
            std::string::npos)
      << t;
  // 1.5 m: All chair 2 vs 0 (win), bed 1 vs 0 (win) -> 2/2; R/T 11 vs 9, 4 vs 3 -> 2/2.
  EXPECT_NE(t.find("| 1.5 m | falcon | 2 | 0/0 | 2/2 | 2/2 | "), std::string::npos) << t;
  EXPECT_EQ(pairwise_table(summarize(runs), "nobody"), "");
  const std::vector<RunResult> alone = {run("map1", "chair", "sage", 0, 90.0, 11, 11, 11)};
  EXPECT_EQ(pairwise_table(summarize(alone), "sage"), "");  // no baseline: no table
  EXPECT_NE(pairwise_table(summarize(runs), "SAGE").find("| 1.0 m | falcon |"), std::string::npos);
}

}  // namespace
}  // namespace sage::sim::eval

namespace sage::sim::eval {
namespace {

// At-start trials are left out per trial: one trial within 1.5 m at the start does not hide
// the T_1st of the others behind "--", and does not pull the mean towards 0.
TEST(EvalSummary, AtStartTrialsAreLeftOutPerTrial) {
  RunResult a = run("m", "chair", "sage", 0, 90.0, 1, 1, 2);
  RunResult b = run("m", "chair", "sage", 1, 90.0, 1, 1, 2);
  RunResult c = run("m", "chair", "sage", 2, 90.0, 0, 0, 2);  // never reached: censored
  a.thresholds[1].within_at_start = true;
  a.thresholds[1].t_first_s = 0.0;
  b.thresholds[1].t_first_s = 9.0;
  const auto rows = summarize({a, b, c});
  ASSERT_EQ(rows.size(), 1u);
  const ThresholdSummary& t15 = rows[0].thresholds[1];
  EXPECT_EQ(t15.at_start_n, 1);
  EXPECT_EQ(t15.t_first_n, 1);
  EXPECT_DOUBLE_EQ(*t15.t_first_s, 9.0);
  // Censored: b 9 s, c its duration 72 s (0.8 x 90); a left out.
  EXPECT_EQ(t15.t_first_censored_n, 2);
  EXPECT_DOUBLE_EQ(*t15.t_first_censored_median_s, (9.0 + 72.0) / 2.0);
  const std::string md = markdown_table(rows);
  EXPECT_NE(md.find("| 9.00 | 40.50 | 0.7/2 | 0 |"), std::string::npos) << md;
}

TEST(EvalFileNames, ScenesAreNamedByTheirHouseAndCollisionsKeepTheWholeSpec) {
  const std::string a = "procthor:/data/houses/zg_houses20_house_2.json,assets=/data/db.json";
  const std::string b = "procthor:/other/zg_houses20_house_2.json";
  const auto one = scene_file_names({a, "builtin:apartment", "gen:7"});
  EXPECT_EQ(one.at(a), "procthor_zg_houses20_house_2");
  EXPECT_EQ(one.at("builtin:apartment"), "builtin_apartment");
  EXPECT_EQ(one.at("gen:7"), "gen_7");
  const auto two = scene_file_names({a, b});  // the same stem twice
  EXPECT_EQ(two.at(a), file_name_safe(a));
  EXPECT_EQ(two.at(b), "procthor__other_zg_houses20_house_2_json");
  EXPECT_NE(two.at(a), two.at(b));
}

}  // namespace
}  // namespace sage::sim::eval
