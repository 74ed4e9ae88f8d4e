// Results of evaluation runs: one RunResult per (scene, query, planner, trial), the
// per-group summary of the paper's Table "full" (§4.1), their JSON document and a Markdown
// table with the paper's columns.
//
// JSON document (keys in this order; thresholds keyed "1.0", "1.5"):
//   {"runs": [{"scene", "query", "planner", "trial", "seed", "completed", "collisions",
//              "duration_s", "path_m", "explored_m3", "explored_gt_m3", "reachable_m3",
//              "reachable_covered" (observed fraction of the reachable volume, 0..1),
//              "wall_s", "t_first_s": {"1.0": x|null, ...}, "t_first_at_start": {"1.0": b},
//              "reached": {"1.0": n, ...}, "total": T,
//              "replan_ms": {"mean": x|null, "p95": x|null, "max": x|null},
//              "patches_fused": n, "patches_rejected": n (optional when parsing: 0)}],
//    "summary": [{"scene", "query", "planner", "runs", "completed", "collisions",
//                 "duration_s", "path_m", "explored_m3", "explored_gt_m3", "reachable_m3",
//                 "reachable_covered", "min_reachable_covered", "wall_s", "t_first_s": {..:
//                 mean|null}, "t_first_n": {..: runs with a value}, "t_first_at_start": {..: runs
//                 within the threshold at start}, "t_first_censored_median_s": {..: x|null},
//                 "t_first_censored_n": {..: n}, "reached": {..: mean}, "total": mean, "p_over_pf":
//                 x|null, "all": {..: trials with every relevant instance reached}}],
//    "paired": [paired.h to_json(PairedComparison) ...]}
// t_first_s (summary): mean over the runs that reached a target, at-start runs left out.
// Determinism: every real is rounded to 1e-3 before serialisation (printed as the shortest
// decimal that round-trips), groups appear in first-appearance order, so identical runs give
// byte-identical text.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "components/common/result.h"
#include "sim/eval/metrics.h"

namespace sage::sim::eval {

struct ThresholdOutcome {
  double threshold_m = 0.0;
  std::optional<double> t_first_s;  // null: no relevant object reached
  bool within_at_start = false;     // t_first_s == 0 because a target was within at start
  int32_t reached = 0;
};

struct RunResult {
  std::string scene;  // scene spec or map name
  std::string query;
  std::string planner;  // "SAGE", "FALCON", "Semantics", ...
  int32_t trial = 0;
  uint64_t seed = 0;
  bool completed = false;
  int32_t collisions = 0;
  double duration_s = 0.0;
  double path_m = 0.0;
  double explored_m3 = 0.0;     // planner's figure
  double explored_gt_m3 = 0.0;  // ground truth (ObservedVolume)
  double reachable_m3 = 0.0;
  double reachable_covered = 0.0;  // observed fraction of the reachable volume, 0..1
  double wall_s = 0.0;
  std::vector<ThresholdOutcome> thresholds;  // increasing threshold_m
  int32_t total = 0;                         // relevant instances
  SampleStats replan_ms;
  int64_t patches_fused = 0, patches_rejected = 0;  // the planner's CLIP patch grids
};

RunResult make_run_result(std::string scene, std::string query, std::string planner, int32_t trial,
                          uint64_t seed, const MissionMetrics& metrics);

struct ThresholdSummary {
  double threshold_m = 0.0;
  // The paper's T_1st: mean over the runs that reached a relevant object, the runs that
  // started within the threshold left out (per trial: the same start pose for every planner).
  std::optional<double> t_first_s;
  int32_t t_first_n = 0;   // runs behind t_first_s
  int32_t at_start_n = 0;  // runs within the threshold at start
  // Censored T_1st (paired.h): a run that reached nothing counts its mission duration; median
  // over the runs with a target that did not start within the threshold.
  std::optional<double> t_first_censored_median_s;
  int32_t t_first_censored_n = 0;
  double reached = 0.0;  // mean
  int32_t all = 0;       // runs with reached == total (and total > 0)
};

struct SummaryRow {
  std::string scene, query, planner;
  int32_t runs = 0;
  int32_t completed = 0;    // runs
  double collisions = 0.0;  // mean
  double duration_s = 0.0, path_m = 0.0, explored_m3 = 0.0, explored_gt_m3 = 0.0;
  double reachable_m3 = 0.0, reachable_covered = 0.0, wall_s = 0.0;  // means
  double min_reachable_covered = 0.0;                                // worst run
  int64_t patches_fused = 0, patches_rejected = 0;                   // sums over the runs
  std::optional<double> replan_p95_ms, replan_max_ms;                // worst run
  std::vector<ThresholdSummary> thresholds;
  double total = 0.0;  // mean
  // Mean path / the reference planner's mean path on the same scene: its group with the same
  // query if there is one, else all its runs on the scene (FALCON is query-agnostic); null
  // without reference runs on the scene.
  std::optional<double> p_over_pf;
};

struct SummaryOptions {
  std::string reference_planner = "FALCON";  // compared case-insensitively
  // results_json: the paired comparisons (paired.h) of this planner against every other one
  // ("paired" array; none when it has no runs).
  std::string paired_planner = "sage";
  // results_json: (multi-query planner, single-query planner) pairs compared as
  // multi_query.h does ("multi_query" array; absent when empty).
  std::vector<std::pair<std::string, std::string>> multi_query;
};

// Groups by (scene, query, planner) in first-appearance order. Thresholds: the union over the
// group's runs (a run without a threshold contributes nothing to it).
std::vector<SummaryRow> summarize(const std::vector<RunResult>& runs,
                                  const SummaryOptions& options = {});

// "1.0", "1.5", "1.25": at least one decimal, no trailing zeros beyond it.
std::string threshold_key(double threshold_m);

nlohmann::ordered_json to_json(const RunResult& run);
nlohmann::ordered_json to_json(const SummaryRow& row);
// The whole document (runs + summary), 2-space indented, trailing newline.
std::string results_json(const std::vector<RunResult>& runs, const SummaryOptions& options = {});
// Parses the "runs" of a document written by results_json (the summary is recomputed by
// callers). Errors name the run index and key.
common::Result<std::vector<RunResult>> parse_runs_json(std::string_view text);
// Writes results_json to `path` (parent directories created).
common::Status write_results_json(const std::string& path, const std::vector<RunResult>& runs,
                                  const SummaryOptions& options = {});

// Scene spec as the tables print it: "procthor:<dir>/<house>.json,assets=<db>" ->
// "procthor:<house>"; other specs unchanged.
std::string scene_label(const std::string& spec);

// The paper's Table "full" columns: Map | Query | Method | Dur. | Path (m) | P/P_F | Vol. |
// then per threshold T_1st | T_1st cens. | R/T | All. Vol. is the planner's explored_m3.
// T_1st is the mean over the runs that reached a relevant object with the at-start runs left
// out ("--" when every run started within the threshold, "n/a" when no other run reached
// one); T_1st cens. the censored median (paired.h; "--" / "n/a" likewise). R/T = mean
// reached (1 decimal) / total. Two decimals elsewhere.
std::string markdown_table(const std::vector<SummaryRow>& rows);
// Mission quality per group: Map | Query | Method | Runs | Done | Coll. | Cov. (mean observed
// fraction of the reachable volume, %) | Cov. min | Replan p95 (ms, worst run) | Replan max |
// Patches fused (% of the patch grids the planner received; -- without any).
std::string coverage_table(const std::vector<SummaryRow>& rows);

// The paper's Table "sage_reach_ratios": `planner` (e.g. "sage") against every other planner
// over the (map, query) pairs both have. Per threshold and baseline: strict win counts for
// T_1st (the censored median; lower wins), All and R/T (higher win) as "wins/decided" (pairs
// with a tie or no value on either side are left out), then the mean over the pairs of
// planner / baseline for Dur., Path and Vol. Planner names compare case-insensitively; an
// empty string when the planner or every baseline has no rows.
std::string pairwise_table(const std::vector<SummaryRow>& rows,
                           const std::string& planner = "sage");

// The names of scenes in result and picture file names: the kind and the house file's stem
// ("procthor:/data/houses/zg_houses20_house_2.json,assets=..." -> "procthor_zg_houses20_house_2",
// "builtin:apartment" -> "builtin_apartment", "gen:7" -> "gen_7"), letters, digits and '_'
// only; the whole spec (sanitised) for scenes that would otherwise share a name. By spec.
std::map<std::string, std::string> scene_file_names(const std::vector<std::string>& scenes);
// `s` with every character that is not a letter or digit replaced by '_'.
std::string file_name_safe(std::string s);

}  // namespace sage::sim::eval
