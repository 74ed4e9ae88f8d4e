// Paired statistics of a planner against its baselines (issue [W2 1/7]): the same seed is
// the same start pose and heading, so trial k of SAGE and trial k of FALCON on a map-query
// pair form a pair, and the per-trial differences are what a comparison should rest on.
//
// Per-run values:
//   - censored T_1st (per threshold): the time to the first relevant object, or the mission
//     duration when no relevant object was reached (right-censored at the end of the
//     mission, so a planner that reaches a target less often cannot look faster); undefined
//     (the trial is left out) when a target was within the threshold at the start (same start
//     pose for every planner: a trial property, not a planner one) or the query has no target
//     in the scene;
//   - R/T (per threshold): reached / total, undefined without a target;
//   - duration (s), path (m).
// Per map-query pair: the trials both planners flew with the same trial index and seed;
// differences d_k = planner - baseline; their mean with a percentile bootstrap confidence
// interval (trials resampled with replacement).
// Pooled over pairs: the mean of every paired difference of every pair; its interval from a
// two-stage (cluster) bootstrap: pairs resampled with replacement, then trials within each
// drawn pair, so the interval reflects the spread between map-query pairs as well as within.
// Bootstrap draws come from a fixed-seed splitmix64 stream: the same runs give the same
// figures (the JSON is byte-identical run to run).
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sim/eval/results.h"

namespace sage::sim::eval {

// The censored T_1st of one run at a threshold (see the header); nullopt when undefined.
std::optional<double> censored_t_first(const RunResult& run, double threshold_m);
// reached / total at a threshold; nullopt without a target (or without that threshold).
std::optional<double> reach_ratio(const RunResult& run, double threshold_m);

// Median (mean of the two middle values for an even count); nullopt when empty.
std::optional<double> median(std::vector<double> values);

struct BootstrapOptions {
  int samples = 2000;        // bootstrap replicates
  double confidence = 0.95;  // two-sided percentile interval
  uint64_t seed = 0x5a6e5eedull;
};

struct MeanCi {
  int n = 0;  // values (trials) behind the mean
  std::optional<double> mean, lo, hi;  // nullopt when n == 0; lo == hi == mean when n == 1
};
// Mean of `values` and its percentile bootstrap interval.
MeanCi bootstrap_mean(std::span<const double> values, const BootstrapOptions& options = {});
// Pooled mean over clusters (every value of every cluster weighs the same) and its two-stage
// bootstrap interval (clusters, then values within a cluster). Empty clusters are ignored.
MeanCi bootstrap_pooled_mean(const std::vector<std::vector<double>>& clusters,
                             const BootstrapOptions& options = {});

// Metrics of a paired comparison, in table order.
enum class PairedMetric { kTFirstCensored, kReachRatio, kDuration, kPath };
std::string_view metric_key(PairedMetric m);  // "t_first_censored_s", "rt", "duration_s", "path_m"
bool metric_has_threshold(PairedMetric m);

struct PairedStat {
  PairedMetric metric = PairedMetric::kDuration;
  double threshold_m = 0.0;  // 0 for duration / path
  MeanCi diff;               // planner - baseline
  std::optional<double> planner_mean, baseline_mean;  // over the same paired trials
  // Pooled rows only: pairs with at least one paired trial, and how many of them have a
  // negative / positive mean difference.
  int pairs = 0, pairs_lower = 0, pairs_higher = 0;
};

struct PairedComparison {
  std::string planner, baseline;
  std::string scene, query;  // both empty: pooled over every pair
  int trials = 0;            // paired trials (same trial index and seed)
  std::vector<PairedStat> stats;
  bool pooled() const { return scene.empty() && query.empty(); }
};

// `planner` (case-insensitive) against every other planner of the runs: per map-query pair
// (in first-appearance order of the planner's runs), then one pooled comparison per baseline
// (after that baseline's pairs). Thresholds: the union of the runs'. Pairs without any paired
// trial are left out.
std::vector<PairedComparison> paired_comparisons(const std::vector<RunResult>& runs,
                                                 const std::string& planner,
                                                 const BootstrapOptions& options = {});

nlohmann::ordered_json to_json(const PairedComparison& c);

// Markdown: the pooled comparisons, one row per baseline and threshold: paired trials,
// pairs, mean difference [95 % CI] of censored T_1st, R/T, duration and path, and for T_1st
// the pairs where the planner is lower. Empty string when there is nothing to compare.
std::string paired_pooled_table(const std::vector<PairedComparison>& comparisons);
// Markdown: one row per baseline, threshold and map-query pair with the same columns.
std::string paired_pairs_table(const std::vector<PairedComparison>& comparisons);

}  // namespace sage::sim::eval
