// sage-mission (also `./sage mission ...`): start, stop, re-query and watch a mission over
// DDS. Commands go to rt/sage/mission/command; status comes from rt/sage/mission/status.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sage_msgs/printers.h"

#include "components/codec/image_codec.h"
#include "components/common/args.h"
#include "components/common/clock.h"
#include "components/common/stop_signal.h"
#include "components/mapping/octomap_io.h"
#include "components/mission/found_report.h"
#include "components/mission/mission.h"
#include "components/mission/mission_flags.h"
#include "components/semantics/requery.h"
#include "components/transport/convert.h"
#include "components/transport/endpoint.h"
#include "components/transport/node_main.h"
#include "components/transport/participant.h"
#include "components/transport/sequence.h"
#include "components/transport/topics.h"

namespace {

using namespace sage;  // NOLINT: a short main
namespace t = transport::topics;

static_assert(sage_msgs_msg_dds__MissionCommand_Constants_START ==
              static_cast<uint8_t>(mission::Command::kStart));
static_assert(sage_msgs_msg_dds__MissionCommand_Constants_STOP ==
              static_cast<uint8_t>(mission::Command::kStop));
static_assert(sage_msgs_msg_dds__MissionCommand_Constants_SET_QUERY ==
              static_cast<uint8_t>(mission::Command::kSetQuery));
static_assert(sage_msgs_msg_dds__MissionCommand_Constants_ADD_QUERY ==
              static_cast<uint8_t>(mission::Command::kAddQuery));
static_assert(sage_msgs_msg_dds__MissionCommand_Constants_REMOVE_QUERY ==
              static_cast<uint8_t>(mission::Command::kRemoveQuery));
static_assert(sage_msgs_msg_dds__MissionCommand_Constants_SAVE ==
              static_cast<uint8_t>(mission::Command::kSave));
static_assert(sage_msgs_msg_dds__MissionStatus_Constants_FINISHED == 5 &&
              sage_msgs_msg_dds__MissionStatus_Constants_STOPPED == 6 &&
              sage_msgs_msg_dds__MissionStatus_Constants_FAILED == 7);

constexpr const char* kHelp =
    R"(usage: sage-mission start [--query TEXT[:WEIGHT] ...]
                          [--planner sage|sage-paper|falcon|semantics|ftu]
                          [--box xmin,ymin,zmin,xmax,ymax,zmax] [--keep-out BOX ...]
                          [--budget-s S] [--mode map|search] [--count N]
                          [--id NAME] [--wait]
       sage-mission stop [--id NAME]
       sage-mission save DIR
       sage-mission query TEXT[:WEIGHT] ...
       sage-mission add TEXT[:WEIGHT] ...
       sage-mission remove TEXT ...
       sage-mission status [--follow] [--json]
       sage-mission objects [--json] [--min-similarity F] [--report DIR]
       sage-mission objects --map DIR --query TEXT ... [--top N] [--json]
       sage-mission found [--follow] [--json]
start   send START to the explorer: the queries (--query, repeatable, at most 8; needed
        by every planner but falcon; "fire extinguisher:2" gives that query weight 2, the
        default is 1: the SAGE costs read the weighted max over the queries of each one's
        similarity normalised by its own running max, docs/missions.md), the planner (default sage; sage-paper = the paper's method without the rules
        docs/sage.md adds; ftu = the FTU-style baseline, docs/ftu.md) and the task
        box in metres, world ENU (default: the explorer's configured box). --keep-out
        xmin,ymin,zmin,xmax,ymax,zmax (repeatable, at most 16) adds a keep-out zone: never
        planned or flown into (the explorer's map holds it as an obstacle, the VOXL
        bridge's geofence refuses trajectories through it; docs/missions.md). --budget-s S
        is the mission's time budget: the explorer flies back to where the mission started
        when the time left only covers the way home (the path over known free space), and
        hovers there (FINISHED). --mode search --count N ends the mission (FINISHED) as
        soon as every query has N matching instances reached within 1.5 m (sage, sage-paper,
        semantics; default map: cover everything). --id names
        the mission (default mission-<unix time>). --wait then follows the status until
        the mission ends (exit 0 when FINISHED, 1 when STOPPED or FAILED).
stop    send STOP (the vehicle holds position); --id only stops that mission.
save    SAVE: the explorer writes the running mission into DIR on its own machine
        (mission.json, map.bin, memory.bin, map.bt); `sage-explorer --resume DIR`
        continues it (docs/missions.md "Save and resume").
query   replace every query of the running mission (SET_QUERY; the running maxes restart).
add     add queries to the running mission, or change the weight of one it has
        (ADD_QUERY; the other queries keep their running max).
remove  remove queries from the running mission by text (REMOVE_QUERY; the last one
        cannot go: use query).
status  print the latest MissionStatus (state, explored volume, frontiers, replans, each
        query with its weight, running max and instances above its gate, the time budget
        and the search progress);
        --follow prints every change until the mission ends; --json prints JSON lines.
objects print the explorer's object instances (rt/sage/semantics/objects): id, centroid,
        box, voxels, similarity to the query (raw and normalised by the running max),
        first/last seen, reached within 1 m / 1.5 m; --min-similarity keeps instances
        whose normalised similarity is >= F (e.g. 0.5, the paper's gate). --report DIR
        writes the mission's found objects instead: DIR/report.md (per query: each
        instance found, when it was sighted and reached within 1.5 m / 1 m, where, its
        similarity and its picture), DIR/found.json (every event) and DIR/crops/*.jpg.
        --map DIR asks a SAVED map instead, without flying (docs/missions.md "Asking a
        saved map"): the object instances of DIR/memory.bin (`sage-mission save`, the
        explorer's --save-dir) ranked for each --query by <instance embedding, query>;
        the text embedding comes from a running sage-clip-server of the model the map
        was built with (the same domain; `./sage clip server --help`). A query the mission
        flew with is normalised by its running max (the mission's own numbers), a new
        one by the best stored instance (so compare raw values across queries). --top N
        (default 10, 0 = all) instances per query; --min-similarity F filters on the
        normalised value. Exit 1: no such map, a bad file, no CLIP server, another model.
found   print the found-object events (rt/sage/semantics/found): the first sighting of an
        instance matching a query, its reach within 1.5 m and 1 m, with the query,
        position, similarity and the size of its JPEG crop; the events so far, then
        --follow prints each as it happens until the mission ends (Ctrl-C to stop).
Options for every verb: --timeout-s S (default 5): how long to wait for the explorer
(a command waits for a listening explorer; status for a status message); exit 1 if none.
Exit codes: 0 done, 1 no explorer / no status / mission STOPPED or FAILED, 2 bad
arguments, 130 interrupted while waiting (Ctrl-C; the mission goes on).
DDS: --domain N --tag T --dds-config URI, or SAGE_DDS_DOMAIN/SAGE_DDS_TAG/SAGE_DDS_CONFIG.
)";

// Ctrl-C while waiting (the mission itself goes on; `sage-mission stop` stops it).
constexpr int kExitInterrupted = 130;

struct Options {
  mission::MissionRequest request;
  bool wait = false, follow = false, json = false;
  double timeout_s = 5.0;
  double min_similarity = -1.0;
  std::string report_dir;
  std::string map_dir;  // objects --map: a saved mission
  int top = 10;
};

mission::FoundRecord found_record(const sage_msgs_msg_dds__FoundObject_& m) {
  static const char* const kKinds[] = {"sighted", "reached 1.5 m", "reached 1 m"};
  mission::FoundRecord r;
  r.mission_id = std::string(transport::view_string(m.mission_id));
  r.kind = m.kind < 3 ? kKinds[m.kind] : "unknown(" + std::to_string(m.kind) + ")";
  r.instance_id = m.instance_id;
  r.query = std::string(transport::view_string(m.query));
  r.elapsed_s = m.elapsed_s;
  r.centroid_m = Eigen::Vector3d(m.centroid.x, m.centroid.y, m.centroid.z);
  r.box_min_m = Eigen::Vector3d(m.box_min.x, m.box_min.y, m.box_min.z);
  r.box_max_m = Eigen::Vector3d(m.box_max.x, m.box_max.y, m.box_max.z);
  r.similarity = m.similarity;
  r.normalized_similarity = m.similarity_normalized;
  const auto data = transport::view(m.crop.data);
  r.crop_jpeg.assign(data.begin(), data.end());
  return r;
}

// The explorer's map (a binary OctoMap) from above with the found instances, as PNG.
common::Result<std::vector<uint8_t>> top_down_png(
    const std::string& data, double resolution_m,
    const std::vector<mission::FoundRecord>& records) {
  auto leaves = mapping::octomap_leaf_boxes(data, resolution_m);
  if (!leaves.ok()) return leaves.error();
  if (leaves->empty()) return common::Error{"the map is empty"};
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e18), hi = -lo;
  for (const auto& b : *leaves) {
    lo = lo.cwiseMin(b.min_m.head<2>());
    hi = hi.cwiseMax(b.max_m.head<2>());
  }
  auto td = mission::make_top_down(lo, hi, resolution_m);
  if (!td.ok()) return td.error();
  for (const auto& b : *leaves) {
    if (!b.occupied) mission::add_box(*td, b.min_m, b.max_m, false);
  }
  for (const auto& b : *leaves) {
    if (b.occupied) mission::add_box(*td, b.min_m, b.max_m, true);
  }
  const auto rows = mission::summarize_found(records);
  std::vector<std::string> queries;
  for (const auto& r : rows) {
    if (std::find(queries.begin(), queries.end(), r.query) == queries.end()) {
      queries.push_back(r.query);
    }
  }
  const uint32_t px = std::clamp<uint32_t>(800 / std::max(td->width, td->height), 1, 8);
  return codec::encode(mission::render_top_down(*td, rows, queries, px), codec::ImageFormat::kPng);
}

std::string found_line(const mission::FoundRecord& r) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(1) << "t " << std::setw(6) << r.elapsed_s << " s  '"
     << r.query << "'  instance " << r.instance_id << "  " << r.kind << "  at ("
     << std::setprecision(2) << r.centroid_m.x() << ", " << r.centroid_m.y() << ", "
     << r.centroid_m.z() << ") m  similarity " << std::setprecision(3) << r.similarity
     << " (normalised " << std::setprecision(2) << r.normalized_similarity << ")  "
     << (r.crop_jpeg.empty() ? std::string("no crop")
                             : "crop " + std::to_string(r.crop_jpeg.size()) + " B");
  return os.str();
}

// The found-object events: those the explorer's writer still holds (transient-local, the
// latest mission's), then with --follow each new one until the mission ends. --report: the
// events of the latest mission written as a report. Exit 1 when none arrives in time.
int found(const transport::Participant& p, const Options& o, bool report) {
  transport::Reader<sage_msgs_msg_dds__FoundObject_> r(p, t::kFound);
  transport::Reader<sage_msgs_msg_dds__MissionStatus_> st(p, t::kMissionStatus);
  std::optional<transport::Reader<octomap_msgs_msg_dds__Octomap_>> map_r;
  if (report) map_r.emplace(p, t::kOctomap);
  std::string map_data;
  double map_resolution = 0.0;
  std::vector<mission::FoundRecord> records;
  std::string mission_id;
  auto take = [&] {
    size_t n = 0;
    r.take(
        [&](const sage_msgs_msg_dds__FoundObject_& m, const dds_sample_info_t&) {
          mission::FoundRecord rec = found_record(m);
          if (rec.mission_id != mission_id) {  // a newer mission: its events only
            mission_id = rec.mission_id;
            records.clear();
          }
          if (!report) {
            if (o.json) {
              nlohmann::ordered_json j;
              j["mission_id"] = rec.mission_id;
              j["kind"] = rec.kind;
              j["query"] = rec.query;
              j["instance_id"] = rec.instance_id;
              j["elapsed_s"] = rec.elapsed_s;
              j["centroid_m"] = {rec.centroid_m.x(), rec.centroid_m.y(), rec.centroid_m.z()};
              j["similarity"] = rec.similarity;
              j["similarity_normalized"] = rec.normalized_similarity;
              j["crop_bytes"] = rec.crop_jpeg.size();
              std::cout << j.dump() << std::endl;
            } else {
              std::cout << found_line(rec) << std::endl;
            }
          }
          records.push_back(std::move(rec));
          ++n;
        },
        64);
    return n;
  };
  const auto start = std::chrono::steady_clock::now();
  const auto timeout = std::chrono::duration<double>(o.timeout_s);
  auto quiet_since = std::chrono::steady_clock::now();
  bool ended = false;
  while (true) {
    if (common::stop_requested()) return report ? kExitInterrupted : 0;
    r.wait(std::chrono::milliseconds(200));
    if (take() > 0) quiet_since = std::chrono::steady_clock::now();
    if (map_r) {
      map_r->take([&](const octomap_msgs_msg_dds__Octomap_& m, const dds_sample_info_t&) {
        const auto d = transport::view(m.data);
        map_data.assign(reinterpret_cast<const char*>(d.data()), d.size());
        map_resolution = m.resolution;
      });
    }
    st.take([&](const sage_msgs_msg_dds__MissionStatus_& m, const dds_sample_info_t&) {
      ended = mission::is_terminal_state(m.state) &&
              (mission_id.empty() || transport::view_string(m.mission_id) == mission_id);
    });
    const auto now = std::chrono::steady_clock::now();
    // The history arrives at once: 1 s without a new event is the end of it.
    const bool drained = !records.empty() && now - quiet_since > std::chrono::seconds(1);
    if (!o.follow || report) {
      if (drained || (records.empty() && now - start > timeout)) break;
    } else if (ended && now - quiet_since > std::chrono::seconds(1)) {
      break;
    }
  }
  if (report) {
    std::vector<uint8_t> png;
    if (!map_data.empty()) {
      if (auto pic = top_down_png(map_data, map_resolution, records); pic.ok()) {
        png = std::move(*pic);
      } else {
        std::cerr << "sage-mission: no top-down picture: " << pic.error().message << "\n";
      }
    } else {
      std::cerr << "sage-mission: no map on " << t::kOctomap.name
                << ": the report has no top-down picture\n";
    }
    if (auto s = mission::write_found_report(o.report_dir, mission_id, records,
                                             png.empty() ? nullptr : &png);
        !s.ok()) {
      std::cerr << "sage-mission: " << s.error().message << "\n";
      return 1;
    }
    std::cerr << "sage-mission: wrote " << o.report_dir << "/report.md (" << records.size()
              << " events of mission '" << mission_id << "')\n";
    return records.empty() ? 1 : 0;
  }
  if (records.empty()) {
    std::cerr << "sage-mission: no found-object events on " << t::kFound.name << " within "
              << o.timeout_s << " s (is a sage or semantics mission running, and has it found "
              << "anything yet?)\n";
    return 1;
  }
  return 0;
}

// Prints the latest ObjectInstances (latched). Exit 1 if none arrives within the timeout.
int objects(const transport::Participant& p, const Options& o) {
  transport::Reader<sage_msgs_msg_dds__ObjectInstances_> r(p, t::kObjects);
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(o.timeout_s));
  bool got = false;
  while (!got && std::chrono::steady_clock::now() < deadline) {
    if (common::stop_requested()) return kExitInterrupted;
    r.wait(std::chrono::milliseconds(200));
    r.take([&](const sage_msgs_msg_dds__ObjectInstances_& m, const dds_sample_info_t&) {
      got = true;
      if (o.json) {
        std::cout << msgs::to_json(m) << std::endl;
        return;
      }
      const auto inst = transport::view(m.instances);
      std::cout << std::fixed << std::setprecision(3) << "query '"
                << transport::view_string(m.query) << "'  running max similarity "
                << m.running_max_similarity << "  instances " << inst.size() << "\n";
      const auto texts = transport::view(m.queries);
      const bool several = texts.size() > 1;
      if (several) {
        std::cout << "several queries: sim / norm are of the best-matching query (weighted); "
                     "per query (raw/normalised):";
        for (const auto* t : texts) std::cout << " '" << t << "'";
        std::cout << "\n";
      }
      std::cout << "   id   centroid (m)            size (m)             voxels  sim    norm   "
                   "first(s) last(s)  1m  1.5m\n";
      for (const auto& i : inst) {
        if (static_cast<double>(i.similarity_normalized) < o.min_similarity) continue;
        std::cout << std::setw(5) << i.id << std::setprecision(2) << "  (" << std::setw(5)
                  << i.centroid.x << "," << std::setw(5) << i.centroid.y << "," << std::setw(5)
                  << i.centroid.z << ")  (" << std::setw(4) << i.box_max.x - i.box_min.x << ","
                  << std::setw(4) << i.box_max.y - i.box_min.y << "," << std::setw(4)
                  << i.box_max.z - i.box_min.z << ")  " << std::setw(6) << i.voxel_count
                  << std::setprecision(3) << "  " << i.similarity << "  " << i.similarity_normalized
                  << std::setprecision(1) << "  " << std::setw(7)
                  << transport::from_msg(i.first_seen).seconds() << " " << std::setw(7)
                  << transport::from_msg(i.last_seen).seconds() << "  "
                  << (i.reached_1m ? "yes" : "no ") << " " << (i.reached_1_5m ? "yes" : "no");
        if (several) {
          const auto raw = transport::view(i.query_similarities);
          const auto nrm = transport::view(i.query_similarities_normalized);
          std::cout << std::setprecision(2);
          for (size_t k = 0; k < raw.size() && k < nrm.size(); ++k) {
            std::cout << (k ? " " : "  ") << raw[k] << "/" << nrm[k];
          }
        }
        std::cout << "\n";
      }
    });
  }
  if (!got) {
    std::cerr << "sage-mission: no ObjectInstances on " << t::kObjects.name << " within "
              << o.timeout_s << " s (is a sage or semantics mission running?)\n";
    return 1;
  }
  return 0;
}

// `objects --map DIR --query TEXT ...`: a saved mission's instances ranked for each query
// (semantics/requery.h), the text embeddings asked of a running CLIP server.
int requery(const Options& o, const transport::DomainOptions& dds) {
  auto memory = semantics::load_saved_memory(o.map_dir);
  if (!memory.ok()) {
    std::cerr << "sage-mission: " << memory.error().message << "\n";
    return 1;
  }
  std::string mission_id;
  if (std::ifstream mj(o.map_dir + "/mission.json"); mj) {
    try {
      mission_id = nlohmann::json::parse(mj).value("mission_id", "");
    } catch (const std::exception&) {
      // The memory is what is ranked; a bad mission.json only loses the name.
    }
  }
  if (memory->instances().empty()) {
    std::cerr << "sage-mission: " << o.map_dir << " holds no object instances (the mission saw "
              << "nothing above its queries' gates)\n";
    return 1;
  }
  // Every distinct text once (weights do not matter here).
  std::vector<std::string> texts;
  for (const auto& q : o.request.queries) {
    if (std::find(texts.begin(), texts.end(), q.text) == texts.end()) texts.push_back(q.text);
  }
  transport::Participant p(dds);
  transport::Writer<sage_msgs_msg_dds__TextQuery_> w(p, t::kTextQuery);
  transport::Reader<sage_msgs_msg_dds__QueryEmbedding_> r(p, t::kQueryEmbedding);
  const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(o.timeout_s * 1e3));
  if (!w.wait_for_readers(1, timeout)) {
    std::cerr << "sage-mission: no CLIP server is listening on " << t::kTextQuery.name << " after "
              << o.timeout_s << " s: start one on this domain that runs the "
              << "map's model '" << memory->model_id() << "' (./sage clip server --help)\n";
    return 1;
  }
  // Ids far from an explorer's (which count from 1), different per run.
  const uint32_t base =
      0x80000000u |
      static_cast<uint32_t>((common::WallClock().now().nanoseconds() / 1000) & 0x3fffff00u);
  std::map<uint32_t, std::string> pending;
  const common::Time stamp = common::WallClock().now();
  for (size_t k = 0; k < texts.size(); ++k) {
    const transport::TextQuery q{base + static_cast<uint32_t>(k), stamp, texts[k]};
    pending[q.query_id] = texts[k];
    if (w.write(transport::borrow_msg(q)) != transport::WriteResult::kOk) {
      std::cerr << "sage-mission: the query '" << texts[k] << "' could not be sent\n";
      return 1;
    }
  }
  std::map<std::string, clip::TextEmbedding> answers;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (answers.size() < texts.size() && std::chrono::steady_clock::now() < deadline) {
    if (common::stop_requested()) return kExitInterrupted;
    r.wait(std::chrono::milliseconds(200));
    r.take([&](const sage_msgs_msg_dds__QueryEmbedding_& m, const dds_sample_info_t&) {
      const auto it = pending.find(m.query_id);
      if (it == pending.end() || transport::view_string(m.text) != it->second) return;
      auto c = transport::from_msg(m);
      if (!c.ok()) {
        std::cerr << "sage-mission: the CLIP server's answer for '" << it->second
                  << "' is refused: " << c.rejection.detail << "\n";
        return;
      }
      answers[it->second] = std::move(c.value->embedding);
    });
  }
  for (const auto& text : texts) {
    if (!answers.count(text)) {
      std::cerr << "sage-mission: no embedding of '" << text << "' from the CLIP server within "
                << o.timeout_s << " s (its log says why; --timeout-s S waits longer)\n";
      return 1;
    }
  }
  const auto& mem = *memory;
  if (!o.json) {
    std::cout << "saved map " << o.map_dir;
    if (!mission_id.empty()) std::cout << " (mission '" << mission_id << "')";
    std::cout << ": " << mem.instances().size() << " object instances, model '" << mem.model_id()
              << "', flown for";
    for (size_t k = 0; k < mem.queries().size(); ++k) {
      std::cout << (k ? ", '" : " '") << mem.queries()[k].text << "'";
    }
    std::cout << "\n";
  }
  for (const auto& text : texts) {
    auto ranked = semantics::rank_instances(mem, answers.at(text));
    if (!ranked.ok()) {
      std::cerr << "sage-mission: '" << text << "': " << ranked.error().message << "\n";
      return 1;
    }
    std::vector<const semantics::RankedInstance*> shown;
    for (const auto& ri : ranked->ranked) {
      if (o.top > 0 && shown.size() >= static_cast<size_t>(o.top)) break;
      if (static_cast<double>(ri.normalized_similarity) < o.min_similarity) continue;
      shown.push_back(&ri);
    }
    if (o.json) {
      nlohmann::ordered_json j;
      j["map"] = o.map_dir;
      j["mission_id"] = mission_id;
      j["model_id"] = mem.model_id();
      j["query"] = text;
      j["normalization"] = ranked->normalization == semantics::Normalization::kMissionRunningMax
                               ? "mission_running_max"
                           : ranked->normalization == semantics::Normalization::kBestInstance
                               ? "best_instance"
                               : "none";
      j["reference"] = ranked->reference;
      j["instances_total"] = ranked->ranked.size();
      j["instances"] = nlohmann::ordered_json::array();
      for (size_t k = 0; k < shown.size(); ++k) {
        const auto& i = *shown[k]->instance;
        nlohmann::ordered_json e;
        e["rank"] = k + 1;
        e["id"] = i.id;
        e["centroid_m"] = {i.centroid_m.x(), i.centroid_m.y(), i.centroid_m.z()};
        e["box_min_m"] = {i.box_m.min.x(), i.box_m.min.y(), i.box_m.min.z()};
        e["box_max_m"] = {i.box_m.max.x(), i.box_m.max.y(), i.box_m.max.z()};
        e["voxels"] = i.voxel_count();
        e["similarity"] = shown[k]->similarity;
        e["similarity_normalized"] = shown[k]->normalized_similarity;
        e["first_seen_s"] = i.first_seen.seconds();
        e["last_seen_s"] = i.last_seen.seconds();
        e["observations"] = i.observations;
        j["instances"].push_back(std::move(e));
      }
      std::cout << j.dump() << std::endl;
      continue;
    }
    std::cout << std::fixed << std::setprecision(3) << "\nquery '" << text << "': normalised by "
              << semantics::to_string(ranked->normalization);
    if (ranked->normalization != semantics::Normalization::kNone) {
      std::cout << " (" << ranked->reference << ")";
    }
    std::cout << "; the " << shown.size() << " best of " << ranked->ranked.size() << "\n"
              << " rank    id  centroid (m)            size (m)             voxels  sim    "
                 "norm    first(s) last(s)\n";
    for (size_t k = 0; k < shown.size(); ++k) {
      const auto& i = *shown[k]->instance;
      const Eigen::Vector3d size = i.box_m.max - i.box_m.min;
      std::cout << std::setw(5) << k + 1 << std::setw(6) << i.id << std::setprecision(2) << "  ("
                << std::setw(5) << i.centroid_m.x() << "," << std::setw(5) << i.centroid_m.y()
                << "," << std::setw(5) << i.centroid_m.z() << ")  (" << std::setw(4) << size.x()
                << "," << std::setw(4) << size.y() << "," << std::setw(4) << size.z() << ")  "
                << std::setw(6) << i.voxel_count() << std::setprecision(3) << "  " << std::setw(6)
                << shown[k]->similarity << " " << std::setw(6) << shown[k]->normalized_similarity
                << std::setprecision(1) << "  " << std::setw(7) << i.first_seen.seconds() << " "
                << std::setw(7) << i.last_seen.seconds() << "\n";
    }
  }
  return 0;
}

std::string status_line(const sage_msgs_msg_dds__MissionStatus_& m) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(1) << "mission '" << transport::view_string(m.mission_id)
     << "' " << mission::state_name(m.state) << "  planner " << transport::view_string(m.planner)
     << "  query '" << transport::view_string(m.query) << "'  t " << m.elapsed_s << " s  explored "
     << m.explored_m3 << " m^3  frontiers " << m.frontier_count << "  replans " << m.replan_count
     << "  last replan " << m.last_replan_ms << " ms";
  const auto queries = transport::view(m.queries);
  if (!queries.empty()) {
    os << "  queries [";
    for (size_t k = 0; k < queries.size(); ++k) {
      const auto& q = queries[k];
      os << (k ? ", " : "") << transport::view_string(q.text) << " w " << std::setprecision(2)
         << q.weight;
      if (q.embedded) {
        os << std::setprecision(3) << " max " << q.running_max_similarity << " gate "
           << q.instances_above_gate;
      } else {
        os << " (embedding awaited)";
      }
      if (m.mode == sage_msgs_msg_dds__MissionCommand_Constants_MODE_SEARCH) {
        os << " found " << q.search_found << "/" << m.search_count;
      }
    }
    os << "]" << std::setprecision(1);
  }
  if (m.time_budget_s > 0.0) {
    os << "  budget " << m.time_budget_s << " s";
    if (m.home_time_s >= 0.0) os << " (home " << m.home_time_s << " s)";
    if (m.returning) os << " returning";
  }
  if (m.patches_fused + m.patches_rejected > 0) {
    os << "  patches fused " << m.patches_fused << " / rejected " << m.patches_rejected;
    std::string sep = " (";
    for (const auto& r : transport::view(m.patch_rejections)) {
      os << sep << transport::view_string(r.reason) << ": " << r.count;
      sep = ", ";
    }
    if (sep == ", ") os << ")";
  }
  const auto msg = transport::view_string(m.message);
  if (!msg.empty()) os << "  (" << msg << ")";
  return os.str();
}

int send(const transport::Participant& p, const Options& o) {
  transport::Writer<sage_msgs_msg_dds__MissionCommand_> w(p, t::kMissionCommand);
  if (!w.wait_for_readers(1, std::chrono::milliseconds(static_cast<int64_t>(o.timeout_s * 1e3)))) {
    std::cerr << "sage-mission: no explorer is listening on " << t::kMissionCommand.name
              << " after " << o.timeout_s << " s (is sage-explorer running on this domain?)\n";
    return 1;
  }
  const auto& r = o.request;
  const transport::MissionCommandMsg msg(r, common::WallClock().now());
  const auto& c = msg.get();
  if (w.write(c) != transport::WriteResult::kOk) {
    std::cerr << "sage-mission: the command could not be sent (writer timed out)\n";
    return 1;
  }
  std::cerr << "sage-mission: sent " << msgs::to_text(c) << "\n";
  // Reliable volatile: keep the writer alive until the reader acknowledged the sample.
  dds_wait_for_acks(w.raw().get(), DDS_SECS(2));
  return 0;
}

// Prints status until a terminal state (follow) or the first sample. Exit code: 0 for
// FINISHED (or any state without --follow), 1 for STOPPED / FAILED / no status.
int watch(const transport::Participant& p, const Options& o, bool follow,
          const std::string& mission_id) {
  transport::Reader<sage_msgs_msg_dds__MissionStatus_> r(p, t::kMissionStatus);
  auto last = std::chrono::steady_clock::now();
  std::string previous;
  while (true) {
    int rc = -1;
    r.take([&](const sage_msgs_msg_dds__MissionStatus_& m, const dds_sample_info_t&) {
      if (rc >= 0) return;
      if (!mission_id.empty() && transport::view_string(m.mission_id) != mission_id) return;
      last = std::chrono::steady_clock::now();
      std::string line = o.json ? msgs::to_json(m) : status_line(m);
      if (line != previous) std::cout << line << std::endl;
      previous = std::move(line);
      if (!follow)
        rc = 0;
      else if (mission::is_terminal_state(m.state))
        rc = m.state == sage_msgs_msg_dds__MissionStatus_Constants_FINISHED ? 0 : 1;
    });
    if (rc >= 0) return rc;
    if (common::stop_requested()) return kExitInterrupted;
    // A running explorer publishes status at >= 2 Hz: silence means it is gone.
    if (std::chrono::steady_clock::now() - last > std::chrono::duration<double>(o.timeout_s)) {
      std::cerr << "sage-mission: no MissionStatus on " << t::kMissionStatus.name << " for "
                << o.timeout_s << " s\n";
      return 1;
    }
    r.wait(std::chrono::milliseconds(200));
  }
}

// One flag of any verb; the verb and its words are the positional arguments.
bool parse_flag(common::ArgCursor& a, Options& o, std::vector<std::string>& positional) {
  auto& r = o.request;
  if (a.is("--query")) {
    auto q = mission::parse_query(a.value());
    if (!q.ok()) throw std::invalid_argument("--query: " + q.error().message);
    r.queries.push_back(*q);
  } else if (a.is("--planner")) {
    auto pl = mission::parse_planner(a.value());
    if (!pl.ok()) throw std::invalid_argument(pl.error().message);
    r.planner = *pl;
  } else if (a.is("--box")) {
    auto b = mission::parse_task_box(a.value());
    if (!b.ok()) throw std::invalid_argument(b.error().message);
    r.box = *b;
  } else if (mission::parse_mission_option(a, r)) {
  } else if (a.is("--id")) {
    r.mission_id = a.value();
  } else if (a.is("--wait")) {
    o.wait = true;
  } else if (a.is("--follow")) {
    o.follow = true;
  } else if (a.is("--json")) {
    o.json = true;
  } else if (a.is("--timeout-s")) {
    o.timeout_s = std::stod(a.value());
  } else if (a.is("--min-similarity")) {
    o.min_similarity = std::stod(a.value());
  } else if (a.is("--report")) {
    o.report_dir = a.value();
  } else if (a.is("--map")) {
    o.map_dir = a.value();
  } else if (a.is("--top")) {
    o.top = std::stoi(a.value());
    if (o.top < 0) throw std::invalid_argument("--top takes N >= 0 (0 = every instance)");
  } else if (!a.current().empty() && a.current()[0] != '-') {
    positional.push_back(a.current());
  } else {
    return false;
  }
  return true;
}

int run(std::vector<std::string> positional, Options& o, const transport::DomainOptions& dds) {
  if (positional.empty() || positional[0] == "help") {
    std::cout << kHelp;
    return positional.empty() ? transport::kExitUsage : transport::kExitOk;
  }
  const std::string verb = positional[0];
  positional.erase(positional.begin());
  auto& r = o.request;
  if (verb == "start") {
    r.command = mission::Command::kStart;
    if (r.mission_id.empty()) {
      r.mission_id =
          "mission-" + std::to_string(common::WallClock().now().nanoseconds() / 1000000000);
    }
  } else if (verb == "stop") {
    r.command = mission::Command::kStop;
  } else if (verb == "save") {
    r.command = mission::Command::kSave;
    if (positional.size() != 1) throw std::invalid_argument("save takes one DIR");
    r.path = positional[0];
    positional.clear();
  } else if (verb == "query" || verb == "add" || verb == "remove") {
    r.command = verb == "query" ? mission::Command::kSetQuery
                : verb == "add" ? mission::Command::kAddQuery
                                : mission::Command::kRemoveQuery;
    if (positional.empty()) {
      throw std::invalid_argument(
          verb + " takes one or more queries (quote each: \"fire extinguisher:2\")");
    }
    for (const std::string& spec : positional) {
      auto q = mission::parse_query(spec);
      if (!q.ok()) throw std::invalid_argument(q.error().message);
      if (verb == "remove") q->weight = 1.0;
      r.queries.push_back(*q);
    }
    positional.clear();
  } else if (verb == "status") {
    transport::Participant p(dds);
    return watch(p, o, o.follow, "");
  } else if (verb == "objects") {
    if (!o.map_dir.empty()) {
      if (!o.report_dir.empty())
        throw std::invalid_argument("--map and --report: one or the other");
      if (r.queries.empty()) {
        throw std::invalid_argument("objects --map DIR needs at least one --query TEXT");
      }
      return requery(o, dds);
    }
    if (!r.queries.empty()) {
      throw std::invalid_argument(
          "objects --query needs --map DIR (a saved map; the running mission's instances are "
          "scored for its own queries)");
    }
    transport::Participant p(dds);
    if (!o.report_dir.empty()) return found(p, o, true);
    return objects(p, o);
  } else if (verb == "found") {
    transport::Participant p(dds);
    return found(p, o, false);
  } else {
    throw std::invalid_argument("unknown verb '" + verb + "' (see --help)");
  }
  if (!positional.empty())
    throw std::invalid_argument("unexpected argument '" + positional[0] + "'");
  if (auto s = mission::validate(r); !s.ok()) throw std::invalid_argument(s.error().message);
  transport::Participant p(dds);
  const int rc = send(p, o);
  if (rc != 0 || !o.wait) return rc;
  return watch(p, o, true, r.mission_id);
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  std::vector<std::string> positional;
  return transport::node_main(
      argc, argv, {"sage-mission", kHelp, transport::kExitUsage, transport::kExitFailure},
      [&](common::ArgCursor& a) { return parse_flag(a, o, positional); },
      [&](const transport::DomainOptions& dds) { return run(positional, o, dds); });
}
