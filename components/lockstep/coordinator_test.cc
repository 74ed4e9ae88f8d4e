#include "components/lockstep/coordinator.h"

#include <gtest/gtest.h>

namespace sage::lockstep {
namespace {

common::Time wall(double s) { return common::Time::from_seconds(s); }

TEST(LockstepCoordinator, WaitsForRequiredConsumersThenFails) {
  LockstepConfig c;
  c.required_consumers = {"sage-explorer", "sage-clip-server"};
  c.registration_timeout_s = 5;
  LockstepCoordinator l(c);
  EXPECT_FALSE(l.consumers_ready(wall(0)));
  l.on_heartbeat("sage-explorer", wall(1));
  EXPECT_FALSE(l.consumers_ready(wall(2)));
  try {
    (void)l.consumers_ready(wall(6));
    FAIL() << "expected a registration timeout";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("sage-clip-server"), std::string::npos);
    EXPECT_EQ(std::string(e.what()).find("sage-explorer"), std::string::npos);
  }
}

TEST(LockstepCoordinator, AdvancesOnlyWhenAllAcked) {
  LockstepConfig c;
  c.required_consumers = {"a"};
  LockstepCoordinator l(c);
  l.on_heartbeat("a", wall(0));
  l.on_heartbeat("b", wall(0));  // optional consumer, registered before the first frame
  ASSERT_TRUE(l.consumers_ready(wall(0)));
  l.begin_frame(1, wall(0));
  EXPECT_FALSE(l.may_advance(wall(0.1)));
  l.on_ack("a", 1);
  EXPECT_FALSE(l.may_advance(wall(0.1)));
  EXPECT_EQ(l.waiting_for(), std::vector<std::string>{"b"});
  l.on_ack("b", 0);  // stale ack does not count
  EXPECT_FALSE(l.may_advance(wall(0.1)));
  l.on_ack("b", 1);
  EXPECT_TRUE(l.may_advance(wall(0.1)));
  l.begin_frame(2, wall(0.2));
  EXPECT_FALSE(l.may_advance(wall(0.2)));
  l.on_ack("a", 3);  // a later ack covers earlier frames
  l.on_ack("b", 2);
  EXPECT_TRUE(l.may_advance(wall(0.2)));
}

TEST(LockstepCoordinator, LateRegistrationJoinsAtTheNextFrame) {
  LockstepCoordinator l(LockstepConfig{});
  l.begin_frame(1, wall(0));
  EXPECT_TRUE(l.may_advance(wall(0)));  // nobody registered: free-running
  l.on_heartbeat("late", wall(0.5));
  EXPECT_TRUE(l.may_advance(wall(0.5)));  // not yet part of frame 1
  l.begin_frame(2, wall(0.6));
  EXPECT_FALSE(l.may_advance(wall(0.6)));
  l.on_ack("late", 2);
  EXPECT_TRUE(l.may_advance(wall(0.6)));
}

TEST(LockstepCoordinator, SilentConsumerIsDroppedAfterTheTimeout) {
  LockstepConfig c;
  c.ack_timeout_s = 2;
  LockstepCoordinator l(c);
  l.on_heartbeat("dead", wall(0));
  l.on_heartbeat("alive", wall(0));
  l.begin_frame(1, wall(0));
  l.on_ack("alive", 1);
  EXPECT_FALSE(l.may_advance(wall(1.9)));
  EXPECT_TRUE(l.may_advance(wall(2.1)));
  EXPECT_EQ(l.dropped(), std::vector<std::string>{"dead"});
  EXPECT_EQ(l.consumers().count("dead"), 0u);
  l.on_heartbeat("dead", wall(3));  // a dropped consumer does not silently rejoin
  l.begin_frame(2, wall(3));
  l.on_ack("alive", 2);
  EXPECT_TRUE(l.may_advance(wall(3)));
}

TEST(LockstepCoordinator, AConsumerThatHeartbeatsIsWaitedForHoweverLong) {
  LockstepConfig c;
  c.ack_timeout_s = 2;
  LockstepCoordinator l(c);
  l.on_heartbeat("slow", wall(0));
  l.on_heartbeat("dead", wall(0));
  l.begin_frame(1, wall(0));
  // "slow" keeps heartbeating (a loaded machine) for 10 s before it acks; "dead" is silent.
  for (double t = 0.5; t <= 10.0; t += 0.5) {
    l.on_heartbeat("slow", wall(t));
    EXPECT_FALSE(l.may_advance(wall(t))) << t;
  }
  EXPECT_EQ(l.dropped(), std::vector<std::string>{"dead"});
  l.on_ack("slow", 1);
  EXPECT_TRUE(l.may_advance(wall(10.1)));
  EXPECT_EQ(l.consumers().count("slow"), 1u);
}

}  // namespace
}  // namespace sage::lockstep
