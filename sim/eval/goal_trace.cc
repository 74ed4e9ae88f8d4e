#include "sim/eval/goal_trace.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <unordered_map>

#include "sim/eval/results.h"

namespace sage::sim::eval {
namespace {

using Json = nlohmann::ordered_json;

Json real(double x) {
  if (!std::isfinite(x)) return Json(nullptr);
  const double r = std::round(x * 1000.0) / 1000.0;
  return Json(r == 0.0 ? 0.0 : r);
}
Json opt(const std::optional<double>& x) { return x ? real(*x) : Json(nullptr); }
Json vec(const Eigen::Vector3d& v) { return Json::array({real(v.x()), real(v.y()), real(v.z())}); }

void earliest(std::optional<double>& slot, double t) {
  if (!slot || t < *slot) slot = t;
}

std::string fixed(double x, int d) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", d, x);
  std::string s = buf;
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}
std::string opt_s(const std::optional<double>& x, int d = 1) { return x ? fixed(*x, d) : "--"; }

std::string gt_name(const GtMatch& m) {
  if (m.instance_id == 0) return "none";
  return m.category + " #" + std::to_string(m.instance_id) + (m.target ? " (target)" : "");
}

// Goal class of a decision for the time split.
enum class Doing { kIdle, kFrontier, kTarget, kOther, kNone };
Doing doing(const TraceDecision& d) {
  if (d.decision.end != mission::CycleEnd::kGoal) return Doing::kIdle;
  if (d.decision.kind == mission::GoalKind::kFrontier) return Doing::kFrontier;
  if (d.decision.kind != mission::GoalKind::kObject) return Doing::kIdle;
  if (d.goal_match.target) return Doing::kTarget;
  return d.goal_match.instance_id != 0 ? Doing::kOther : Doing::kNone;
}

size_t threshold_index(const GoalTrace& t, double thr) {
  for (size_t i = 0; i < t.thresholds_m.size(); ++i) {
    if (threshold_key(t.thresholds_m[i]) == threshold_key(thr)) return i;
  }
  return t.thresholds_m.size();
}

}  // namespace

TraceRecorder::TraceRecorder(const Scene& scene, std::vector<TargetObject> targets,
                             common::Time mission_start, TraceRecorderConfig config)
    : scene_(&scene), targets_(std::move(targets)), start_(mission_start), config_(config) {
  for (const TargetObject& t : targets_) {
    TargetTimeline tl;
    tl.instance_id = t.instance_id;
    tl.category = t.category;
    timeline_.push_back(tl);
  }
  pixel_counts_.assign(targets_.size(), 0);
}

double TraceRecorder::since_start(common::Time t) const {
  return std::max(0.0, (t - start_).seconds());
}

GtMatch TraceRecorder::match(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) const {
  FoundObject f;
  f.box_min_m = lo;
  f.box_max_m = hi;
  const FoundReport r = match_found(*scene_, targets_, std::span<const FoundObject>(&f, 1));
  return r.matches.front();
}

void TraceRecorder::on_decision(const mission::GoalDecision& d) {
  TraceDecision td;
  td.t_s = since_start(d.stamp);
  td.decision = d;
  auto timeline_of = [&](int32_t id) -> TargetTimeline* {
    for (TargetTimeline& tl : timeline_) {
      if (tl.instance_id == id) return &tl;
    }
    return nullptr;
  };
  for (const mission::ObjectCandidate& c : d.candidates) {
    GtMatch m = match(c.box_min_m, c.box_max_m);
    if (m.target) {
      if (TargetTimeline* tl = timeline_of(m.instance_id)) earliest(tl->first_candidate_s, td.t_s);
    }
    td.candidate_matches.push_back(std::move(m));
  }
  for (const mission::ObjectCandidate& c : d.withheld) {
    td.withheld_matches.push_back(match(c.box_min_m, c.box_max_m));
  }
  if (d.kind == mission::GoalKind::kObject) {
    td.goal_match = match(d.instance_box_min_m, d.instance_box_max_m);
    if (td.goal_match.target && d.end == mission::CycleEnd::kGoal) {
      if (TargetTimeline* tl = timeline_of(td.goal_match.instance_id)) {
        earliest(tl->first_goal_s, td.t_s);
      }
    }
  }
  decisions_.push_back(std::move(td));
}

void TraceRecorder::on_objects(common::Time stamp, std::span<const FoundObject> objects) {
  const double t = since_start(stamp);
  const FoundReport r = match_found(*scene_, targets_, objects, config_.min_memory_similarity);
  for (size_t i = 0; i < objects.size(); ++i) {
    if (objects[i].normalized_similarity < config_.min_memory_similarity) continue;
    if (!r.matches[i].target) continue;
    for (TargetTimeline& tl : timeline_) {
      if (tl.instance_id == r.matches[i].instance_id) earliest(tl.first_in_memory_s, t);
    }
  }
}

void TraceRecorder::on_color_frame(common::Time stamp, const uint8_t* data, int width, int height,
                                   size_t step_bytes, const Eigen::Vector3d& camera_position_m) {
  if (data == nullptr || targets_.empty() || width <= 0 || height <= 0) return;
  std::fill(pixel_counts_.begin(), pixel_counts_.end(), 0);
  std::unordered_map<int32_t, size_t> index;
  for (size_t i = 0; i < targets_.size(); ++i) index.emplace(targets_[i].instance_id, i);
  for (int v = 0; v < height; ++v) {
    const uint8_t* row = data + static_cast<size_t>(v) * step_bytes;
    int32_t last = 0;
    size_t last_index = targets_.size();
    for (int u = 0; u < width; ++u) {
      int32_t id;
      std::memcpy(&id, row + static_cast<size_t>(u) * 4, 4);
      if (id <= 0) continue;
      if (id != last) {
        last = id;
        auto it = index.find(id);
        last_index = it == index.end() ? targets_.size() : it->second;
      }
      if (last_index < targets_.size()) ++pixel_counts_[last_index];
    }
  }
  const double t = since_start(stamp);
  for (size_t i = 0; i < targets_.size(); ++i) {
    if (pixel_counts_[i] < config_.min_visible_pixels || timeline_[i].first_visible_s) continue;
    timeline_[i].first_visible_s = t;
    timeline_[i].first_visible_distance_m = distance_to_box(targets_[i].bounds, camera_position_m);
  }
}

GoalTrace TraceRecorder::finish(const Info& info, const MissionMetrics& m) const {
  GoalTrace t;
  t.scene = info.scene;
  t.query = info.query;
  t.planner = info.planner;
  t.trial = info.trial;
  t.seed = info.seed;
  t.duration_s = m.duration_s;
  t.decisions = decisions_;
  std::stable_sort(t.decisions.begin(), t.decisions.end(),
                   [](const TraceDecision& a, const TraceDecision& b) { return a.t_s < b.t_s; });
  t.targets = timeline_;
  for (const ThresholdMetrics& th : m.thresholds) {
    t.thresholds_m.push_back(th.threshold_m);
    t.t_first_s.push_back(th.t_first_s);
    t.within_at_start.push_back(th.within_at_start);
    t.first_target.push_back(th.first_instance_id);
    for (size_t i = 0; i < t.targets.size(); ++i) {
      t.targets[i].reach_s.push_back(i < th.target_reach_s.size() ? th.target_reach_s[i]
                                                                  : std::nullopt);
    }
  }
  return t;
}

std::string T1stBreakdown::main_withheld_reason() const {
  std::string best;
  int n = 0;
  for (const auto& [reason, count] : target_withheld) {
    if (count > n) {
      n = count;
      best = reason;
    }
  }
  return best;
}

T1stBreakdown breakdown(const GoalTrace& t, double threshold_m) {
  T1stBreakdown b;
  b.threshold_m = threshold_m;
  const size_t ti = threshold_index(t, threshold_m);
  if (ti < t.thresholds_m.size()) {
    b.t_first_s = t.t_first_s[ti];
    b.within_at_start = t.within_at_start[ti];
  }
  b.horizon_s = b.t_first_s ? *b.t_first_s : t.duration_s;
  for (const TargetTimeline& tl : t.targets) {
    if (tl.first_visible_s) earliest(b.first_visible_s, *tl.first_visible_s);
    if (tl.first_in_memory_s) earliest(b.first_in_memory_s, *tl.first_in_memory_s);
    if (tl.first_candidate_s) earliest(b.first_candidate_s, *tl.first_candidate_s);
    if (tl.first_goal_s) earliest(b.first_goal_s, *tl.first_goal_s);
  }
  const double H = b.horizon_s;
  double idle_before = t.decisions.empty() ? H : std::min(H, t.decisions.front().t_s);
  b.idle_s += std::max(0.0, idle_before);
  for (size_t i = 0; i < t.decisions.size(); ++i) {
    const TraceDecision& d = t.decisions[i];
    if (d.t_s >= H) break;
    const double end = i + 1 < t.decisions.size() ? std::min(H, t.decisions[i + 1].t_s) : H;
    const double dt = std::max(0.0, end - d.t_s);
    const Doing what = doing(d);
    switch (what) {
      case Doing::kIdle:
        b.idle_s += dt;
        break;
      case Doing::kFrontier:
        b.frontier_s += dt;
        ++b.frontier_goals;
        break;
      case Doing::kTarget:
        b.object_target_s += dt;
        ++b.object_goals_target;
        break;
      case Doing::kOther:
        b.object_other_s += dt;
        ++b.object_goals_other;
        break;
      case Doing::kNone:
        b.object_none_s += dt;
        ++b.object_goals_other;
        break;
    }
    const bool offered = std::any_of(d.candidate_matches.begin(), d.candidate_matches.end(),
                                     [](const GtMatch& m) { return m.target; });
    if (offered && what != Doing::kTarget) ++b.target_offered_not_chosen;
    if (!offered) {
      // The furthest a target's instance got this cycle (one count per cycle).
      int best = -1;
      for (size_t k = 0; k < d.withheld_matches.size() && k < d.decision.withheld.size(); ++k) {
        if (d.withheld_matches[k].target)
          best = std::max<int>(best, d.decision.withheld[k].withheld);
      }
      if (best > 0)
        ++b.target_withheld[std::string(mission::withheld_name(static_cast<uint8_t>(best)))];
    }
  }
  return b;
}

Json to_json(const GoalTrace& t) {
  Json j;
  j["scene"] = t.scene;
  j["query"] = t.query;
  j["planner"] = t.planner;
  j["trial"] = t.trial;
  j["seed"] = t.seed;
  j["duration_s"] = real(t.duration_s);
  Json th = Json::array();
  for (size_t i = 0; i < t.thresholds_m.size(); ++i) {
    th.push_back({{"threshold_m", real(t.thresholds_m[i])},
                  {"t_first_s", opt(t.t_first_s[i])},
                  {"within_at_start", static_cast<bool>(t.within_at_start[i])},
                  {"first_target", t.first_target[i]}});
  }
  j["thresholds"] = th;
  Json targets = Json::array();
  for (const TargetTimeline& tl : t.targets) {
    Json r = Json::array();
    for (const auto& x : tl.reach_s) r.push_back(opt(x));
    targets.push_back({{"instance_id", tl.instance_id},
                       {"category", tl.category},
                       {"first_visible_s", opt(tl.first_visible_s)},
                       {"first_visible_distance_m", real(tl.first_visible_distance_m)},
                       {"first_in_memory_s", opt(tl.first_in_memory_s)},
                       {"first_candidate_s", opt(tl.first_candidate_s)},
                       {"first_goal_s", opt(tl.first_goal_s)},
                       {"reach_s", r}});
  }
  j["targets"] = targets;
  auto match_json = [](const GtMatch& m) {
    return Json{{"instance_id", m.instance_id},
                {"category", m.category},
                {"overlap", real(m.overlap_fraction)},
                {"target", m.target}};
  };
  Json ds = Json::array();
  for (const TraceDecision& td : t.decisions) {
    const mission::GoalDecision& d = td.decision;
    Json e;
    e["t_s"] = real(td.t_s);
    e["replan"] = d.replan;
    e["trigger"] = d.trigger;
    e["end"] = std::string(mission::to_string(d.end));
    e["kind"] = std::string(mission::to_string(d.kind));
    e["frontier_id"] = d.frontier_id;
    e["instance_id"] = d.instance_id;
    e["start_m"] = vec(d.start_m);
    e["goal_m"] = vec(d.goal_m);
    e["goal_yaw_rad"] = real(d.goal_yaw_rad);
    e["path_length_m"] = real(d.path_length_m);
    e["geometric_cost_s"] = real(d.geometric_cost_s);
    e["cost"] = real(d.cost);
    e["first_choice"] = d.first_choice;
    e["frontier_similarity"] = real(d.frontier_similarity);
    e["frontier_confidence"] = real(d.frontier_confidence);
    e["instance_similarity"] = real(d.instance_similarity);
    e["instance_similarity_normalized"] = real(d.instance_similarity_normalized);
    e["instance_box_min_m"] = vec(d.instance_box_min_m);
    e["instance_box_max_m"] = vec(d.instance_box_max_m);
    e["has_zone"] = d.has_zone;
    e["zone_id"] = d.zone_id;
    e["zone_similarity"] = real(d.zone_similarity);
    e["sop_frontiers"] = d.sop_frontiers;
    e["sop_objects"] = d.sop_objects;
    e["goal_match"] = match_json(td.goal_match);
    Json cs = Json::array();
    for (size_t k = 0; k < d.candidates.size(); ++k) {
      const mission::ObjectCandidate& c = d.candidates[k];
      Json cj{{"instance_id", c.instance_id},
              {"position_m", vec(c.position_m)},
              {"similarity", real(c.similarity)},
              {"similarity_normalized", real(c.similarity_normalized)},
              {"box_min_m", vec(c.box_min_m)},
              {"box_max_m", vec(c.box_max_m)},
              {"geometric_cost_s", real(c.geometric_cost_s)},
              {"cost", real(c.cost)}};
      if (k < td.candidate_matches.size()) cj["match"] = match_json(td.candidate_matches[k]);
      cs.push_back(cj);
    }
    e["candidates"] = cs;
    Json ws = Json::array();
    for (size_t k = 0; k < d.withheld.size(); ++k) {
      const mission::ObjectCandidate& c = d.withheld[k];
      Json cj{{"instance_id", c.instance_id},
              {"reason", std::string(mission::withheld_name(c.withheld))},
              {"position_m", vec(c.position_m)},
              {"similarity", real(c.similarity)},
              {"similarity_normalized", real(c.similarity_normalized)},
              {"box_min_m", vec(c.box_min_m)},
              {"box_max_m", vec(c.box_max_m)}};
      if (k < td.withheld_matches.size()) cj["match"] = match_json(td.withheld_matches[k]);
      ws.push_back(cj);
    }
    e["withheld"] = ws;
    ds.push_back(e);
  }
  j["decisions"] = ds;
  return j;
}

namespace {
std::optional<double> get_opt(const Json& j, const char* k) {
  if (!j.contains(k) || j[k].is_null()) return std::nullopt;
  return j[k].get<double>();
}
Eigen::Vector3d get_vec(const Json& j, const char* k) {
  const Json& a = j.at(k);
  if (!a.is_array() || a.size() != 3) throw std::runtime_error(std::string(k) + ": not a 3-vector");
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  return {a[0].is_null() ? kNaN : a[0].get<double>(), a[1].is_null() ? kNaN : a[1].get<double>(),
          a[2].is_null() ? kNaN : a[2].get<double>()};
}
GtMatch get_match(const Json& j) {
  GtMatch m;
  m.instance_id = j.at("instance_id").get<int32_t>();
  m.category = j.at("category").get<std::string>();
  m.overlap_fraction = j.at("overlap").get<double>();
  m.target = j.at("target").get<bool>();
  return m;
}
template <typename E>
E parse_enum(const std::string& s, std::initializer_list<E> all, const char* what) {
  for (E e : all) {
    if (mission::to_string(e) == s) return e;
  }
  throw std::runtime_error(std::string("unknown ") + what + " '" + s + "'");
}
}  // namespace

common::Result<GoalTrace> parse_goal_trace(std::string_view text) {
  try {
    const Json j = Json::parse(text);
    GoalTrace t;
    t.scene = j.at("scene").get<std::string>();
    t.query = j.at("query").get<std::string>();
    t.planner = j.at("planner").get<std::string>();
    t.trial = j.at("trial").get<int32_t>();
    t.seed = j.at("seed").get<uint64_t>();
    t.duration_s = j.at("duration_s").get<double>();
    for (const Json& th : j.at("thresholds")) {
      t.thresholds_m.push_back(th.at("threshold_m").get<double>());
      t.t_first_s.push_back(get_opt(th, "t_first_s"));
      t.within_at_start.push_back(th.at("within_at_start").get<bool>());
      t.first_target.push_back(th.at("first_target").get<int32_t>());
    }
    for (const Json& tj : j.at("targets")) {
      TargetTimeline tl;
      tl.instance_id = tj.at("instance_id").get<int32_t>();
      tl.category = tj.at("category").get<std::string>();
      tl.first_visible_s = get_opt(tj, "first_visible_s");
      tl.first_visible_distance_m = tj.at("first_visible_distance_m").get<double>();
      tl.first_in_memory_s = get_opt(tj, "first_in_memory_s");
      tl.first_candidate_s = get_opt(tj, "first_candidate_s");
      tl.first_goal_s = get_opt(tj, "first_goal_s");
      for (const Json& r : tj.at("reach_s")) {
        tl.reach_s.push_back(r.is_null() ? std::nullopt : std::optional<double>(r.get<double>()));
      }
      t.targets.push_back(std::move(tl));
    }
    using mission::CycleEnd;
    using mission::GoalKind;
    for (const Json& e : j.at("decisions")) {
      TraceDecision td;
      td.t_s = e.at("t_s").get<double>();
      mission::GoalDecision& d = td.decision;
      d.replan = e.at("replan").get<uint32_t>();
      d.trigger = e.at("trigger").get<std::string>();
      d.end = parse_enum<CycleEnd>(
          e.at("end").get<std::string>(),
          {CycleEnd::kGoal, CycleEnd::kFinished, CycleEnd::kNoReachableGoal,
           CycleEnd::kTrajectoryFailed, CycleEnd::kLookAround, CycleEnd::kError},
          "end");
      d.kind =
          parse_enum<GoalKind>(e.at("kind").get<std::string>(),
                               {GoalKind::kNone, GoalKind::kFrontier, GoalKind::kObject}, "kind");
      d.frontier_id = e.at("frontier_id").get<uint64_t>();
      d.instance_id = e.at("instance_id").get<uint64_t>();
      d.start_m = get_vec(e, "start_m");
      d.goal_m = get_vec(e, "goal_m");
      d.goal_yaw_rad = e.at("goal_yaw_rad").get<double>();
      d.path_length_m = e.at("path_length_m").get<double>();
      d.geometric_cost_s = e.at("geometric_cost_s").get<double>();
      d.cost = e.at("cost").get<double>();
      d.first_choice = e.at("first_choice").get<bool>();
      d.frontier_similarity = e.at("frontier_similarity").get<double>();
      d.frontier_confidence = e.at("frontier_confidence").get<double>();
      d.instance_similarity = e.at("instance_similarity").get<float>();
      d.instance_similarity_normalized = e.at("instance_similarity_normalized").get<float>();
      d.instance_box_min_m = get_vec(e, "instance_box_min_m");
      d.instance_box_max_m = get_vec(e, "instance_box_max_m");
      d.has_zone = e.at("has_zone").get<bool>();
      d.zone_id = e.at("zone_id").get<uint64_t>();
      d.zone_similarity = e.at("zone_similarity").get<double>();
      d.sop_frontiers = e.at("sop_frontiers").get<uint32_t>();
      d.sop_objects = e.at("sop_objects").get<uint32_t>();
      td.goal_match = get_match(e.at("goal_match"));
      for (const Json& c : e.at("candidates")) {
        mission::ObjectCandidate oc;
        oc.instance_id = c.at("instance_id").get<uint64_t>();
        oc.position_m = get_vec(c, "position_m");
        oc.similarity = c.at("similarity").get<float>();
        oc.similarity_normalized = c.at("similarity_normalized").get<float>();
        oc.box_min_m = get_vec(c, "box_min_m");
        oc.box_max_m = get_vec(c, "box_max_m");
        oc.geometric_cost_s = c.value("geometric_cost_s", 0.0);
        oc.cost = c.value("cost", 0.0);
        d.candidates.push_back(oc);
        td.candidate_matches.push_back(c.contains("match") ? get_match(c["match"]) : GtMatch{});
      }
      if (e.contains("withheld")) {
        for (const Json& c : e.at("withheld")) {
          mission::ObjectCandidate oc;
          oc.instance_id = c.at("instance_id").get<uint64_t>();
          const std::string reason = c.at("reason").get<std::string>();
          oc.withheld = 0;
          for (uint8_t code = 1; code <= mission::kWithheldCodeMax; ++code) {
            if (mission::withheld_name(code) == reason) oc.withheld = code;
          }
          if (oc.withheld == 0)
            throw std::runtime_error("unknown withheld reason '" + reason + "'");
          oc.position_m = get_vec(c, "position_m");
          oc.similarity = c.at("similarity").get<float>();
          oc.similarity_normalized = c.at("similarity_normalized").get<float>();
          oc.box_min_m = get_vec(c, "box_min_m");
          oc.box_max_m = get_vec(c, "box_max_m");
          d.withheld.push_back(oc);
          td.withheld_matches.push_back(c.contains("match") ? get_match(c["match"]) : GtMatch{});
        }
      }
      if (auto s = mission::validate(d); !s.ok()) {
        return common::Error{"goal trace: decision at " + fixed(td.t_s, 3) +
                             " s: " + s.error().message};
      }
      t.decisions.push_back(std::move(td));
    }
    return t;
  } catch (const std::exception& e) {
    return common::Error{std::string("goal trace: ") + e.what()};
  }
}

common::Status write_goal_traces(const std::string& path, std::span<const GoalTrace> traces) {
  std::error_code ec;
  const std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path(), ec);
  std::ofstream f(path, std::ios::binary);
  if (!f) return common::Error{"goal trace: cannot open " + path};
  Json doc;
  doc["traces"] = Json::array();
  for (const GoalTrace& t : traces) doc["traces"].push_back(to_json(t));
  f << doc.dump(1) << "\n";
  if (!f) return common::Error{"goal trace: write failed: " + path};
  return common::ok_status();
}

common::Result<std::vector<GoalTrace>> read_goal_traces(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return common::Error{"goal trace: cannot read " + path};
  std::stringstream ss;
  ss << f.rdbuf();
  Json doc;
  try {
    doc = Json::parse(ss.str());
  } catch (const std::exception& e) {
    return common::Error{"goal trace " + path + ": " + e.what()};
  }
  if (!doc.is_object() || !doc.contains("traces") || !doc["traces"].is_array()) {
    return common::Error{"goal trace " + path + ": expected {\"traces\": [...]}"};
  }
  std::vector<GoalTrace> out;
  for (const Json& t : doc["traces"]) {
    auto parsed = parse_goal_trace(t.dump());
    if (!parsed.ok()) return common::Error{path + ": " + parsed.error().message};
    out.push_back(std::move(*parsed));
  }
  return out;
}

std::string explain(const GoalTrace& t) {
  std::ostringstream os;
  os << "### " << scene_label(t.scene) << " / " << t.query << " / " << t.planner << " / trial "
     << t.trial << " (seed " << t.seed << ")\n\n";
  os << "Mission " << fixed(t.duration_s, 1) << " s, " << t.decisions.size()
     << " replanning cycles. T_1st:";
  for (size_t i = 0; i < t.thresholds_m.size(); ++i) {
    os << " " << threshold_key(t.thresholds_m[i]) << " m ";
    if (t.within_at_start[i]) {
      os << "within at start";
    } else if (t.t_first_s[i]) {
      std::string who = "#" + std::to_string(t.first_target[i]);
      for (const TargetTimeline& tl : t.targets) {
        if (tl.instance_id == t.first_target[i]) who = tl.category + " " + who;
      }
      os << fixed(*t.t_first_s[i], 2) << " s (" << who << ")";
    } else {
      os << "never";
    }
    os << (i + 1 < t.thresholds_m.size() ? ";" : ".\n\n");
  }
  if (t.targets.empty()) {
    os << "No target in this scene for the query.\n\n";
  } else {
    os << "| Target | Visible (s, at m) | In memory (s) | Offered (s) | Goal (s) |";
    for (double thr : t.thresholds_m) os << " Reached " << threshold_key(thr) << " m (s) |";
    os << "\n|---|---|---:|---:|---:|";
    for (size_t i = 0; i < t.thresholds_m.size(); ++i) os << "---:|";
    os << "\n";
    for (const TargetTimeline& tl : t.targets) {
      os << "| " << tl.category << " #" << tl.instance_id << " | "
         << (tl.first_visible_s
                 ? fixed(*tl.first_visible_s, 1) + " at " + fixed(tl.first_visible_distance_m, 1)
                 : "--")
         << " | " << opt_s(tl.first_in_memory_s) << " | " << opt_s(tl.first_candidate_s) << " | "
         << opt_s(tl.first_goal_s) << " |";
      for (const auto& r : tl.reach_s) os << " " << opt_s(r) << " |";
      os << "\n";
    }
    os << "\n";
  }
  if (t.thresholds_m.empty()) return os.str();
  const T1stBreakdown b = breakdown(t, t.thresholds_m.front());
  os << "Before "
     << (b.t_first_s ? "the first reach at " + threshold_key(b.threshold_m) + " m ("
                     : "the end (nothing reached within " + threshold_key(b.threshold_m) + " m, ")
     << fixed(b.horizon_s, 1) << " s): frontiers " << fixed(b.frontier_s, 1) << " s ("
     << b.frontier_goals << " goals), object viewpoints on targets " << fixed(b.object_target_s, 1)
     << " s (" << b.object_goals_target << "), on other objects " << fixed(b.object_other_s, 1)
     << " s, on no object " << fixed(b.object_none_s, 1) << " s (" << b.object_goals_other
     << " such goals), idle / retries " << fixed(b.idle_s, 1) << " s; a target's viewpoint was "
     << "offered but not chosen in " << b.target_offered_not_chosen << " cycles.\n\n";
  os << "| t (s) | End | Goal | Ground truth | Path (m) | Arc geo -> policy | s_F / c_F or sim. | "
        "s_R | Offered (on target) | Cheapest target offer: geo -> policy (sim.) | Target withheld "
        "|\n"
        "|---:|---|---|---|---:|---|---|---:|---|---|---|\n";
  for (const TraceDecision& td : t.decisions) {
    if (td.t_s > b.horizon_s) break;
    const mission::GoalDecision& d = td.decision;
    std::string goal = std::string(mission::to_string(d.kind));
    std::string terms = "--";
    if (d.kind == mission::GoalKind::kFrontier) {
      goal += " " + std::to_string(d.frontier_id);
      terms = fixed(d.frontier_similarity, 2) + " / " + fixed(d.frontier_confidence, 2);
    } else if (d.kind == mission::GoalKind::kObject) {
      goal += " " + std::to_string(d.instance_id);
      terms = fixed(d.instance_similarity_normalized, 2);
    }
    int on_target = 0;
    const mission::ObjectCandidate* best = nullptr;
    for (size_t k = 0; k < td.candidate_matches.size(); ++k) {
      if (!td.candidate_matches[k].target) continue;
      ++on_target;
      if (k < d.candidates.size() && (best == nullptr || d.candidates[k].cost < best->cost)) {
        best = &d.candidates[k];
      }
    }
    os << "| " << fixed(td.t_s, 1) << " | " << mission::to_string(d.end) << " | " << goal
       << (d.first_choice || d.kind == mission::GoalKind::kNone ? "" : " (fallback)") << " | "
       << (d.kind == mission::GoalKind::kObject ? gt_name(td.goal_match) : "") << " | "
       << fixed(d.path_length_m, 1) << " | " << fixed(d.geometric_cost_s, 1) << " -> "
       << fixed(d.cost, 1) << " | " << terms << " | "
       << (d.has_zone ? fixed(d.zone_similarity, 2) : "--") << " | " << d.candidates.size() << " ("
       << on_target << ") | "
       << (best ? fixed(best->geometric_cost_s, 1) + " -> " + fixed(best->cost, 1) + " (" +
                      fixed(best->similarity_normalized, 2) + ")"
                : "")
       << " | ";
    std::string reasons;
    for (size_t k = 0; k < td.withheld_matches.size() && k < d.withheld.size(); ++k) {
      if (!td.withheld_matches[k].target) continue;
      if (!reasons.empty()) reasons += ", ";
      reasons += std::to_string(d.withheld[k].instance_id) + ": " +
                 std::string(mission::withheld_name(d.withheld[k].withheld)) + " (" +
                 fixed(d.withheld[k].similarity_normalized, 2) + ")";
    }
    os << reasons << " |\n";
  }
  os << "\n";
  return os.str();
}

std::string breakdown_table(std::span<const GoalTrace> traces, double threshold_m) {
  std::ostringstream os;
  const std::string k = threshold_key(threshold_m);
  os << "| Map | Query | Method | Trial | T_1st cens. " << k
     << " m (s) | Visible | In memory | Offered | Goal | Frontier (s) | Target obj. (s) | Other "
        "obj. "
        "(s) | No obj. (s) | Idle (s) | Non-target obj. goals | Target offered, not chosen | "
        "Target withheld (cycles, main reason) |\n"
        "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n";
  struct Acc {
    int n = 0;
    double t = 0, fr = 0, tg = 0, ot = 0, no = 0, id = 0, goals = 0, offered = 0;
  };
  std::vector<std::string> order;
  std::map<std::string, Acc> acc;
  for (const GoalTrace& t : traces) {
    const T1stBreakdown b = breakdown(t, threshold_m);
    if (b.within_at_start || t.targets.empty()) continue;
    os << "| " << scene_label(t.scene) << " | " << t.query << " | " << t.planner << " | " << t.trial
       << " | " << fixed(b.horizon_s, 1) << (b.t_first_s ? "" : " (never)") << " | "
       << opt_s(b.first_visible_s) << " | " << opt_s(b.first_in_memory_s) << " | "
       << opt_s(b.first_candidate_s) << " | " << opt_s(b.first_goal_s) << " | "
       << fixed(b.frontier_s, 1) << " | " << fixed(b.object_target_s, 1) << " | "
       << fixed(b.object_other_s, 1) << " | " << fixed(b.object_none_s, 1) << " | "
       << fixed(b.idle_s, 1) << " | " << b.object_goals_other << " | "
       << b.target_offered_not_chosen << " | ";
    int withheld_cycles = 0;
    for (const auto& [reason, count] : b.target_withheld) withheld_cycles += count;
    os << withheld_cycles;
    if (withheld_cycles > 0) os << " (" << b.main_withheld_reason() << ")";
    os << " |\n";
    if (!acc.count(t.planner)) order.push_back(t.planner);
    Acc& a = acc[t.planner];
    ++a.n;
    a.t += b.horizon_s;
    a.fr += b.frontier_s;
    a.tg += b.object_target_s;
    a.ot += b.object_other_s;
    a.no += b.object_none_s;
    a.id += b.idle_s;
    a.goals += b.object_goals_other;
    a.offered += b.target_offered_not_chosen;
  }
  for (const std::string& p : order) {
    const Acc& a = acc[p];
    const double n = a.n;
    os << "| **mean** | | " << p << " | " << a.n << " | " << fixed(a.t / n, 1) << " | | | | | "
       << fixed(a.fr / n, 1) << " | " << fixed(a.tg / n, 1) << " | " << fixed(a.ot / n, 1) << " | "
       << fixed(a.no / n, 1) << " | " << fixed(a.id / n, 1) << " | " << fixed(a.goals / n, 1)
       << " | " << fixed(a.offered / n, 1) << " | |\n";
  }
  return os.str();
}

}  // namespace sage::sim::eval
