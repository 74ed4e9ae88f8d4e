// sage-sim: the simulator process (see sim_node.h).
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "components/common/config.h"
#include "components/common/log.h"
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
  --targets A,B         explicit target categories (override the query)
  --planner NAME        recorded in the result (scripted)
  --lockstep            advance only when every consumer acked the frame
  --require NODE        a lockstep consumer that must register (repeatable)
  --realtime-factor F   real-time mode: sim seconds per wall second (1)
  --max-mission-s S     time limit (600)
  --config FILE.yaml    SimConfig (keys: see the start-up printout)
  --result-out FILE     write the run result JSON
  --picture FILE.png    write the top-down picture
  --domain/--tag/--dds-config   DDS settings (else SAGE_DDS_* environment)
)";
}  // namespace

int main(int argc, char** argv) {
  using namespace sage;  // NOLINT: a short main
  std::vector<std::string> args(argv + 1, argv + argc);
  auto log = common::logger("sage-sim");
  try {
    auto dds = transport::DomainOptions::from_environment();
    dds.consume_flags(args);
    sim::SimNodeOptions o;
    std::optional<double> max_mission_s;
    for (size_t i = 0; i < args.size(); ++i) {
      const std::string& a = args[i];
      auto next = [&]() -> std::string {
        if (i + 1 >= args.size()) throw std::invalid_argument(a + " needs a value");
        return args[++i];
      };
      if (a == "-h" || a == "--help") {
        std::cout << kHelp;
        return 0;
      } else if (a == "--scene") {
        o.scene_spec = next();
      } else if (a == "--seed") {
        o.seed = std::stoull(next());
      } else if (a == "--trial") {
        o.trial = std::stoi(next());
      } else if (a == "--query") {
        o.query = next();
      } else if (a == "--targets") {
        std::stringstream ss(next());
        for (std::string t; std::getline(ss, t, ',');) {
          if (!t.empty()) o.targets.push_back(t);
        }
      } else if (a == "--planner") {
        o.planner = next();
      } else if (a == "--lockstep") {
        o.lockstep = true;
      } else if (a == "--require") {
        o.lockstep_config.required_consumers.push_back(next());
      } else if (a == "--realtime-factor") {
        o.realtime_factor = std::stod(next());
        if (!(o.realtime_factor > 0)) throw std::invalid_argument("--realtime-factor must be > 0");
      } else if (a == "--max-mission-s") {
        max_mission_s = std::stod(next());
      } else if (a == "--config") {
        auto c = common::load_config_file<sim::SimConfig>(next());
        if (!c.ok()) throw std::invalid_argument(c.error().message);
        o.sim = c.value();
      } else if (a == "--result-out") {
        o.result_out = next();
      } else if (a == "--picture") {
        o.picture_out = next();
      } else {
        throw std::invalid_argument("unknown option '" + a + "' (see --help)");
      }
    }
    if (max_mission_s) o.sim.max_mission_s = *max_mission_s;
    return sim::run_sim_node(o, dds);
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return 1;
  }
}
