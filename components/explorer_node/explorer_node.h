// DDS adapter of the explorer (not core): subscribes depth + camera info + odometry +
// mission commands, drives explorer::Explorer, publishes PolyTrajectory, MissionStatus,
// MarkerArray (frontiers, viewpoints, coverage path, goal path) and the OctoMap; writes the
// map as .bt when a mission ends.
// Real time: inputs are processed as they arrive (images once a pose at their stamp is in).
// Lockstep (sim/lockstep/lockstep.h protocol): heartbeat registration once the inputs are
// matched and the camera info is in; then tick by tick in stamp order, each once its frame
// announcement, its odometry and (when the announcement says it has images) its depth frame
// have all arrived, whatever order DDS delivered them in; one Ack per tick with the newest
// trajectory id.
#pragma once

#include <optional>
#include <string>

#include "components/explorer/explorer.h"
#include "components/transport/participant.h"

namespace sage::explorer {

struct ExplorerNodeOptions {
  ExplorerConfig config;
  std::optional<Mission> start;  // start this mission at the first odometry (else: command)
  bool lockstep = false;
  bool exit_when_done = false;  // exit after the mission ends (and, in lockstep, the sim left)
  std::string map_out;          // .bt written at mission end (empty = none)
  double status_rate_hz = 2.0;
  // Sampled setpoints of the current trajectory on rt/sage/planner/setpoint, for controllers
  // that take setpoints rather than polynomials (0 = off). Stamped on the input time line,
  // at most once per input tick.
  double setpoint_rate_hz = 0.0;
};

// Runs until SIGINT/SIGTERM (or, with exit_when_done, the end of the mission). Returns the
// process exit code.
int run_explorer_node(const ExplorerNodeOptions& options, const transport::DomainOptions& dds);

}  // namespace sage::explorer
