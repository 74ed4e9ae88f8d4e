#include "components/common/clock.h"

#include <thread>

#include <gtest/gtest.h>

namespace sage::common {
namespace {

TEST(WallClock, NowIsEpochTimeAndNotSimulated) {
  WallClock c;
  EXPECT_FALSE(c.is_simulated());
  EXPECT_GT(c.now().seconds(), 1.6e9);  // after 2020
  const Time a = WallClock::steady_now();
  const Time b = WallClock::steady_now();
  EXPECT_LE(a, b);
}

TEST(WallClock, WaitUntil) {
  WallClock c;
  EXPECT_TRUE(c.wait_until(c.now() - Duration::from_seconds(1.0), Duration::zero()));
  Stopwatch sw;
  EXPECT_TRUE(c.wait_until(c.now() + Duration::from_milliseconds(20), Duration::from_seconds(5.0)));
  EXPECT_GE(sw.elapsed(), Duration::from_milliseconds(19));
  EXPECT_FALSE(
      c.wait_until(c.now() + Duration::from_seconds(60.0), Duration::from_milliseconds(10)));
}

TEST(SimClock, RejectsGoingBackwards) {
  SimClock c;
  EXPECT_TRUE(c.is_simulated());
  EXPECT_FALSE(c.has_time());
  EXPECT_TRUE(c.set(Time::from_seconds(2.0)));
  EXPECT_TRUE(c.has_time());
  EXPECT_TRUE(c.set(Time::from_seconds(2.0)));  // duplicate is fine
  EXPECT_FALSE(c.set(Time::from_seconds(1.0)));
  EXPECT_EQ(c.now(), Time::from_seconds(2.0));
  EXPECT_EQ(c.rejected_count(), 1u);
  EXPECT_TRUE(c.advance(Duration::from_milliseconds(500)));
  EXPECT_EQ(c.now(), Time::from_seconds(2.5));
  EXPECT_FALSE(c.advance(Duration::from_milliseconds(-1)));
  EXPECT_EQ(c.rejected_count(), 2u);
}

TEST(SimClock, WaitUntilWakesOnSet) {
  SimClock c(Time::from_seconds(1.0));
  EXPECT_TRUE(c.wait_until(Time::from_seconds(1.0), Duration::zero()));
  EXPECT_FALSE(c.wait_until(Time::from_seconds(2.0), Duration::from_milliseconds(10)));

  std::thread t([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    c.set(Time::from_seconds(1.5));  // not yet
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    c.set(Time::from_seconds(3.0));
  });
  EXPECT_TRUE(c.wait_until(Time::from_seconds(2.0), Duration::from_seconds(10.0)));
  EXPECT_GE(c.now(), Time::from_seconds(2.0));
  t.join();
}

TEST(SimClock, InterruptReleasesWaiters) {
  SimClock c;
  std::thread t([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    c.interrupt();
  });
  EXPECT_FALSE(c.wait_until(Time::from_seconds(100.0), Duration::max()));
  t.join();
  EXPECT_FALSE(c.wait_until(Time::from_seconds(100.0), Duration::max()));  // stays interrupted
}

TEST(ManualClock, SetsFreely) {
  ManualClock c(Time::from_seconds(5.0));
  c.advance(Duration::from_seconds(1.0));
  EXPECT_EQ(c.now(), Time::from_seconds(6.0));
  c.set(Time::from_seconds(1.0));  // backwards allowed in tests
  EXPECT_EQ(c.now(), Time::from_seconds(1.0));
  const Clock& base = c;
  EXPECT_EQ(base.now(), Time::from_seconds(1.0));
}

}  // namespace
}  // namespace sage::common
