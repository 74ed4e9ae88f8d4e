#include "components/record/replay.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace sage::record {
namespace {

using common::Duration;
using common::Time;

TEST(ReplayTimeline, DueTimesFollowTheRecordingScaledByTheRate) {
  const uint64_t first = 5'000'000'000, last = 15'000'000'000;  // 10 s recording
  const Time start = Time::from_seconds(1000.0);
  ReplayOptions o;
  ReplayTimeline real(o, first, last);
  EXPECT_EQ(real.due(first, start), start);
  EXPECT_EQ(real.due(first + 2'500'000'000, start), start + Duration::from_seconds(2.5));
  o.rate = 2.0;
  ReplayTimeline fast(o, first, last);
  EXPECT_EQ(fast.due(first + 2'500'000'000, start), start + Duration::from_seconds(1.25));
  o.rate = 0.5;
  ReplayTimeline slow(o, first, last);
  EXPECT_EQ(slow.due(last, start), start + Duration::from_seconds(20.0));
}

TEST(ReplayTimeline, TheStartOffsetSkipsAndShifts) {
  ReplayOptions o;
  o.start_offset_s = 3.0;
  ReplayTimeline t(o, 1'000'000'000, 11'000'000'000);
  EXPECT_FALSE(t.plays(3'999'999'999));
  EXPECT_TRUE(t.plays(4'000'000'000));
  const Time start = Time::from_seconds(50.0);
  EXPECT_EQ(t.due(4'000'000'000, start), start);
  EXPECT_EQ(t.due(5'000'000'000, start), start + Duration::from_seconds(1.0));
}

TEST(ReplayTimeline, LoopsFollowEachOther) {
  ReplayOptions o;
  o.loop = true;
  o.rate = 2.0;
  ReplayTimeline t(o, 0, 10'000'000'000);
  const Time start = Time::from_seconds(0.0);
  // One pass: 10 s plus a 10 ms gap (span / 1000), at rate 2.
  EXPECT_EQ(t.pass_duration(), Duration::from_nanoseconds(5'005'000'000));
  EXPECT_EQ(t.due(0, start, 1), start + t.pass_duration());
  EXPECT_GT(t.due(0, start, 1), t.due(10'000'000'000, start, 0));
  EXPECT_EQ(t.due(2'000'000'000, start, 3) - t.due(2'000'000'000, start, 2), t.pass_duration());
}

TEST(ReplayTimeline, BadOptionsAreRefused) {
  ReplayOptions o;
  EXPECT_TRUE(validate(o).ok());
  for (double r : {0.0, -1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    o.rate = r;
    EXPECT_FALSE(validate(o).ok()) << r;
  }
  o.rate = 1.0;
  o.start_offset_s = -0.5;
  EXPECT_FALSE(validate(o).ok());
}

}  // namespace
}  // namespace sage::record
