// Several queries at once against one mission per query (issue [W2 4/7], docs/missions.md):
// a search team that asks for "bed, sofa, toilet" flies one mission; without several queries
// it flies three. For every scene and trial where the multi-query planner flew all the
// queries in one mission (one run per query, the same trial and seed) and the single-query
// planner flew each of them alone:
//   - duration: the one mission's vs the sum of the single missions' (flown one after
//     another);
//   - T_all (per threshold): the time until every query that has a target in the scene has
//     one reached: the multi mission's largest censored T_1st (paired.h: a query never reached
//     counts the mission duration) vs the sum of the single missions' censored T_1st (each
//     single mission stopped at its first reach, then the next one flies). A query whose
//     target was within the threshold at the start is left out on both sides (a trial
//     property).
// Differences multi - single are pooled over the (scene, trial) groups with the two-stage
// bootstrap of paired.h (clusters = scenes).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/eval/paired.h"
#include "sim/eval/results.h"

namespace sage::sim::eval {

struct MultiQueryStat {
  std::string metric;        // "duration_s" | "t_all_s"
  double threshold_m = 0.0;  // t_all_s only
  int groups = 0;            // (scene, trial) groups behind the figures
  std::optional<double> multi_mean, single_mean;
  MeanCi diff;  // multi - single, pooled over the scenes
};

struct MultiQueryComparison {
  std::string multi_planner, single_planner;
  std::vector<std::string> queries;  // the queries of the groups, in first-appearance order
  int scenes = 0;
  std::vector<MultiQueryStat> stats;  // duration, then T_all per threshold
};

// The comparison of `multi_planner` (every query in one mission; case-insensitive) with
// `single_planner` (one mission per query); nullopt when no (scene, trial) group has both.
std::optional<MultiQueryComparison> multi_query_comparison(const std::vector<RunResult>& runs,
                                                           const std::string& multi_planner,
                                                           const std::string& single_planner,
                                                           const BootstrapOptions& options = {});

nlohmann::ordered_json to_json(const MultiQueryComparison& c);
// Markdown: one row per metric (and threshold).
std::string multi_query_table(const MultiQueryComparison& c);

}  // namespace sage::sim::eval
