// DDS adapter of the simulator: publishes clock, odometry, depth / colour /
// instance images, camera info and ground truth; applies trajectories and
// setpoints; runs in real time or in lockstep; ends on the planner's status or
// the time limit, then writes the evaluator's run result and picture.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "components/transport/participant.h"
#include "sim/core/simulator.h"
#include "components/lockstep/coordinator.h"

namespace sage::sim {

struct SimNodeOptions {
  std::string scene_spec = "builtin:apartment";
  uint64_t seed = 0;
  int32_t trial = 0;
  std::string query = "chair";
  // Also score the trajectory for these queries (query-agnostic planners: one run, a result
  // per query; the explorer only ever got `query`).
  std::vector<std::string> score_queries;
  std::vector<std::string> targets;  // explicit target categories (override the query)
  std::string planner = "scripted";  // recorded in the result
  bool lockstep = false;
  double realtime_factor = 1.0;      // real-time mode: sim seconds per wall second
  std::string result_out;            // run JSON (empty = none)
  std::string picture_out;           // top-down PNG (empty = none)
  std::string objects_out;           // the explorer's object instances vs ground truth (Markdown)
  // Goal trace (sim/eval/goal_trace.h): the explorer's decisions matched to the ground truth
  // and each target's timeline, one trace per scored query (JSON; empty = none).
  std::string trace_out;
  // Also publish each colour frame as JPEG on rt/sage/camera/color/compressed, at this
  // quality (1..100); 0 = off. (The link a real drone uses for its colour stream.)
  int color_jpeg_quality = 0;
  SimConfig sim;
  lockstep::LockstepConfig lockstep_config;
};

// Runs one mission to its end. Returns the process exit code.
int run_sim_node(const SimNodeOptions& options, const transport::DomainOptions& dds);

}  // namespace sage::sim
