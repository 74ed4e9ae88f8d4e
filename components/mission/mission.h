// Mission requests as the operator types them (`./sage mission start --query chair ...`),
// validated before anything goes on the wire, and mission states as people read them.
// Core: no DDS. The CLI (mission_main.cc) turns a MissionRequest into a MissionCommand_.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "components/common/result.h"

namespace sage::mission {

// = IDL constants. SET_QUERY replaces every query of the running mission; ADD_QUERY adds
// queries (or changes the weight of one it has); REMOVE_QUERY removes them by text.
enum class Command : uint8_t {
  kStart = 0,
  kStop = 1,
  kSetQuery = 2,
  kAddQuery = 3,
  kRemoveQuery = 4,
  kSave = 5  // save the running mission into `path` on the explorer's machine
};
std::string_view to_string(Command c);  // "start" | "stop" | "set-query" | ...

// map: cover the whole task box (the default); search: stop as soon as search_count
// instances that match the query were reached (docs/missions.md), or the map is complete.
enum class Mode : uint8_t { kMap = 0, kSearch = 1 };  // = IDL MODE_MAP / MODE_SEARCH
std::string_view to_string(Mode m);                   // "map" | "search"
common::Result<Mode> parse_mode(std::string_view name);

// sage: SAGE with the project's defaults; sage-paper: SAGE exactly as the paper describes it
// (the parts the paper leaves open at their first-implementation values, docs/sage.md), kept
// so that every change is measured against it; falcon: geometric only; semantics: the
// paper's similarity-only ablation; ftu: the FTU-style object-centric baseline (closed-set
// detections, docs/ftu.md).
enum class Planner { kSage, kFalcon, kSemantics, kSagePaper, kFtu };
std::string_view to_string(Planner p);
// "sage" | "falcon" | "semantics" | "sage-paper" | "ftu" (case-sensitive, as on the wire).
common::Result<Planner> parse_planner(std::string_view name);
// Whether the planner uses the CLIP pipeline: sage, sage-paper, semantics.
bool is_semantic(Planner p);
// The same for a planner name; false for unknown names.
bool is_semantic_planner(std::string_view name);
// Whether the planner steers by a query (and so needs one): every one but falcon (ftu's
// query is the class of interest of its detector's closed set).
bool needs_query(Planner p);

// Task box in world ENU, metres.
struct TaskBox {
  Eigen::Vector3d min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_m = Eigen::Vector3d::Zero();
  bool empty() const { return !(min_m.array() < max_m.array()).all(); }
  double volume_m3() const;
};
// "xmin,ymin,zmin,xmax,ymax,zmax" in metres; finite, min < max on every axis.
common::Result<TaskBox> parse_task_box(std::string_view text);

// One query of a mission: the text the operator typed and its weight (priority; the SAGE
// costs read the weighted max of the per-query similarities, docs/missions.md).
struct Query {
  std::string text;
  double weight = 1.0;  // > 0, <= 100
  bool operator==(const Query&) const = default;
};
// "chair" (weight 1) or "fire extinguisher:2" (text:weight; the last ':' splits when what
// follows it is a number, so "a:b" is the text "a:b"). Errors: an empty text, a weight that is
// not a finite number in (0, 100].
common::Result<Query> parse_query(std::string_view spec);
// What parse_query reads back: "chair", "fire extinguisher:2".
std::string to_string(const Query& q);
// "chair, fire extinguisher:2" ("" for none).
std::string query_label(const std::vector<Query>& queries);
inline constexpr size_t kMaxQueries = 8;

// The one mission type: what the CLI sends (MissionCommand_, components/transport/convert),
// what the explorer core starts, what the eval flies.
struct MissionRequest {
  Command command = Command::kStart;
  std::string mission_id = "mission";  // START: a name (the CLI generates one); STOP: match
  // START / SET_QUERY: every query of the mission (SET_QUERY replaces them all); ADD_QUERY:
  // the ones to add or reweight; REMOVE_QUERY: the ones to remove (by text; weights unused).
  std::vector<Query> queries;
  Planner planner = Planner::kSage;
  std::optional<TaskBox> box;  // START: unset = the explorer's configured box
  // START: keep-out zones (world ENU AABBs, m; at most kMaxKeepOutBoxes): never planned or
  // flown into (the explorer's map holds them as obstacles; the VOXL bridge's geofence
  // refuses trajectories through them). docs/missions.md.
  std::vector<TaskBox> keep_out;
  // START: the mission's time budget (s, 0 = none): the explorer flies back to where the
  // mission started when the time left only covers the way home, and hovers there.
  double time_budget_s = 0.0;
  Mode mode = Mode::kMap;     // START
  uint32_t search_count = 1;  // START, search: matching instances to reach, 1..100
  std::string path;           // SAVE: a directory on the explorer's machine
};
inline constexpr size_t kMaxKeepOutBoxes = 16;
// START: a finite, non-empty box when one is set, at most kMaxKeepOutBoxes keep-out boxes
// (each finite, non-empty), a time budget in [0, 86400] s, search only with a CLIP
// planner (sage, sage-paper, semantics) and a search count in 1..100, and at least one query
// for every planner that needs_query(); falcon flies without one (queries given to it must
// have the same form; falcon ignores them). Queries, whatever the command: at most kMaxQueries,
// each of validate_query()'s form with a weight in (0, 100], no text twice. SET_QUERY,
// ADD_QUERY, REMOVE_QUERY: at least one query; STOP: nothing. The error says what to fix.
common::Status validate(const MissionRequest& r);
// A query's form alone: non-empty, <= 256 bytes, no control characters.
common::Status validate_query(std::string_view query);

// MissionStatus_.state values (IDL MissionStatus_Constants) as words; "unknown(N)" else.
std::string state_name(uint8_t state);
// FINISHED, STOPPED, FAILED.
bool is_terminal_state(uint8_t state);

}  // namespace sage::mission
