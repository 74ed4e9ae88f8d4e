// sage-voxl-bridge: VOXL 2 MPA pipes <-> SAGE DDS topics, with the vehicle safety rules.
#include <iostream>
#include <string>
#include <vector>

#include "components/transport/node_main.h"
#include "platform/voxl_node/bridge_node.h"

namespace {
constexpr const char* kHelp = R"(usage: sage-voxl-bridge [options]
Runs on the VOXL 2 (docs/voxl.md, docs/operations.md). Reads the ToF (tof_pc or tof), the
hi-res colour camera and the odometry (vvhub_body_wrt_local or qvio) from the MPA pipes and
publishes them as SAGE topics (world ENU, body FLU, camera optical; stamps = VOXL monotonic
time + the wall-clock offset). Serves plan_msgs to voxl-vision-hub (offboard_mode:
trajectory) with the planner's trajectories converted to trajectory_t (local NED), or
setpoint_position_t in command_mode setpoint. Safety: HOLD (PAUSE) when odometry is not OK
or older than odometry_timeout_s; STOP when the planner is silent for planner_timeout_s
while a trajectory runs; trajectories leaving the task box + geofence_margin_m are refused
and the vehicle is stopped. Health on rt/sage/voxl/health.
  --mpa-root DIR     MPA pipe directory (default /run/mpa)
  --config FILE      bridge YAML (BridgeConfig; unknown keys are errors); default built-in
                     Starling 2 values
  --section S        YAML section holding the config (default: the whole file)
  --extrinsics FILE  extrinsics.conf (default: the config's, /etc/modalai/extrinsics.conf)
  --print-config     print the configuration with units and exit
  --run-for-s S      exit after S seconds (tests); default: until SIGINT / SIGTERM
  --domain/--tag/--dds-config   DDS settings (else SAGE_DDS_* environment)
Exit codes: 0 clean stop, 1 bad arguments, 2 a configuration that cannot work (missing
extrinsics, a pipe of the wrong type, plan_msgs already served).
)";
}  // namespace

int main(int argc, char** argv) {
  using namespace sage;  // NOLINT: a short main
  voxl::BridgeNodeOptions o;
  transport::ConfigFlags<voxl::BridgeConfig> config;
  std::string extrinsics;
  return transport::node_main(
      argc, argv, {"sage-voxl-bridge", kHelp, /*usage_exit=*/1, /*failure_exit=*/1},
      [&](common::ArgCursor& a) {
        if (a.is("--mpa-root")) {
          o.mpa_root = a.value();
        } else if (a.is("--extrinsics")) {
          extrinsics = a.value();
        } else if (a.is("--run-for-s")) {
          o.run_for_s = std::stod(a.value());
          if (!(o.run_for_s > 0)) throw std::invalid_argument("--run-for-s must be > 0");
        } else {
          return config.parse(a);
        }
        return true;
      },
      [&](const transport::DomainOptions& dds) {
        o.config = config.load(o.config);
        if (!extrinsics.empty()) o.config.extrinsics_file = extrinsics;
        if (auto s = common::validate(o.config); !s.ok()) {
          throw std::invalid_argument(s.error().message);
        }
        if (config.print(o.config)) return transport::kExitOk;
        return voxl::run_bridge_node(o, dds);
      });
}
