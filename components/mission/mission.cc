#include "components/mission/mission.h"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

namespace sage::mission {

using common::Error;
using common::Result;
using common::Status;

std::string_view to_string(Planner p) {
  switch (p) {
    case Planner::kSage:
      return "sage";
    case Planner::kFalcon:
      return "falcon";
    case Planner::kSemantics:
      return "semantics";
    case Planner::kSagePaper:
      return "sage-paper";
    case Planner::kFtu:
      return "ftu";
  }
  return "?";
}

Result<Planner> parse_planner(std::string_view name) {
  for (Planner p : {Planner::kSage, Planner::kFalcon, Planner::kSemantics, Planner::kSagePaper,
                    Planner::kFtu}) {
    if (name == to_string(p)) return p;
  }
  return Error("unknown planner '" + std::string(name) +
               "' (expected sage, falcon, semantics, sage-paper or ftu)");
}

bool is_semantic(Planner p) { return p != Planner::kFalcon && p != Planner::kFtu; }

bool needs_query(Planner p) { return p != Planner::kFalcon; }

bool is_semantic_planner(std::string_view name) {
  auto p = parse_planner(name);
  return p.ok() && is_semantic(*p);
}

double TaskBox::volume_m3() const { return empty() ? 0.0 : (max_m - min_m).prod(); }

Result<TaskBox> parse_task_box(std::string_view text) {
  std::vector<double> v;
  std::string s(text);
  size_t pos = 0;
  while (pos <= s.size()) {
    const size_t comma = s.find(',', pos);
    const std::string item =
        s.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
    char* end = nullptr;
    const double x = std::strtod(item.c_str(), &end);
    if (item.empty() || end != item.c_str() + item.size() || !std::isfinite(x)) {
      return Error("task box '" + s + "': '" + item +
                   "' is not a finite number (expected xmin,ymin,zmin,xmax,ymax,zmax in m)");
    }
    v.push_back(x);
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  if (v.size() != 6) {
    return Error("task box '" + s + "': " + std::to_string(v.size()) +
                 " numbers, expected 6 (xmin,ymin,zmin,xmax,ymax,zmax in m)");
  }
  TaskBox b;
  b.min_m = Eigen::Vector3d(v[0], v[1], v[2]);
  b.max_m = Eigen::Vector3d(v[3], v[4], v[5]);
  for (int a = 0; a < 3; ++a) {
    if (!(b.min_m[a] < b.max_m[a])) {
      return Error("task box '" + s + "': min must be < max on every axis (axis " +
                   std::string(1, "xyz"[a]) + ")");
    }
  }
  return b;
}

Status validate_query(std::string_view q) {
  if (q.empty()) return Error("the query is empty (e.g. --query chair)");
  if (q.size() > 256) return Error("the query is longer than 256 bytes");
  for (unsigned char c : q) {
    if (c < 0x20 || c == 0x7f) return Error("the query contains a control character");
  }
  return Status();
}

namespace {
bool is_valid(const TaskBox& b) { return b.min_m.allFinite() && b.max_m.allFinite() && !b.empty(); }
}  // namespace

std::string_view to_string(Command c) {
  switch (c) {
    case Command::kStart:
      return "start";
    case Command::kStop:
      return "stop";
    case Command::kSetQuery:
      return "set-query";
    case Command::kAddQuery:
      return "add-query";
    case Command::kRemoveQuery:
      return "remove-query";
    case Command::kSave:
      return "save";
  }
  return "?";
}

namespace {
constexpr double kMaxWeight = 100.0;
bool valid_weight(double w) { return std::isfinite(w) && w > 0.0 && w <= kMaxWeight; }

// Shortest text that reads back as the same double.
std::string weight_text(double w) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), w);
  return std::string(buf, r.ptr);
}
}  // namespace

Result<Query> parse_query(std::string_view spec) {
  Query q{std::string(spec), 1.0};
  if (const size_t colon = spec.rfind(':'); colon != std::string_view::npos) {
    const std::string tail(spec.substr(colon + 1));
    char* end = nullptr;
    const double w = std::strtod(tail.c_str(), &end);
    if (!tail.empty() && end == tail.c_str() + tail.size()) {
      if (!valid_weight(w)) {
        return Error("query '" + std::string(spec) + "': the weight after ':' must be in (0, " +
                     weight_text(kMaxWeight) + "]");
      }
      q.text = std::string(spec.substr(0, colon));
      q.weight = w;
    }
  }
  if (auto s = validate_query(q.text); !s.ok()) {
    return Error("query '" + std::string(spec) + "': " + s.error().message);
  }
  return q;
}

std::string to_string(const Query& q) {
  return q.weight == 1.0 ? q.text : q.text + ":" + weight_text(q.weight);
}

std::string query_label(const std::vector<Query>& queries) {
  std::string out;
  for (const Query& q : queries) out += (out.empty() ? "" : ", ") + to_string(q);
  return out;
}

namespace {
Status validate_queries(const std::vector<Query>& qs) {
  if (qs.size() > kMaxQueries) {
    return Error("at most " + std::to_string(kMaxQueries) + " queries (got " +
                 std::to_string(qs.size()) + ")");
  }
  for (size_t k = 0; k < qs.size(); ++k) {
    if (auto s = validate_query(qs[k].text); !s.ok()) return s;
    if (!valid_weight(qs[k].weight)) {
      return Error("query '" + qs[k].text + "': the weight must be in (0, " +
                   weight_text(kMaxWeight) + "]");
    }
    for (size_t j = 0; j < k; ++j) {
      if (qs[j].text == qs[k].text) return Error("query '" + qs[k].text + "' is given twice");
    }
  }
  return Status();
}
}  // namespace

Status validate(const MissionRequest& r) {
  if (r.command != Command::kStop && r.command != Command::kSave) {
    if (auto s = validate_queries(r.queries); !s.ok()) return s;
  }
  switch (r.command) {
    case Command::kStart:
      if (r.box && !is_valid(*r.box)) {
        return Error("the task box must be finite with min < max on every axis");
      }
      if (!std::isfinite(r.time_budget_s) || r.time_budget_s < 0.0 || r.time_budget_s > 86400.0) {
        return Error("the time budget must be between 0 (none) and 86400 s");
      }
      if (r.mode == Mode::kSearch && !is_semantic(r.planner)) {
        return Error(
            "search mode needs a planner that scores instances by CLIP similarity "
            "(sage, sage-paper, semantics), not '" +
            std::string(to_string(r.planner)) + "'");
      }
      if (r.search_count < 1 || r.search_count > 100) {
        return Error("the search count must be between 1 and 100");
      }
      if (r.keep_out.size() > kMaxKeepOutBoxes) {
        return Error("at most " + std::to_string(kMaxKeepOutBoxes) + " keep-out boxes (got " +
                     std::to_string(r.keep_out.size()) + ")");
      }
      for (size_t k = 0; k < r.keep_out.size(); ++k) {
        const TaskBox& b = r.keep_out[k];
        if (!is_valid(b)) {
          return Error("keep-out box " + std::to_string(k + 1) +
                       " must be finite with min < max on every axis");
        }
      }
      // The one place the rule is written: every planner but falcon steers by the query;
      // falcon ignores one (and flies without).
      if (needs_query(r.planner) && r.queries.empty()) {
        return Error("planner '" + std::string(to_string(r.planner)) +
                     "' needs a query: the query is empty (e.g. --query chair)");
      }
      return Status();
    case Command::kSetQuery:
    case Command::kAddQuery:
    case Command::kRemoveQuery:
      if (r.queries.empty()) {
        return Error(std::string(to_string(r.command)) + " needs a query (e.g. chair)");
      }
      return Status();
    case Command::kStop:
      return Status();
    case Command::kSave:
      if (r.path.empty()) return Error("save needs a directory (e.g. sage-mission save /data/m1)");
      if (r.path.size() > 4096) return Error("the save directory is longer than 4096 bytes");
      return Status();
  }
  return Error("unknown command");
}

std::string_view to_string(Mode m) { return m == Mode::kSearch ? "search" : "map"; }

common::Result<Mode> parse_mode(std::string_view name) {
  if (name == "map") return Mode::kMap;
  if (name == "search") return Mode::kSearch;
  return Error("unknown mission mode '" + std::string(name) + "' (map | search)");
}

std::string state_name(uint8_t state) {
  static const char* const kNames[] = {"IDLE",      "INIT",     "WAIT_TRIGGER", "PLAN_TRAJ",
                                       "EXEC_TRAJ", "FINISHED", "STOPPED",      "FAILED"};
  if (state < 8) return kNames[state];
  return "unknown(" + std::to_string(state) + ")";
}

bool is_terminal_state(uint8_t state) { return state == 5 || state == 6 || state == 7; }

}  // namespace sage::mission
