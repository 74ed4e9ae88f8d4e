// sage-explorer: the exploration process (map, frontiers, FALCON / SAGE planners, trajectories).
#include <iostream>
#include <string>
#include <vector>

#include "components/explorer_node/explorer_node.h"
#include "components/mission/mission.h"
#include "components/mission/mission_flags.h"
#include "components/transport/node_main.h"

namespace {
constexpr const char* kHelp = R"(usage: sage-explorer [options]
Explores the task box: integrates depth into the voxel map, plans FALCON coverage paths
(ATSP over zones, SOP over frontier viewpoints) and publishes trajectories, mission status,
markers and the OctoMap. With the planners sage / semantics it also sends the query to
sage-clip-server (rt/sage/clip/query), fuses its patch embeddings (rt/sage/clip/patches)
into the semantic memory, steers by CLIP similarity (docs/sage.md) and publishes the object
instances (rt/sage/semantics/objects). With the planner ftu (the FTU-style baseline,
docs/ftu.md) it fuses sage-detector's closed-set detections (rt/sage/detections) into its
object map and flies FTU's next-best views, stop and go. Missions start by a MissionCommand START
(./sage mission start) or with --start at the first odometry; SET_QUERY / ADD_QUERY /
REMOVE_QUERY change the queries while it flies (./sage mission query / add / remove).
  --config FILE      explorer YAML (ExplorerConfig; unknown keys are errors); default: built-in
                     simulator values (EPEE camera, v 2 m/s, a 3 m/s^2)
  --section S        YAML section holding the config (default: the whole file)
  --print-config     print the configuration with units and exit
  --start            start a mission at the first odometry, with:
    --box X0,Y0,Z0,X1,Y1,Z1   task box, m, world ENU (required with --start)
    --planner P      sage | sage-paper | falcon | semantics | ftu (default falcon); sage,
                     sage-paper and semantics need a running sage-clip-server, ftu a running
                     sage-detector (in lockstep: with --lockstep too)
    --query Q[:W]    a text query with its weight W (default 1; repeatable, at most 8);
                     required by all but falcon (falcon ignores it); for ftu each one of its
                     detector's classes
    --id NAME        mission id (default "mission")
    --keep-out X0,Y0,Z0,X1,Y1,Z1   a keep-out zone, m, world ENU (repeatable; docs/missions.md)
    --budget-s S     the mission's time budget: fly back to the start in time (0 = none)
    --mode M         map (default) | search: end once every query has --count N (1)
                     matching instances reached (sage, sage-paper, semantics)
  --resume DIR       resume the mission saved in DIR (sage-mission save, --save-dir) at the
                     first odometry: its queries, map, semantic memory, mission time and
                     start position (docs/missions.md "Save and resume")
  --save-dir DIR     save the running mission into DIR every --save-every-s S of mission
                     time (default 10; 0 = only at the end) and when it ends
  --lockstep         take part in the simulator's lockstep protocol
  --exit-when-done   exit when the mission has ended (in lockstep: once the sim has gone)
  --map-out FILE.bt  write the occupancy map as an OctoMap .bt when the mission ends
  --setpoint-rate-hz R  also publish sampled setpoints of the current trajectory on
                     rt/sage/planner/setpoint at up to R Hz (default 0 = off; trajectories
                     are always published, but with --map-only)
  --map-only         map and plan, but publish no trajectory or setpoint: for replaying a
                     recorded flight into the explorer (./sage replay, docs/recording.md), safe
                     on a domain where a vehicle listens
  --domain/--tag/--dds-config   DDS settings (else SAGE_DDS_* environment)
)";
}  // namespace

int main(int argc, char** argv) {
  using namespace sage;  // NOLINT: a short main
  explorer::ExplorerNodeOptions o;
  transport::ConfigFlags<explorer::ExplorerConfig> config;
  std::string box;
  bool start = false;
  mission::MissionRequest request;
  request.planner = mission::Planner::kFalcon;  // the explorer's default planner
  return transport::node_main(
      argc, argv, {"sage-explorer", kHelp},
      [&](common::ArgCursor& a) {
        if (a.is("--start")) {
          start = true;
        } else if (a.is("--box")) {
          box = a.value();
        } else if (a.is("--planner")) {
          auto p = mission::parse_planner(a.value());
          if (!p.ok()) throw std::invalid_argument("--planner: " + p.error().message);
          request.planner = *p;
        } else if (a.is("--query")) {
          auto q = mission::parse_query(a.value());
          if (!q.ok()) throw std::invalid_argument("--query: " + q.error().message);
          request.queries.push_back(*q);
        } else if (a.is("--id")) {
          request.mission_id = a.value();
        } else if (mission::parse_mission_option(a, request)) {
        } else if (a.is("--resume")) {
          o.resume_dir = a.value();
        } else if (a.is("--save-dir")) {
          o.save_dir = a.value();
        } else if (a.is("--save-every-s")) {
          o.save_every_s = std::stod(a.value());
          if (!(o.save_every_s >= 0.0)) throw std::invalid_argument("--save-every-s must be >= 0");
        } else if (a.is("--lockstep")) {
          o.lockstep = true;
        } else if (a.is("--exit-when-done")) {
          o.exit_when_done = true;
        } else if (a.is("--map-only")) {
          o.map_only = true;
        } else if (a.is("--map-out")) {
          o.map_out = a.value();
        } else if (a.is("--setpoint-rate-hz")) {
          o.setpoint_rate_hz = std::stod(a.value());
          if (!(o.setpoint_rate_hz >= 0.0 && o.setpoint_rate_hz <= 1000.0)) {
            throw std::invalid_argument("--setpoint-rate-hz must be in [0, 1000]");
          }
        } else {
          return config.parse(a);
        }
        return true;
      },
      [&](const transport::DomainOptions& dds) {
        o.config = config.load(o.config);
        if (config.print(o.config)) return transport::kExitOk;
        if (start && !o.resume_dir.empty()) {
          throw std::invalid_argument("--start and --resume exclude each other");
        }
        if (start) {
          if (box.empty()) throw std::invalid_argument("--start needs --box X0,Y0,Z0,X1,Y1,Z1");
          auto b = mission::parse_task_box(box);
          if (!b.ok()) throw std::invalid_argument("--box: " + b.error().message);
          request.box = *b;
          if (auto s = mission::validate(request); !s.ok()) {
            throw std::invalid_argument(s.error().message);
          }
          o.start = request;
        } else if (!box.empty() || !request.keep_out.empty() || request.time_budget_s != 0.0) {
          throw std::invalid_argument(
              "--box, --keep-out and --budget-s are only used with --start");
        }
        return explorer::run_explorer_node(o, dds);
      });
}
