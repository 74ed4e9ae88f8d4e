#include "sim/eval/multi_query.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <map>
#include <set>
#include <tuple>

namespace sage::sim::eval {

namespace {

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::optional<double> mean(const std::vector<double>& v) {
  if (v.empty()) return std::nullopt;
  double s = 0.0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

}  // namespace

std::optional<MultiQueryComparison> multi_query_comparison(const std::vector<RunResult>& runs,
                                                           const std::string& multi_planner,
                                                           const std::string& single_planner,
                                                           const BootstrapOptions& options) {
  using Group = std::tuple<std::string, int32_t, uint64_t>;  // scene, trial, seed
  std::map<Group, std::map<std::string, const RunResult*>> multi, single;
  std::vector<std::string> scene_order, query_order;
  std::set<double> thresholds;
  const std::string m = lower(multi_planner), s = lower(single_planner);
  for (const RunResult& r : runs) {
    const std::string p = lower(r.planner);
    if (p != m && p != s) continue;
    (p == m ? multi : single)[{r.scene, r.trial, r.seed}][r.query] = &r;
    for (const auto& t : r.thresholds) thresholds.insert(t.threshold_m);
  }
  // Groups where the multi mission's every query was also flown alone.
  std::vector<std::pair<Group, std::vector<std::string>>> groups;
  for (const auto& [g, by_query] : multi) {
    auto it = single.find(g);
    if (it == single.end()) continue;
    std::vector<std::string> qs;
    bool all = true;
    for (const auto& [q, run] : by_query) {
      all = all && it->second.count(q) != 0;
      qs.push_back(q);
    }
    if (!all || qs.empty()) continue;
    groups.emplace_back(g, qs);
  }
  if (groups.empty()) return std::nullopt;
  MultiQueryComparison c;
  c.multi_planner = multi_planner;
  c.single_planner = single_planner;
  for (const RunResult& r : runs) {  // first-appearance orders
    if (lower(r.planner) != m) continue;
    if (std::find(query_order.begin(), query_order.end(), r.query) == query_order.end()) {
      query_order.push_back(r.query);
    }
  }
  c.queries = query_order;
  auto scene_index = [&](const std::string& scene) {
    auto it = std::find(scene_order.begin(), scene_order.end(), scene);
    if (it != scene_order.end()) return static_cast<size_t>(it - scene_order.begin());
    scene_order.push_back(scene);
    return scene_order.size() - 1;
  };
  for (const auto& [g, qs] : groups) scene_index(std::get<0>(g));
  c.scenes = static_cast<int>(scene_order.size());

  auto stat = [&](const std::string& metric, double threshold,
                  auto value /* (group, queries) -> optional<pair<multi, single>> */) {
    MultiQueryStat st;
    st.metric = metric;
    st.threshold_m = threshold;
    std::vector<double> mv, sv;
    std::vector<std::vector<double>> clusters(scene_order.size());
    for (const auto& [g, qs] : groups) {
      const auto v = value(g, qs);
      if (!v) continue;
      ++st.groups;
      mv.push_back(v->first);
      sv.push_back(v->second);
      clusters[scene_index(std::get<0>(g))].push_back(v->first - v->second);
    }
    st.multi_mean = mean(mv);
    st.single_mean = mean(sv);
    st.diff = bootstrap_pooled_mean(clusters, options);
    c.stats.push_back(std::move(st));
  };
  stat("duration_s", 0.0,
       [&](const Group& g,
           const std::vector<std::string>& qs) -> std::optional<std::pair<double, double>> {
         double singles = 0.0;
         for (const auto& q : qs) singles += single.at(g).at(q)->duration_s;
         return std::make_pair(multi.at(g).at(qs.front())->duration_s, singles);
       });
  for (double thr : thresholds) {
    stat("t_all_s", thr,
         [&](const Group& g,
             const std::vector<std::string>& qs) -> std::optional<std::pair<double, double>> {
           double worst = 0.0, sum = 0.0;
           int n = 0;
           for (const auto& q : qs) {
             const auto a = censored_t_first(*multi.at(g).at(q), thr);
             const auto b = censored_t_first(*single.at(g).at(q), thr);
             if (!a || !b) continue;  // no target, or one at the start: on both sides
             worst = std::max(worst, *a);
             sum += *b;
             ++n;
           }
           if (n == 0) return std::nullopt;
           return std::make_pair(worst, sum);
         });
  }
  return c;
}

nlohmann::ordered_json to_json(const MultiQueryComparison& c) {
  nlohmann::ordered_json j;
  j["multi_planner"] = c.multi_planner;
  j["single_planner"] = c.single_planner;
  j["queries"] = c.queries;
  j["scenes"] = c.scenes;
  auto opt = [](const std::optional<double>& v) {
    return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json(nullptr);
  };
  for (const auto& s : c.stats) {
    nlohmann::ordered_json e;
    e["metric"] = s.metric;
    if (s.metric != "duration_s") e["threshold_m"] = s.threshold_m;
    e["groups"] = s.groups;
    e["multi_mean"] = opt(s.multi_mean);
    e["single_mean"] = opt(s.single_mean);
    e["diff_mean"] = opt(s.diff.mean);
    e["diff_lo"] = opt(s.diff.lo);
    e["diff_hi"] = opt(s.diff.hi);
    j["stats"].push_back(std::move(e));
  }
  return j;
}

std::string multi_query_table(const MultiQueryComparison& c) {
  std::string out = "| metric | groups | " + c.multi_planner + " (one mission) | " +
                    c.single_planner + " (one per query) | difference [95 % CI] |\n" +
                    "|---|---|---|---|---|\n";
  char buf[256];
  auto num = [](const std::optional<double>& v) {
    char b[32];
    if (!v) return std::string("-");
    std::snprintf(b, sizeof b, "%.1f", *v);
    return std::string(b);
  };
  for (const auto& s : c.stats) {
    const std::string name = s.metric == "duration_s"
                                 ? "duration (s; single: the sum)"
                                 : "T_all " + threshold_key(s.threshold_m) +
                                       " m (s; multi: the last query's T_1st, single: the sum)";
    std::snprintf(buf, sizeof buf, "| %s | %d | %s | %s | %s [%s, %s] |\n", name.c_str(), s.groups,
                  num(s.multi_mean).c_str(), num(s.single_mean).c_str(), num(s.diff.mean).c_str(),
                  num(s.diff.lo).c_str(), num(s.diff.hi).c_str());
    out += buf;
  }
  return out;
}

}  // namespace sage::sim::eval
