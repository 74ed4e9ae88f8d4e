#include "components/common/time.h"

#include <sstream>

#include <gtest/gtest.h>

namespace sage::common {
namespace {

TEST(Time, SecondsRoundTrip) {
  const Time t = Time::from_seconds(12.5);
  EXPECT_EQ(t.nanoseconds(), 12'500'000'000);
  EXPECT_DOUBLE_EQ(t.seconds(), 12.5);
  EXPECT_EQ(Time::from_seconds(1e-9).nanoseconds(), 1);
  EXPECT_EQ(Time::from_seconds(0.3).nanoseconds(), 300'000'000);  // rounds, not truncates
}

TEST(Time, SecNanosecLikeRos) {
  const Time t = Time::from_sec_nanosec(3, 250'000'000);
  EXPECT_EQ(t.nanoseconds(), 3'250'000'000);
  const SecNanosec sn = t.to_sec_nanosec();
  EXPECT_EQ(sn.sec, 3);
  EXPECT_EQ(sn.nanosec, 250'000'000u);

  const SecNanosec neg = Time::from_nanoseconds(-500'000'000).to_sec_nanosec();
  EXPECT_EQ(neg.sec, -1);
  EXPECT_EQ(neg.nanosec, 500'000'000u);
  EXPECT_EQ(Time::from_sec_nanosec(neg.sec, neg.nanosec).nanoseconds(), -500'000'000);
}

TEST(Time, ArithmeticAndComparison) {
  const Time a = Time::from_seconds(1.0);
  const Duration d = Duration::from_milliseconds(250);
  const Time b = a + d;
  EXPECT_EQ((b - a), d);
  EXPECT_EQ(b - d, a);
  EXPECT_LT(a, b);
  EXPECT_GT(b, a);
  EXPECT_EQ(d * 4, Duration::from_seconds(1.0));
  EXPECT_EQ(4 * d, Duration::from_seconds(1.0));
  EXPECT_EQ(d / 5, Duration::from_milliseconds(50));
  EXPECT_EQ(-d, Duration::from_milliseconds(-250));
  EXPECT_EQ(d.scaled(0.5), Duration::from_milliseconds(125));
  EXPECT_DOUBLE_EQ(d.seconds(), 0.25);
  EXPECT_EQ(Duration::from_chrono(std::chrono::microseconds(3)).nanoseconds(), 3000);
  Time c = a;
  c += d;
  EXPECT_EQ(c, b);
}

TEST(Time, ToString) {
  EXPECT_EQ(to_string(Time::from_nanoseconds(12'000'000'042)), "12.000000042");
  EXPECT_EQ(to_string(Time::from_nanoseconds(-500'000'000)), "-0.500000000");
  EXPECT_EQ(to_string(Duration::from_milliseconds(250)), "0.250000000s");
  std::ostringstream s;
  s << Time::from_seconds(1.0);
  EXPECT_EQ(s.str(), "1.000000000");
}

}  // namespace
}  // namespace sage::common
