#include "sim/core/mission_monitor.h"

#include <gtest/gtest.h>

namespace sage::sim {
namespace {

using common::Time;

Time t(double s) { return Time::from_seconds(s); }

PlannerStatus status(double s, uint8_t state, double explored, uint32_t replans = 0) {
  PlannerStatus p;
  p.stamp = t(s);
  p.state = state;
  p.explored_m3 = explored;
  p.replan_count = replans;
  p.last_replan_ms = 10.0 * replans;
  p.message = "msg";
  return p;
}

TEST(MissionMonitor, TheFirstTerminalStatusEndsTheMissionAndTheExploredVolumeIsTakenThere) {
  MissionMonitor m;
  m.on_status(status(1.0, 4, 10.0, 1));
  m.on_status(status(1.0, 4, 10.0, 1));  // the same replan twice: one timing
  m.on_status(status(2.0, 4, 20.0, 2));
  EXPECT_FALSE(m.mission_end().ended);
  m.on_status(status(3.0, 5, 30.0, 3));  // FINISHED
  ASSERT_TRUE(m.mission_end().ended);
  EXPECT_TRUE(m.mission_end().completed);
  EXPECT_EQ(m.mission_end().at, t(3.0));
  EXPECT_EQ(m.mission_end().why, "planner reported state 5: msg");
  // Statuses after the end (delivered late, or a later tick) change neither the end nor the
  // volume at the end, only the timings.
  m.on_status(status(4.0, 7, 40.0, 4));
  m.end(t(9.0), "time limit");
  EXPECT_EQ(m.mission_end().at, t(3.0));
  EXPECT_DOUBLE_EQ(m.explored_at_end_m3(), 30.0);
  EXPECT_EQ(m.replan_ms(), (std::vector<double>{10, 20, 30, 40}));
}

TEST(MissionMonitor, AnEndWithoutThePlannerIsNotCompletedAndTakesTheLastVolumeBeforeIt) {
  MissionMonitor m;
  EXPECT_DOUBLE_EQ(m.explored_at_end_m3(), 0.0);
  m.on_status(status(1.0, 4, 10.0));
  m.on_status(status(5.0, 4, 50.0));
  m.end(t(2.0), "stopped by a signal");
  ASSERT_TRUE(m.mission_end().ended);
  EXPECT_FALSE(m.mission_end().completed);
  EXPECT_DOUBLE_EQ(m.explored_at_end_m3(), 10.0);
}

TEST(MissionMonitor, LockstepAdvancesOnlyOnceEveryAckAndEveryCommandAnAckNamesAreIn) {
  lockstep::LockstepConfig c;
  c.required_consumers = {"sage-explorer"};
  MissionMonitor m(c);
  m.coordinator().on_heartbeat("sage-explorer", t(0));
  ASSERT_TRUE(m.coordinator().consumers_ready(t(0)));
  m.coordinator().begin_frame(1, t(0));
  EXPECT_FALSE(m.may_advance(t(0.1)));  // no Ack
  m.on_ack("sage-explorer", 1, 3);      // acked, naming trajectory 3 ...
  EXPECT_FALSE(m.may_advance(t(0.1)));  // ... which has not arrived
  m.on_command(3);
  EXPECT_TRUE(m.may_advance(t(0.1)));
  m.coordinator().begin_frame(2, t(0.2));
  m.on_ack("sage-explorer", 2, 3);
  EXPECT_TRUE(m.may_advance(t(0.2)));
}

}  // namespace
}  // namespace sage::sim
