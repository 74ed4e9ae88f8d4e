// What the simulator keeps of the planner's side of a mission (core, no DDS): when the
// mission ended (the planner's FINISHED / STOPPED / FAILED status, stamped on the simulated
// time line), the explored volume it reported (the newest at or before the end, whatever was
// delivered by the time the loop stopped: deterministic), its replan timings and patch
// counts; and, in lockstep, whether the simulator may advance: every consumer acknowledged
// the frame (lockstep::LockstepCoordinator) AND the newest command any consumer's Ack names
// has arrived (DDS orders samples per writer, not across topics: without this a trajectory
// could be applied a tick late and the run would not repeat).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "components/common/time.h"
#include "components/lockstep/coordinator.h"

namespace sage::sim {

struct PlannerStatus {
  common::Time stamp;
  uint8_t state = 0;  // MissionStatus_ state (mission::is_terminal_state, mission::state_name)
  std::string message;
  double explored_m3 = 0.0;
  uint32_t replan_count = 0;
  double last_replan_ms = 0.0;
  int64_t patches_fused = 0;
  int64_t patches_rejected = 0;
};

struct MissionEnd {
  bool ended = false;
  bool completed = false;  // FINISHED (not stopped, failed or timed out)
  common::Time at;
  std::string why;
};

class MissionMonitor {
 public:
  explicit MissionMonitor(lockstep::LockstepConfig lockstep_config = {});

  // ---- the planner's status ----
  void on_status(const PlannerStatus& s);
  // The mission ends for another reason (time limit, a signal) at `at` unless it ended.
  void end(common::Time at, std::string why);
  const MissionEnd& mission_end() const { return end_; }
  // The planner's explored volume at the end (the newest status at or before it; 0 if none).
  double explored_at_end_m3() const;
  const std::vector<double>& replan_ms() const { return replan_ms_; }
  int64_t patches_fused() const { return patches_fused_; }
  int64_t patches_rejected() const { return patches_rejected_; }

  // ---- lockstep ----
  lockstep::LockstepCoordinator& coordinator() { return coordinator_; }
  const lockstep::LockstepCoordinator& coordinator() const { return coordinator_; }
  // A command (trajectory or setpoint) with this id arrived.
  void on_command(uint32_t command_id);
  // A consumer's Ack: the frame, and the newest command it published before acking.
  void on_ack(const std::string& node, uint64_t frame, uint32_t last_command_id);
  // Every consumer acked the current frame and every command an Ack names is in.
  bool may_advance(common::Time wall_now);

 private:
  lockstep::LockstepCoordinator coordinator_;
  std::map<std::string, uint32_t> acked_command_id_;
  uint32_t newest_command_id_ = 0;
  MissionEnd end_;
  std::map<int64_t, double> explored_by_stamp_;
  uint32_t replan_count_ = 0;
  int64_t patches_fused_ = 0, patches_rejected_ = 0;
  std::vector<double> replan_ms_;
};

}  // namespace sage::sim
