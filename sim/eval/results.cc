#include "sim/eval/results.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include "sim/eval/multi_query.h"
#include "sim/eval/paired.h"

namespace sage::sim::eval {
namespace {

using Json = nlohmann::ordered_json;

double round3(double x) {
  const double r = std::round(x * 1000.0) / 1000.0;
  return r == 0.0 ? 0.0 : r;  // no "-0"
}

Json real(double x) { return std::isfinite(x) ? Json(round3(x)) : Json(nullptr); }
Json real(const std::optional<double>& x) { return x ? real(*x) : Json(nullptr); }

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string fixed(double x, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, x);
  std::string s = buf;
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);  // "-0.00"
  return s;
}

// Thresholds of a set of runs, increasing, deduplicated by key.
std::vector<double> threshold_union(const std::vector<const RunResult*>& runs) {
  std::map<std::string, double> by_key;
  for (const RunResult* r : runs) {
    for (const ThresholdOutcome& t : r->thresholds)
      by_key.emplace(threshold_key(t.threshold_m), t.threshold_m);
  }
  std::vector<double> out;
  for (const auto& [k, v] : by_key) out.push_back(v);
  std::sort(out.begin(), out.end());
  return out;
}

const ThresholdOutcome* find_threshold(const RunResult& r, double thr) {
  const std::string key = threshold_key(thr);
  for (const ThresholdOutcome& t : r.thresholds) {
    if (threshold_key(t.threshold_m) == key) return &t;
  }
  return nullptr;
}

double mean_path(const std::vector<const RunResult*>& runs) {
  double sum = 0.0;
  for (const RunResult* r : runs) sum += r->path_m;
  return sum / static_cast<double>(runs.size());
}

// ---- Parsing helpers. ----
struct Reader {
  const Json& j;
  std::string where;
  std::string error;

  const Json* get(const char* key) {
    if (!error.empty()) return nullptr;
    auto it = j.find(key);
    if (it == j.end()) {
      error = where + ": missing key '" + key + "'";
      return nullptr;
    }
    return &*it;
  }
  template <typename T>
  void read(const char* key, T& out) {
    const Json* v = get(key);
    if (v == nullptr) return;
    try {
      out = v->get<T>();
    } catch (const nlohmann::json::exception& e) {
      error = where + "." + key + ": " + e.what();
    }
  }
  void read_opt(const Json& v, const std::string& path, std::optional<double>& out) {
    if (!error.empty()) return;
    if (v.is_null()) {
      out.reset();
    } else if (v.is_number()) {
      out = v.get<double>();
    } else {
      error = path + ": expected a number or null";
    }
  }
};

}  // namespace

std::string threshold_key(double threshold_m) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3f", threshold_m);
  std::string s = buf;
  while (s.size() > 1 && s.back() == '0' && s[s.size() - 2] != '.') s.pop_back();
  return s;
}

RunResult make_run_result(std::string scene, std::string query, std::string planner, int32_t trial,
                          uint64_t seed, const MissionMetrics& m) {
  RunResult r;
  r.scene = std::move(scene);
  r.query = std::move(query);
  r.planner = std::move(planner);
  r.trial = trial;
  r.seed = seed;
  r.completed = m.completed;
  r.collisions = m.collisions;
  r.duration_s = m.duration_s;
  r.path_m = m.path_m;
  r.explored_m3 = m.explored_m3;
  r.explored_gt_m3 = m.explored_gt_m3;
  r.reachable_m3 = m.reachable_m3;
  r.reachable_covered = m.reachable_covered;
  r.wall_s = m.wall_s;
  for (const ThresholdMetrics& t : m.thresholds) {
    r.thresholds.push_back({t.threshold_m, t.t_first_s, t.within_at_start, t.reached});
  }
  r.total = m.total;
  r.replan_ms = m.replan_ms;
  r.patches_fused = m.patches_fused;
  r.patches_rejected = m.patches_rejected;
  return r;
}

std::vector<SummaryRow> summarize(const std::vector<RunResult>& runs,
                                  const SummaryOptions& options) {
  using Key = std::tuple<std::string, std::string, std::string>;
  std::vector<Key> order;
  std::map<Key, std::vector<const RunResult*>> groups;
  const std::string ref = lower(options.reference_planner);
  std::map<std::string, std::vector<const RunResult*>> ref_by_scene;
  std::map<std::pair<std::string, std::string>, std::vector<const RunResult*>> ref_by_pair;
  for (const RunResult& r : runs) {
    Key k{r.scene, r.query, r.planner};
    auto [it, inserted] = groups.try_emplace(k);
    if (inserted) order.push_back(k);
    it->second.push_back(&r);
    if (lower(r.planner) == ref) {
      ref_by_scene[r.scene].push_back(&r);
      ref_by_pair[{r.scene, r.query}].push_back(&r);
    }
  }
  std::vector<SummaryRow> rows;
  for (const Key& k : order) {
    const std::vector<const RunResult*>& g = groups.at(k);
    const double n = static_cast<double>(g.size());
    SummaryRow row;
    std::tie(row.scene, row.query, row.planner) = k;
    row.runs = static_cast<int32_t>(g.size());
    for (const RunResult* r : g) {
      row.completed += r->completed ? 1 : 0;
      row.collisions += r->collisions / n;
      row.duration_s += r->duration_s / n;
      row.path_m += r->path_m / n;
      row.explored_m3 += r->explored_m3 / n;
      row.explored_gt_m3 += r->explored_gt_m3 / n;
      row.reachable_m3 += r->reachable_m3 / n;
      row.reachable_covered += r->reachable_covered / n;
      row.min_reachable_covered = r == g.front()
                                      ? r->reachable_covered
                                      : std::min(row.min_reachable_covered, r->reachable_covered);
      if (r->replan_ms.p95) {
        row.replan_p95_ms = std::max(row.replan_p95_ms.value_or(0.0), *r->replan_ms.p95);
      }
      if (r->replan_ms.max) {
        row.replan_max_ms = std::max(row.replan_max_ms.value_or(0.0), *r->replan_ms.max);
      }
      row.wall_s += r->wall_s / n;
      row.total += r->total / n;
      row.patches_fused += r->patches_fused;
      row.patches_rejected += r->patches_rejected;
    }
    for (double thr : threshold_union(g)) {
      ThresholdSummary ts;
      ts.threshold_m = thr;
      double t_sum = 0.0;
      std::vector<double> censored;
      for (const RunResult* r : g) {
        const ThresholdOutcome* t = find_threshold(*r, thr);
        if (t == nullptr) continue;
        ts.reached += t->reached / n;
        if (r->total > 0 && t->reached == r->total) ++ts.all;
        if (t->within_at_start) {
          ++ts.at_start_n;  // left out of both T_1st figures (per trial)
        } else if (t->t_first_s) {
          ++ts.t_first_n;
          t_sum += *t->t_first_s;
        }
        if (auto c = censored_t_first(*r, thr)) censored.push_back(*c);
      }
      if (ts.t_first_n > 0) ts.t_first_s = t_sum / ts.t_first_n;
      ts.t_first_censored_n = static_cast<int32_t>(censored.size());
      ts.t_first_censored_median_s = median(std::move(censored));
      row.thresholds.push_back(ts);
    }
    const std::vector<const RunResult*>* ref_runs = nullptr;
    if (auto it = ref_by_pair.find({row.scene, row.query}); it != ref_by_pair.end()) {
      ref_runs = &it->second;
    } else if (auto its = ref_by_scene.find(row.scene); its != ref_by_scene.end()) {
      ref_runs = &its->second;
    }
    if (ref_runs != nullptr) {
      const double pf = mean_path(*ref_runs);
      if (pf > 0.0) row.p_over_pf = row.path_m / pf;
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

Json to_json(const RunResult& r) {
  Json j;
  j["scene"] = r.scene;
  j["query"] = r.query;
  j["planner"] = r.planner;
  j["trial"] = r.trial;
  j["seed"] = r.seed;
  j["completed"] = r.completed;
  j["collisions"] = r.collisions;
  j["duration_s"] = real(r.duration_s);
  j["path_m"] = real(r.path_m);
  j["explored_m3"] = real(r.explored_m3);
  j["explored_gt_m3"] = real(r.explored_gt_m3);
  j["reachable_m3"] = real(r.reachable_m3);
  j["reachable_covered"] = real(r.reachable_covered);
  j["wall_s"] = real(r.wall_s);
  Json t_first = Json::object(), at_start = Json::object(), reached = Json::object();
  for (const ThresholdOutcome& t : r.thresholds) {
    const std::string key = threshold_key(t.threshold_m);
    t_first[key] = real(t.t_first_s);
    at_start[key] = t.within_at_start;
    reached[key] = t.reached;
  }
  j["t_first_s"] = t_first;
  j["t_first_at_start"] = at_start;
  j["reached"] = reached;
  j["total"] = r.total;
  j["replan_ms"] = Json{{"mean", real(r.replan_ms.mean)},
                        {"p95", real(r.replan_ms.p95)},
                        {"max", real(r.replan_ms.max)}};
  j["patches_fused"] = r.patches_fused;
  j["patches_rejected"] = r.patches_rejected;
  return j;
}

Json to_json(const SummaryRow& s) {
  Json j;
  j["scene"] = s.scene;
  j["query"] = s.query;
  j["planner"] = s.planner;
  j["runs"] = s.runs;
  j["completed"] = s.completed;
  j["collisions"] = real(s.collisions);
  j["duration_s"] = real(s.duration_s);
  j["path_m"] = real(s.path_m);
  j["explored_m3"] = real(s.explored_m3);
  j["explored_gt_m3"] = real(s.explored_gt_m3);
  j["reachable_m3"] = real(s.reachable_m3);
  j["reachable_covered"] = real(s.reachable_covered);
  j["min_reachable_covered"] = real(s.min_reachable_covered);
  j["wall_s"] = real(s.wall_s);
  Json t_first = Json::object(), t_n = Json::object(), at_start = Json::object(),
       reached = Json::object(), all = Json::object(), cens = Json::object(),
       cens_n = Json::object();
  for (const ThresholdSummary& t : s.thresholds) {
    const std::string key = threshold_key(t.threshold_m);
    t_first[key] = real(t.t_first_s);
    t_n[key] = t.t_first_n;
    at_start[key] = t.at_start_n;
    cens[key] = real(t.t_first_censored_median_s);
    cens_n[key] = t.t_first_censored_n;
    reached[key] = real(t.reached);
    all[key] = t.all;
  }
  j["t_first_s"] = t_first;
  j["t_first_n"] = t_n;
  j["t_first_at_start"] = at_start;
  j["t_first_censored_median_s"] = cens;
  j["t_first_censored_n"] = cens_n;
  j["reached"] = reached;
  j["total"] = real(s.total);
  j["p_over_pf"] = real(s.p_over_pf);
  j["all"] = all;
  return j;
}

std::string results_json(const std::vector<RunResult>& runs, const SummaryOptions& options) {
  Json doc;
  doc["runs"] = Json::array();
  for (const RunResult& r : runs) doc["runs"].push_back(to_json(r));
  doc["summary"] = Json::array();
  for (const SummaryRow& s : summarize(runs, options)) doc["summary"].push_back(to_json(s));
  doc["paired"] = Json::array();
  if (!options.paired_planner.empty()) {
    for (const PairedComparison& c : paired_comparisons(runs, options.paired_planner)) {
      doc["paired"].push_back(to_json(c));
    }
  }
  for (const auto& [multi, single] : options.multi_query) {
    if (auto c = multi_query_comparison(runs, multi, single))
      doc["multi_query"].push_back(to_json(*c));
  }
  return doc.dump(2) + "\n";
}

common::Result<std::vector<RunResult>> parse_runs_json(std::string_view text) {
  Json doc;
  try {
    doc = Json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    return common::Error{std::string("results JSON: ") + e.what()};
  }
  if (!doc.is_object() || !doc.contains("runs") || !doc["runs"].is_array()) {
    return common::Error{"results JSON: expected an object with a 'runs' array"};
  }
  std::vector<RunResult> out;
  for (size_t i = 0; i < doc["runs"].size(); ++i) {
    const Json& j = doc["runs"][i];
    const std::string where = "runs[" + std::to_string(i) + "]";
    if (!j.is_object()) return common::Error{where + ": expected an object"};
    Reader rd{j, where, {}};
    RunResult r;
    rd.read("scene", r.scene);
    rd.read("query", r.query);
    rd.read("planner", r.planner);
    rd.read("trial", r.trial);
    rd.read("seed", r.seed);
    rd.read("completed", r.completed);
    rd.read("collisions", r.collisions);
    rd.read("duration_s", r.duration_s);
    rd.read("path_m", r.path_m);
    rd.read("explored_m3", r.explored_m3);
    rd.read("explored_gt_m3", r.explored_gt_m3);
    rd.read("reachable_m3", r.reachable_m3);
    rd.read("reachable_covered", r.reachable_covered);
    rd.read("wall_s", r.wall_s);
    rd.read("total", r.total);
    const Json* t_first = rd.get("t_first_s");
    const Json* reached = rd.get("reached");
    const Json* replan = rd.get("replan_ms");
    if (!rd.error.empty()) return common::Error{"results JSON: " + rd.error};
    const Json* at_start = j.contains("t_first_at_start") ? &j["t_first_at_start"] : nullptr;
    if (!t_first->is_object() || !reached->is_object() || !replan->is_object()) {
      return common::Error{"results JSON: " + where +
                           ": t_first_s, reached, replan_ms must be objects"};
    }
    for (auto it = reached->begin(); it != reached->end(); ++it) {
      ThresholdOutcome t;
      try {
        t.threshold_m = std::stod(it.key());
        t.reached = it.value().get<int32_t>();
      } catch (const std::exception&) {
        return common::Error{"results JSON: " + where + ".reached." + it.key() + ": bad entry"};
      }
      if (t_first->contains(it.key())) {
        rd.read_opt((*t_first)[it.key()], where + ".t_first_s." + it.key(), t.t_first_s);
      }
      if (at_start != nullptr && at_start->contains(it.key()) &&
          (*at_start)[it.key()].is_boolean()) {
        t.within_at_start = (*at_start)[it.key()].get<bool>();
      }
      r.thresholds.push_back(t);
    }
    std::sort(r.thresholds.begin(), r.thresholds.end(),
              [](const ThresholdOutcome& a, const ThresholdOutcome& b) {
                return a.threshold_m < b.threshold_m;
              });
    for (const char* key : {"mean", "p95", "max"}) {
      if (!replan->contains(key))
        return common::Error{"results JSON: " + where + ".replan_ms." + key + ": missing"};
    }
    rd.read_opt((*replan)["mean"], where + ".replan_ms.mean", r.replan_ms.mean);
    rd.read_opt((*replan)["p95"], where + ".replan_ms.p95", r.replan_ms.p95);
    rd.read_opt((*replan)["max"], where + ".replan_ms.max", r.replan_ms.max);
    if (j.contains("patches_fused")) rd.read("patches_fused", r.patches_fused);
    if (j.contains("patches_rejected")) rd.read("patches_rejected", r.patches_rejected);
    if (!rd.error.empty()) return common::Error{"results JSON: " + rd.error};
    out.push_back(std::move(r));
  }
  return out;
}

common::Status write_results_json(const std::string& path, const std::vector<RunResult>& runs,
                                  const SummaryOptions& options) {
  std::error_code ec;
  const std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path(), ec);
  if (ec)
    return common::Error{"results JSON: cannot create " + p.parent_path().string() + ": " +
                         ec.message()};
  std::ofstream f(path, std::ios::binary);
  if (!f) return common::Error{"results JSON: cannot open " + path};
  f << results_json(runs, options);
  if (!f) return common::Error{"results JSON: write failed: " + path};
  return common::ok_status();
}

std::string scene_label(const std::string& spec) {
  if (spec.rfind("procthor:", 0) != 0) return spec;
  std::string file =
      spec.substr(9, spec.find(',') == std::string::npos ? std::string::npos : spec.find(',') - 9);
  if (auto slash = file.rfind('/'); slash != std::string::npos) file = file.substr(slash + 1);
  if (file.size() > 5 && file.compare(file.size() - 5, 5, ".json") == 0) {
    file.resize(file.size() - 5);
  }
  return "procthor:" + file;
}

std::string markdown_table(const std::vector<SummaryRow>& rows) {
  std::vector<double> thresholds;
  {
    std::map<std::string, double> by_key;
    for (const SummaryRow& r : rows) {
      for (const ThresholdSummary& t : r.thresholds)
        by_key.emplace(threshold_key(t.threshold_m), t.threshold_m);
    }
    for (const auto& [k, v] : by_key) thresholds.push_back(v);
    std::sort(thresholds.begin(), thresholds.end());
  }
  std::ostringstream os;
  os << "| Map | Query | Method | Dur. | Path (m) | P/P_F | Vol. |";
  for (double thr : thresholds) {
    const std::string k = threshold_key(thr);
    os << " T_1st " << k << " m | T_1st cens. " << k << " m | R/T " << k << " m | All " << k
       << " m |";
  }
  os << "\n|---|---|---|---:|---:|---:|---:|";
  for (size_t i = 0; i < thresholds.size(); ++i) os << "---:|---:|---:|---:|";
  os << "\n";
  for (const SummaryRow& r : rows) {
    os << "| " << scene_label(r.scene) << " | " << r.query << " | " << r.planner << " | "
       << fixed(r.duration_s, 2) << " | " << fixed(r.path_m, 2) << " | "
       << (r.p_over_pf ? fixed(*r.p_over_pf, 2) : "--") << " | " << fixed(r.explored_m3, 2) << " |";
    const double rt = std::round(r.total * 10.0) / 10.0;
    const std::string total = rt == std::floor(rt) ? fixed(rt, 0) : fixed(rt, 1);
    for (double thr : thresholds) {
      const std::string key = threshold_key(thr);
      const ThresholdSummary* t = nullptr;
      for (const ThresholdSummary& x : r.thresholds) {
        if (threshold_key(x.threshold_m) == key) t = &x;
      }
      if (t == nullptr) {
        os << " -- | -- | -- | -- |";
        continue;
      }
      // Every run within the threshold at start: "--" (the paper's mark); else the runs that
      // did not start within it.
      const bool all_at_start = t->at_start_n > 0 && t->at_start_n == r.runs;
      const std::string t_first = all_at_start   ? "--"
                                  : t->t_first_s ? fixed(*t->t_first_s, 2)
                                                 : "n/a";
      const std::string cens = all_at_start ? "--"
                               : t->t_first_censored_median_s
                                   ? fixed(*t->t_first_censored_median_s, 2)
                                   : "n/a";
      os << " " << t_first << " | " << cens << " | " << fixed(t->reached, 1) << "/" << total
         << " | " << t->all << " |";
    }
    os << "\n";
  }
  return os.str();
}

std::string coverage_table(const std::vector<SummaryRow>& rows) {
  std::ostringstream os;
  os << "| Map | Query | Method | Runs | Done | Coll. | Cov. (%) | Cov. min (%) | Replan p95 (ms) "
        "| Replan max (ms) | Patches fused (%) "
        "|\n|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  const auto opt = [](const std::optional<double>& v) { return v ? fixed(*v, 1) : "--"; };
  for (const SummaryRow& r : rows) {
    os << "| " << scene_label(r.scene) << " | " << r.query << " | " << r.planner << " | " << r.runs
       << " | " << r.completed << " | " << fixed(r.collisions, 1) << " | "
       << fixed(100.0 * r.reachable_covered, 1) << " | "
       << fixed(100.0 * r.min_reachable_covered, 1) << " | " << opt(r.replan_p95_ms) << " | "
       << opt(r.replan_max_ms) << " | "
       << (r.patches_fused + r.patches_rejected > 0
               ? fixed(100.0 * static_cast<double>(r.patches_fused) /
                           static_cast<double>(r.patches_fused + r.patches_rejected),
                       1)
               : "--")
       << " |\n";
  }
  return os.str();
}

std::string pairwise_table(const std::vector<SummaryRow>& rows, const std::string& planner) {
  auto lower = [](std::string x) {
    for (char& c : x) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return x;
  };
  const std::string me = lower(planner);
  std::vector<std::string> baselines;
  std::map<std::pair<std::string, std::string>, const SummaryRow*> mine;
  std::vector<double> thresholds;
  for (const SummaryRow& r : rows) {
    if (lower(r.planner) == me) {
      mine[{r.scene, r.query}] = &r;
      for (const ThresholdSummary& t : r.thresholds) {
        if (std::find(thresholds.begin(), thresholds.end(), t.threshold_m) == thresholds.end())
          thresholds.push_back(t.threshold_m);
      }
    } else if (std::find(baselines.begin(), baselines.end(), r.planner) == baselines.end()) {
      baselines.push_back(r.planner);
    }
  }
  if (mine.empty() || baselines.empty()) return "";
  std::sort(thresholds.begin(), thresholds.end());
  auto at = [](const SummaryRow& r, double thr) -> const ThresholdSummary* {
    for (const ThresholdSummary& t : r.thresholds) {
      if (threshold_key(t.threshold_m) == threshold_key(thr)) return &t;
    }
    return nullptr;
  };
  struct Count {
    int wins = 0, decided = 0;
    void add(std::optional<double> a, std::optional<double> b, bool lower_wins) {
      if (!a || !b || *a == *b) return;
      ++decided;
      wins += lower_wins ? *a < *b : *a > *b;
    }
    std::string str() const { return std::to_string(wins) + "/" + std::to_string(decided); }
  };
  std::ostringstream os;
  os << "| Thr. | Baseline | Pairs | T_1st cens. (wins) | All (wins) | R/T (wins) | Dur. "
     << planner << "/base | Path " << planner << "/base | Vol. " << planner << "/base |\n"
     << "|---|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (double thr : thresholds) {
    for (const std::string& b : baselines) {
      Count t1, all, rt;
      double dur = 0.0, path = 0.0, vol = 0.0;
      int pairs = 0;
      for (const SummaryRow& r : rows) {
        if (r.planner != b) continue;
        auto it = mine.find({r.scene, r.query});
        if (it == mine.end()) continue;
        const SummaryRow& s = *it->second;
        const ThresholdSummary* ts = at(s, thr);
        const ThresholdSummary* tb = at(r, thr);
        if (ts && tb) {
          t1.add(ts->t_first_censored_median_s, tb->t_first_censored_median_s, true);
          all.add(static_cast<double>(ts->all), static_cast<double>(tb->all), false);
          rt.add(ts->reached, tb->reached, false);
        }
        if (r.duration_s > 0.0 && r.path_m > 0.0 && r.explored_m3 > 0.0) {
          dur += s.duration_s / r.duration_s;
          path += s.path_m / r.path_m;
          vol += s.explored_m3 / r.explored_m3;
          ++pairs;
        }
      }
      os << "| " << threshold_key(thr) << " m | " << b << " | " << pairs << " | " << t1.str()
         << " | " << all.str() << " | " << rt.str() << " | "
         << (pairs ? fixed(dur / pairs, 2) : "--") << " | "
         << (pairs ? fixed(path / pairs, 2) : "--") << " | "
         << (pairs ? fixed(vol / pairs, 2) : "--") << " |\n";
    }
  }
  return os.str();
}

std::string file_name_safe(std::string s) {
  for (char& ch : s) {
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  }
  return s;
}

std::map<std::string, std::string> scene_file_names(const std::vector<std::string>& scenes) {
  std::map<std::string, std::string> names;
  std::map<std::string, int> uses;
  for (const auto& s : scenes) {
    if (names.count(s)) continue;
    const size_t colon = s.find(':');
    std::string name = s;
    if (colon != std::string::npos) {
      const std::string kind = s.substr(0, colon);
      std::string rest = s.substr(colon + 1);
      if (kind == "procthor" || kind == "mesh") {
        rest = std::filesystem::path(rest.substr(0, rest.find(','))).stem().string();
      }
      name = kind + "_" + rest;
    }
    names[s] = file_name_safe(name);
    ++uses[names[s]];
  }
  for (auto& [spec, name] : names) {
    if (uses[name] > 1) name = file_name_safe(spec);
  }
  return names;
}

}  // namespace sage::sim::eval
