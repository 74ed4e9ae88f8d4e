#include "components/lockstep/client.h"

#include <gtest/gtest.h>

namespace sage::lockstep {
namespace {

common::Time t(double s) { return common::Time::from_seconds(s); }

TEST(LockstepClient, RegistersOnlyOnceMatchedAndAtItsPeriodUntilItLeaves) {
  LockstepClient c(0.5);
  EXPECT_FALSE(c.heartbeat_due(t(0.0), false));  // inputs not matched: a frame could be lost
  EXPECT_EQ(c.heartbeat_due(t(0.1), true), 1u);
  EXPECT_FALSE(c.heartbeat_due(t(0.4), true));
  EXPECT_FALSE(c.heartbeat_due(t(0.6), true));  // exactly one period: not yet
  EXPECT_EQ(c.heartbeat_due(t(0.65), true), 2u);
  c.leave();
  EXPECT_TRUE(c.left());
  EXPECT_FALSE(c.heartbeat_due(t(5.0), true));
  c.rejoin();
  EXPECT_EQ(c.heartbeat_due(t(5.1), true), 3u);
}

TEST(LockstepClient, OnlyTheSimulatorAnnouncesFramesAndTheyAreAckedOldestFirst) {
  LockstepClient c;
  EXPECT_FALSE(c.front());
  EXPECT_FALSE(c.on_heartbeat("sage-clip-server", 7, t(0.1), true, false));
  EXPECT_FALSE(c.simulator_seen());
  EXPECT_FALSE(c.front());
  // Delivered out of order: queued by stamp.
  EXPECT_TRUE(c.on_heartbeat(kSimulatorNode, 2, t(0.2), false, false));
  EXPECT_TRUE(c.on_heartbeat(kSimulatorNode, 1, t(0.1), true, true));
  EXPECT_TRUE(c.simulator_seen());
  ASSERT_TRUE(c.front());
  EXPECT_EQ(c.front()->frame, 1u);
  EXPECT_TRUE(c.front()->has_camera);
  EXPECT_TRUE(c.front()->has_color);
  EXPECT_EQ(c.pending(), 2u);
  const Ack a = c.ack_front(5, 1);
  EXPECT_EQ(a.frame, 1u);
  EXPECT_EQ(a.stamp, t(0.1));
  EXPECT_EQ(a.last_command_id, 5u);
  EXPECT_EQ(a.outputs, 1u);
  EXPECT_EQ(c.front()->frame, 2u);
  EXPECT_FALSE(c.front()->has_camera);
  EXPECT_FALSE(c.front()->has_color);
  c.ack_front(5, 0);
  EXPECT_FALSE(c.front());
}

TEST(LockstepClient, AcksEveryFrameWhoseInputsWereProcessedAndNoneTwice) {
  LockstepClient c;
  EXPECT_TRUE(c.ack_processed(t(1.0), 0).empty());
  c.on_heartbeat(kSimulatorNode, 1, t(0.1), false, false);
  EXPECT_TRUE(c.ack_processed(t(0.05), 0).empty());  // announced before its data arrived
  c.on_heartbeat(kSimulatorNode, 2, t(0.2), false, false);
  c.on_heartbeat(kSimulatorNode, 3, t(0.3), false, false);
  auto acks = c.ack_processed(t(0.2), 9);
  ASSERT_EQ(acks.size(), 2u);
  EXPECT_EQ(acks[0].frame, 1u);
  EXPECT_EQ(acks[1].frame, 2u);
  EXPECT_EQ(acks[1].last_command_id, 9u);
  EXPECT_TRUE(c.ack_processed(t(0.2), 9).empty());  // no double ack
  acks = c.ack_processed(t(0.3), 9);
  ASSERT_EQ(acks.size(), 1u);
  EXPECT_EQ(acks[0].frame, 3u);
}

TEST(LockstepClient, AReannouncedStampReplacesItsFrame) {
  // A simulator restarted at the same stamps: the newest announcement is the one acked.
  LockstepClient c;
  c.on_heartbeat(kSimulatorNode, 1, t(0.1), false, false);
  c.on_heartbeat(kSimulatorNode, 11, t(0.1), true, false);
  EXPECT_EQ(c.pending(), 1u);
  EXPECT_EQ(c.front()->frame, 11u);
}

}  // namespace
}  // namespace sage::lockstep
