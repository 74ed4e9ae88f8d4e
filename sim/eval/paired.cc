#include "sim/eval/paired.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <tuple>

namespace sage::sim::eval {
namespace {

using Json = nlohmann::ordered_json;

constexpr PairedMetric kMetrics[] = {PairedMetric::kTFirstCensored, PairedMetric::kReachRatio,
                                     PairedMetric::kDuration, PairedMetric::kPath};

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

const ThresholdOutcome* find_threshold(const RunResult& r, double thr) {
  const std::string key = threshold_key(thr);
  for (const ThresholdOutcome& t : r.thresholds) {
    if (threshold_key(t.threshold_m) == key) return &t;
  }
  return nullptr;
}

// splitmix64: a portable stream (std distributions differ between standard libraries).
class Draws {
 public:
  explicit Draws(uint64_t seed) : state_(seed) {}
  size_t below(size_t n) {
    state_ += 0x9E3779B97F4A7C15ull;
    uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    // Top 32 bits scaled to [0, n): bias < n / 2^32, negligible for trial counts.
    return static_cast<size_t>(((z >> 32) * static_cast<uint64_t>(n)) >> 32);
  }

 private:
  uint64_t state_;
};

// Percentile of sorted values at q in [0, 1] (linear interpolation, numpy's default).
double percentile(const std::vector<double>& sorted, double q) {
  const double h = q * static_cast<double>(sorted.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(h));
  if (i + 1 >= sorted.size()) return sorted.back();
  return sorted[i] + (h - static_cast<double>(i)) * (sorted[i + 1] - sorted[i]);
}

MeanCi interval(double mean, int n, std::vector<double> replicates, double confidence) {
  MeanCi out;
  out.n = n;
  out.mean = mean;
  if (replicates.empty()) {
    out.lo = out.hi = mean;
    return out;
  }
  std::sort(replicates.begin(), replicates.end());
  const double a = (1.0 - confidence) / 2.0;
  out.lo = percentile(replicates, a);
  out.hi = percentile(replicates, 1.0 - a);
  return out;
}

std::optional<double> value_of(const RunResult& r, PairedMetric m, double thr) {
  switch (m) {
    case PairedMetric::kTFirstCensored:
      return censored_t_first(r, thr);
    case PairedMetric::kReachRatio:
      return reach_ratio(r, thr);
    case PairedMetric::kDuration:
      return r.duration_s;
    case PairedMetric::kPath:
      return r.path_m;
  }
  return std::nullopt;
}

std::string fixed(double x, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, x);
  std::string s = buf;
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

Json real(const std::optional<double>& x) {
  if (!x || !std::isfinite(*x)) return Json(nullptr);
  const double r = std::round(*x * 1000.0) / 1000.0;
  return Json(r == 0.0 ? 0.0 : r);
}

int decimals_of(PairedMetric m) { return m == PairedMetric::kReachRatio ? 3 : 2; }

std::string cell(const PairedStat* s) {
  if (s == nullptr || !s->diff.mean) return "--";
  const int d = decimals_of(s->metric);
  std::string out = (*s->diff.mean > 0 ? "+" : "") + fixed(*s->diff.mean, d);
  if (s->diff.n > 1) out += " [" + fixed(*s->diff.lo, d) + ", " + fixed(*s->diff.hi, d) + "]";
  return out;
}

const PairedStat* find_stat(const PairedComparison& c, PairedMetric m, double thr) {
  for (const PairedStat& s : c.stats) {
    if (s.metric != m) continue;
    if (!metric_has_threshold(m) || threshold_key(s.threshold_m) == threshold_key(thr)) return &s;
  }
  return nullptr;
}

std::vector<double> thresholds_of(const std::vector<PairedComparison>& cs) {
  std::map<std::string, double> by_key;
  for (const PairedComparison& c : cs) {
    for (const PairedStat& s : c.stats) {
      if (metric_has_threshold(s.metric)) by_key.emplace(threshold_key(s.threshold_m), s.threshold_m);
    }
  }
  std::vector<double> out;
  for (const auto& [k, v] : by_key) out.push_back(v);
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

std::optional<double> censored_t_first(const RunResult& run, double threshold_m) {
  const ThresholdOutcome* t = find_threshold(run, threshold_m);
  if (t == nullptr || run.total <= 0 || t->within_at_start) return std::nullopt;
  if (t->t_first_s) return *t->t_first_s;
  return run.duration_s;
}

std::optional<double> reach_ratio(const RunResult& run, double threshold_m) {
  const ThresholdOutcome* t = find_threshold(run, threshold_m);
  if (t == nullptr || run.total <= 0) return std::nullopt;
  return static_cast<double>(t->reached) / static_cast<double>(run.total);
}

std::optional<double> median(std::vector<double> v) {
  if (v.empty()) return std::nullopt;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

MeanCi bootstrap_mean(std::span<const double> values, const BootstrapOptions& o) {
  MeanCi out;
  if (values.empty()) return out;
  const size_t n = values.size();
  double sum = 0.0;
  for (double v : values) sum += v;
  const double mean = sum / static_cast<double>(n);
  std::vector<double> reps;
  if (n > 1) {
    Draws draws(o.seed);
    reps.reserve(static_cast<size_t>(o.samples));
    for (int b = 0; b < o.samples; ++b) {
      double s = 0.0;
      for (size_t i = 0; i < n; ++i) s += values[draws.below(n)];
      reps.push_back(s / static_cast<double>(n));
    }
  }
  return interval(mean, static_cast<int>(n), std::move(reps), o.confidence);
}

MeanCi bootstrap_pooled_mean(const std::vector<std::vector<double>>& clusters,
                             const BootstrapOptions& o) {
  std::vector<const std::vector<double>*> cs;
  size_t n = 0;
  double sum = 0.0;
  for (const auto& c : clusters) {
    if (c.empty()) continue;
    cs.push_back(&c);
    n += c.size();
    for (double v : c) sum += v;
  }
  MeanCi out;
  if (n == 0) return out;
  const double mean = sum / static_cast<double>(n);
  std::vector<double> reps;
  if (n > 1) {
    Draws draws(o.seed);
    reps.reserve(static_cast<size_t>(o.samples));
    for (int b = 0; b < o.samples; ++b) {
      double s = 0.0;
      size_t count = 0;
      for (size_t k = 0; k < cs.size(); ++k) {
        const std::vector<double>& c = *cs[draws.below(cs.size())];
        for (size_t i = 0; i < c.size(); ++i) s += c[draws.below(c.size())];
        count += c.size();
      }
      reps.push_back(s / static_cast<double>(count));
    }
  }
  return interval(mean, static_cast<int>(n), std::move(reps), o.confidence);
}

std::string_view metric_key(PairedMetric m) {
  switch (m) {
    case PairedMetric::kTFirstCensored:
      return "t_first_censored_s";
    case PairedMetric::kReachRatio:
      return "rt";
    case PairedMetric::kDuration:
      return "duration_s";
    case PairedMetric::kPath:
      return "path_m";
  }
  return "?";
}

bool metric_has_threshold(PairedMetric m) {
  return m == PairedMetric::kTFirstCensored || m == PairedMetric::kReachRatio;
}

std::vector<PairedComparison> paired_comparisons(const std::vector<RunResult>& runs,
                                                 const std::string& planner,
                                                 const BootstrapOptions& options) {
  const std::string me = lower(planner);
  // Thresholds over every run.
  std::map<std::string, double> thr_by_key;
  for (const RunResult& r : runs) {
    for (const ThresholdOutcome& t : r.thresholds) {
      thr_by_key.emplace(threshold_key(t.threshold_m), t.threshold_m);
    }
  }
  std::vector<double> thresholds;
  for (const auto& [k, v] : thr_by_key) thresholds.push_back(v);
  std::sort(thresholds.begin(), thresholds.end());

  using PairKey = std::pair<std::string, std::string>;           // scene, query
  using TrialKey = std::tuple<std::string, std::string, int, uint64_t>;  // + trial, seed
  std::vector<PairKey> pair_order;
  std::map<TrialKey, const RunResult*> mine;
  std::vector<std::string> baselines;
  for (const RunResult& r : runs) {
    if (lower(r.planner) == me) {
      const PairKey pk{r.scene, r.query};
      if (std::find(pair_order.begin(), pair_order.end(), pk) == pair_order.end()) {
        pair_order.push_back(pk);
      }
      mine.emplace(TrialKey{r.scene, r.query, r.trial, r.seed}, &r);
    } else if (std::find(baselines.begin(), baselines.end(), r.planner) == baselines.end()) {
      baselines.push_back(r.planner);
    }
  }
  std::vector<PairedComparison> out;
  for (const std::string& b : baselines) {
    // Paired runs per map-query pair, in trial order.
    std::map<PairKey, std::vector<std::pair<const RunResult*, const RunResult*>>> paired;
    for (const RunResult& r : runs) {
      if (r.planner != b) continue;
      auto it = mine.find(TrialKey{r.scene, r.query, r.trial, r.seed});
      if (it != mine.end()) paired[{r.scene, r.query}].push_back({it->second, &r});
    }
    struct Slot {
      PairedMetric m;
      double thr;
    };
    std::vector<Slot> slots;
    for (PairedMetric m : kMetrics) {
      if (metric_has_threshold(m)) {
        for (double t : thresholds) slots.push_back({m, t});
      } else {
        slots.push_back({m, 0.0});
      }
    }
    std::vector<std::vector<std::vector<double>>> pooled_diffs(slots.size());
    std::vector<std::vector<double>> pooled_mine(slots.size()), pooled_base(slots.size());
    int pooled_trials = 0;
    std::vector<PairedStat> pooled_stats(slots.size());
    for (const PairKey& pk : pair_order) {
      auto it = paired.find(pk);
      if (it == paired.end() || it->second.empty()) continue;
      auto& trials = it->second;
      std::sort(trials.begin(), trials.end(), [](const auto& x, const auto& y) {
        return std::tie(x.first->trial, x.first->seed) < std::tie(y.first->trial, y.first->seed);
      });
      PairedComparison c;
      c.planner = planner;
      c.baseline = b;
      c.scene = pk.first;
      c.query = pk.second;
      c.trials = static_cast<int>(trials.size());
      pooled_trials += c.trials;
      for (size_t si = 0; si < slots.size(); ++si) {
        std::vector<double> d, a, bb;
        for (const auto& [x, y] : trials) {
          const auto vx = value_of(*x, slots[si].m, slots[si].thr);
          const auto vy = value_of(*y, slots[si].m, slots[si].thr);
          if (!vx || !vy) continue;
          d.push_back(*vx - *vy);
          a.push_back(*vx);
          bb.push_back(*vy);
        }
        PairedStat s;
        s.metric = slots[si].m;
        s.threshold_m = slots[si].thr;
        s.diff = bootstrap_mean(d, options);
        if (!a.empty()) {
          double sa = 0.0, sb = 0.0;
          for (size_t i = 0; i < a.size(); ++i) {
            sa += a[i];
            sb += bb[i];
          }
          s.planner_mean = sa / static_cast<double>(a.size());
          s.baseline_mean = sb / static_cast<double>(a.size());
          PairedStat& p = pooled_stats[si];
          ++p.pairs;
          if (*s.diff.mean < 0.0) ++p.pairs_lower;
          if (*s.diff.mean > 0.0) ++p.pairs_higher;
          pooled_mine[si].insert(pooled_mine[si].end(), a.begin(), a.end());
          pooled_base[si].insert(pooled_base[si].end(), bb.begin(), bb.end());
        }
        pooled_diffs[si].push_back(std::move(d));
        c.stats.push_back(s);
      }
      out.push_back(std::move(c));
    }
    if (pooled_trials == 0) continue;
    PairedComparison pooled;
    pooled.planner = planner;
    pooled.baseline = b;
    pooled.trials = pooled_trials;
    for (size_t si = 0; si < slots.size(); ++si) {
      PairedStat& s = pooled_stats[si];
      s.metric = slots[si].m;
      s.threshold_m = slots[si].thr;
      s.diff = bootstrap_pooled_mean(pooled_diffs[si], options);
      if (!pooled_mine[si].empty()) {
        double sa = 0.0, sb = 0.0;
        for (double v : pooled_mine[si]) sa += v;
        for (double v : pooled_base[si]) sb += v;
        s.planner_mean = sa / static_cast<double>(pooled_mine[si].size());
        s.baseline_mean = sb / static_cast<double>(pooled_base[si].size());
      }
      pooled.stats.push_back(s);
    }
    out.push_back(std::move(pooled));
  }
  return out;
}

Json to_json(const PairedComparison& c) {
  Json j;
  j["planner"] = c.planner;
  j["baseline"] = c.baseline;
  j["scene"] = c.pooled() ? Json(nullptr) : Json(c.scene);
  j["query"] = c.pooled() ? Json(nullptr) : Json(c.query);
  j["trials"] = c.trials;
  Json stats = Json::array();
  for (const PairedStat& s : c.stats) {
    Json e;
    e["metric"] = std::string(metric_key(s.metric));
    e["threshold_m"] = metric_has_threshold(s.metric) ? Json(threshold_key(s.threshold_m))
                                                      : Json(nullptr);
    e["n"] = s.diff.n;
    e["diff_mean"] = real(s.diff.mean);
    e["ci_lo"] = real(s.diff.lo);
    e["ci_hi"] = real(s.diff.hi);
    e["planner_mean"] = real(s.planner_mean);
    e["baseline_mean"] = real(s.baseline_mean);
    if (c.pooled()) {
      e["pairs"] = s.pairs;
      e["pairs_lower"] = s.pairs_lower;
      e["pairs_higher"] = s.pairs_higher;
    }
    stats.push_back(e);
  }
  j["stats"] = stats;
  return j;
}

namespace {
std::string table(const std::vector<PairedComparison>& cs, bool pooled) {
  const std::vector<double> thresholds = thresholds_of(cs);
  bool any = false;
  for (const PairedComparison& c : cs) any = any || c.pooled() == pooled;
  if (!any) return "";
  std::ostringstream os;
  os << "| Thr. | Baseline |" << (pooled ? " Pairs |" : " Map | Query |")
     << " Trials | ΔT_1st cens. (s) [95 % CI] |" << (pooled ? " T_1st lower (pairs) |" : "")
     << " ΔR/T [95 % CI] | ΔDur. (s) [95 % CI] | ΔPath (m) [95 % CI] |\n"
     << (pooled ? "|---|---|---:|---:|---:|---:|---:|---:|---:|\n"
                : "|---|---|---|---|---:|---:|---:|---:|---:|\n");
  for (double thr : thresholds) {
    for (const PairedComparison& c : cs) {
      if (c.pooled() != pooled) continue;
      const PairedStat* t1 = find_stat(c, PairedMetric::kTFirstCensored, thr);
      os << "| " << threshold_key(thr) << " m | " << c.baseline << " | ";
      if (pooled) {
        os << (t1 ? t1->pairs : 0) << " | ";
      } else {
        os << scene_label(c.scene) << " | " << c.query << " | ";
      }
      os << c.trials << " | " << cell(t1) << " | ";
      if (pooled) {
        os << (t1 ? std::to_string(t1->pairs_lower) + "/" + std::to_string(t1->pairs) : "--")
           << " | ";
      }
      os << cell(find_stat(c, PairedMetric::kReachRatio, thr)) << " | "
         << cell(find_stat(c, PairedMetric::kDuration, 0.0)) << " | "
         << cell(find_stat(c, PairedMetric::kPath, 0.0)) << " |\n";
    }
  }
  return os.str();
}
}  // namespace

std::string paired_pooled_table(const std::vector<PairedComparison>& cs) { return table(cs, true); }
std::string paired_pairs_table(const std::vector<PairedComparison>& cs) { return table(cs, false); }

}  // namespace sage::sim::eval
