// sage-sim: the simulator process (see sim_node.h).
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "components/transport/node_main.h"
#include "sim/node/sim_node.h"

namespace {
constexpr const char* kHelp = R"(usage: sage-sim [options]
Simulates one mission: renders depth (16UC1), colour and instance images of a
house with Embree, moves the vehicle along rt/sage/planner/trajectory or
setpoints under EPEE's limits (2 m/s, 3 m/s^2, 90 deg/s), publishes clock,
odometry, camera info and ground truth, and ends when the planner reports
FINISHED/STOPPED/FAILED or at the time limit; then scores the mission.
  --scene SPEC          procthor:<house.json>[,assets=<db.json>] | gen:<seed> | builtin:<name>
                        (default builtin:apartment)
  --seed N              start pose, heading and sensor noise (0)
  --trial N             recorded in the result (0)
  --query Q             the query whose relevant objects are scored (chair)
  --score-query Q       also score the trajectory for query Q (repeatable; for query-agnostic
                        planners: the result file then has one run per query)
  --targets A,B         explicit target categories (override the query)
  --planner NAME        recorded in the result (scripted)
  --lockstep            advance only when every consumer acked the frame
  --require NODE        a lockstep consumer that must register (repeatable)
  --realtime-factor F   real-time mode: sim seconds per wall second (1)
  --max-mission-s S     time limit (600)
  --config FILE.yaml    SimConfig (unknown keys are errors); --section S: the YAML key holding
                        it; --print-config: print the configuration with units and exit
  --result-out FILE     write the run result JSON
  --picture FILE.png    write the top-down picture (with the explorer's object instances
                        at >= 0.5 of the running max, when it publishes them)
  --objects-out FILE.md write the explorer's object instances matched to the ground truth
  --trace-out FILE.json write the goal trace: the explorer's decisions (rt/sage/planner/decision)
                        matched to the ground truth and each target's timeline, per query
  --color-jpeg Q        also publish colour frames as JPEG (quality Q, 1..100) on
                        rt/sage/camera/color/compressed
  --color-every-n N     colour + instance images on every Nth camera frame only (1; depth
                        on every frame): SimConfig color_every_n_frames
  --list-objects        print the scene's objects by category and exit (nothing flies)
  --domain/--tag/--dds-config   DDS settings (else SAGE_DDS_* environment)
)";
}  // namespace

int main(int argc, char** argv) {
  using namespace sage;  // NOLINT: a short main
  sim::SimNodeOptions o;
  transport::ConfigFlags<sim::SimConfig> config;
  std::optional<double> max_mission_s;
  std::optional<int> color_every_n;
  bool list_objects = false;
  return transport::node_main(
      argc, argv, {"sage-sim", kHelp, /*usage_exit=*/1, /*failure_exit=*/1},
      [&](common::ArgCursor& a) {
        if (a.is("--scene")) {
          o.scene_spec = a.value();
        } else if (a.is("--seed")) {
          o.seed = std::stoull(a.value());
        } else if (a.is("--trial")) {
          o.trial = std::stoi(a.value());
        } else if (a.is("--query")) {
          o.query = a.value();
        } else if (a.is("--score-query")) {
          o.score_queries.push_back(a.value());
        } else if (a.is("--targets")) {
          std::stringstream ss(a.value());
          for (std::string t; std::getline(ss, t, ',');) {
            if (!t.empty()) o.targets.push_back(t);
          }
        } else if (a.is("--planner")) {
          o.planner = a.value();
        } else if (a.is("--lockstep")) {
          o.lockstep = true;
        } else if (a.is("--require")) {
          o.lockstep_config.required_consumers.push_back(a.value());
        } else if (a.is("--realtime-factor")) {
          o.realtime_factor = std::stod(a.value());
          if (!(o.realtime_factor > 0))
            throw std::invalid_argument("--realtime-factor must be > 0");
        } else if (a.is("--max-mission-s")) {
          max_mission_s = std::stod(a.value());
        } else if (a.is("--result-out")) {
          o.result_out = a.value();
        } else if (a.is("--objects-out")) {
          o.objects_out = a.value();
        } else if (a.is("--list-objects")) {
          list_objects = true;
        } else if (a.is("--trace-out")) {
          o.trace_out = a.value();
        } else if (a.is("--picture")) {
          o.picture_out = a.value();
        } else if (a.is("--color-every-n")) {
          color_every_n = std::stoi(a.value());
        } else if (a.is("--color-jpeg")) {
          o.color_jpeg_quality = std::stoi(a.value());
          if (o.color_jpeg_quality < 1 || o.color_jpeg_quality > 100) {
            throw std::invalid_argument("--color-jpeg: quality must be in 1..100");
          }
        } else {
          return config.parse(a);
        }
        return true;
      },
      [&](const transport::DomainOptions& dds) {
        if (list_objects) {
          // The scene's objects by category (what a query can target), then exit.
          auto scene = sim::load_scene(o.scene_spec);
          if (!scene.ok()) throw std::invalid_argument(scene.error().message);
          std::map<std::string, int> counts;
          for (const auto& obj : scene->objects) ++counts[obj.category];
          std::cout << o.scene_spec << ": " << scene->objects.size() << " objects\n";
          for (const auto& [category, n] : counts)
            std::cout << "  " << category << " " << n << "\n";
          return 0;
        }
        o.sim = config.load(o.sim);
        if (max_mission_s) o.sim.max_mission_s = *max_mission_s;
        if (color_every_n) o.sim.color_every_n_frames = *color_every_n;
        if (auto s = common::validate(o.sim); !s.ok())
          throw std::invalid_argument(s.error().message);
        if (config.print(o.sim)) return transport::kExitOk;
        return sim::run_sim_node(o, dds);
      });
}
