#include "sim/core/mission_monitor.h"

#include <algorithm>
#include <iterator>
#include <utility>

#include "components/mission/mission.h"

namespace sage::sim {

MissionMonitor::MissionMonitor(lockstep::LockstepConfig lockstep_config)
    : coordinator_(std::move(lockstep_config)) {}

void MissionMonitor::on_status(const PlannerStatus& s) {
  explored_by_stamp_[s.stamp.nanoseconds()] = s.explored_m3;
  patches_fused_ = std::max(patches_fused_, s.patches_fused);
  patches_rejected_ = std::max(patches_rejected_, s.patches_rejected);
  if (s.replan_count > replan_count_) {
    replan_count_ = s.replan_count;
    replan_ms_.push_back(s.last_replan_ms);
  }
  if (end_.ended) return;
  if (mission::is_terminal_state(s.state)) {
    end_.ended = true;
    end_.completed = mission::state_name(s.state) == "FINISHED";
    end_.at = s.stamp;
    end_.why = "planner reported state " + std::to_string(s.state) + ": " + s.message;
  }
}

void MissionMonitor::end(common::Time at, std::string why) {
  if (end_.ended) return;
  end_ = {true, false, at, std::move(why)};
}

double MissionMonitor::explored_at_end_m3() const {
  auto it = explored_by_stamp_.upper_bound(end_.at.nanoseconds());
  return it == explored_by_stamp_.begin() ? 0.0 : std::prev(it)->second;
}

void MissionMonitor::on_command(uint32_t command_id) {
  newest_command_id_ = std::max(newest_command_id_, command_id);
}

void MissionMonitor::on_ack(const std::string& node, uint64_t frame, uint32_t last_command_id) {
  coordinator_.on_ack(node, frame);
  auto& id = acked_command_id_[node];
  id = std::max(id, last_command_id);
}

bool MissionMonitor::may_advance(common::Time wall_now) {
  bool commands_in = true;
  for (const auto& [node, id] : acked_command_id_) {
    if (id > newest_command_id_) commands_in = false;
  }
  // The coordinator first: it drops consumers silent past the ack timeout.
  return coordinator_.may_advance(wall_now) && commands_in;
}

}  // namespace sage::sim
