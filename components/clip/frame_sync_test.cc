#include "components/clip/frame_sync.h"

#include <gtest/gtest.h>

namespace sage::clip {
namespace {

using common::Time;

Time t(double s) { return Time::from_seconds(s); }

FrameSelectionConfig every_frame() {
  FrameSelectionConfig c;
  c.rate_hz = 0.0;  // every candidate
  return c;
}

FrameSelectionConfig every_other_frame() {
  FrameSelectionConfig c = every_frame();
  c.every_n_frames = 2;
  return c;
}

std::function<std::optional<CameraFrame>()> frame(double s, int* made = nullptr) {
  return [s, made]() -> std::optional<CameraFrame> {
    if (made) ++*made;
    CameraFrame f;
    f.stamp = t(s);
    f.frame_id = "color";
    f.rgb = common::Image::create(4, 3, common::Encoding::kRgb8);
    return f;
  };
}

std::function<std::optional<common::Image>()> instance(int* made = nullptr) {
  return [made]() -> std::optional<common::Image> {
    if (made) ++*made;
    return common::Image::create(4, 3, common::Encoding::kInstance32SC1);
  };
}

TEST(FrameSync, LockstepFramesWaitForTheirColourAndAreTakenOnce) {
  FrameSync s(every_frame(), /*oracle=*/false, /*lockstep=*/true);
  auto none = s.take_lockstep(t(0.1), /*has_color=*/false);  // a depth-only frame
  ASSERT_TRUE(none);
  EXPECT_FALSE(none->encode);
  EXPECT_FALSE(s.take_lockstep(t(0.2), true));    // colour not here yet
  EXPECT_FALSE(s.on_colour(t(0.2), frame(0.2)));  // lockstep: kept, not handed out
  auto f = s.take_lockstep(t(0.2), true);
  ASSERT_TRUE(f);
  ASSERT_TRUE(f->encode);
  EXPECT_EQ(f->encode->stamp, t(0.2));
  EXPECT_FALSE(f->dropped);
  EXPECT_FALSE(s.take_lockstep(t(0.2), true));  // taken out
}

TEST(FrameSync, LockstepOracleFramesWaitForTheInstanceImageAndThePose) {
  FrameSync s(every_frame(), /*oracle=*/true, /*lockstep=*/true);
  s.on_colour(t(0.1), frame(0.1));
  EXPECT_FALSE(s.take_lockstep(t(0.1), true));  // no instance image
  s.on_instance(t(0.1), instance());
  EXPECT_FALSE(s.take_lockstep(t(0.1), true));  // no pose at the stamp yet
  s.on_odometry(t(0.1));
  auto f = s.take_lockstep(t(0.1), true);
  ASSERT_TRUE(f && f->encode);
  EXPECT_TRUE(f->encode->instance);
  // An unusable instance image drops the frame (counted), it never blocks.
  s.on_colour(t(0.2), frame(0.2));
  s.on_instance(t(0.2), [] { return std::optional<common::Image>(); });
  s.on_odometry(t(0.25));
  f = s.take_lockstep(t(0.2), true);
  ASSERT_TRUE(f);
  EXPECT_FALSE(f->encode);
  EXPECT_TRUE(f->dropped);
}

TEST(FrameSync, LockstepUnselectedFramesAreNeverConvertedWhicheverSampleComesFirst) {
  FrameSync s(every_other_frame(), /*oracle=*/true, /*lockstep=*/true);
  int colours = 0, instances = 0;
  for (int i = 0; i < 4; ++i) {
    const double st = 0.1 * (i + 1);
    if (i % 2 == 0) {  // the instance image first
      s.on_instance(t(st), instance(&instances));
      s.on_colour(t(st), frame(st, &colours));
    } else {
      s.on_colour(t(st), frame(st, &colours));
      s.on_instance(t(st), instance(&instances));
    }
    s.on_odometry(t(st));
    auto f = s.take_lockstep(t(st), true);
    ASSERT_TRUE(f);
    EXPECT_EQ(f->encode.has_value(), i % 2 == 0) << i;  // every other frame
  }
  EXPECT_EQ(colours, 2);
  EXPECT_EQ(instances, 2);
  EXPECT_EQ(s.selector().offered(), 4u);  // each stamp offered once
  EXPECT_EQ(s.out_of_order(), 0u);
}

TEST(FrameSync, RealTimeFramesGoToTheEncoderOrWaitForTheirPartner) {
  FrameSync plain(every_frame(), /*oracle=*/false, /*lockstep=*/false);
  auto f = plain.on_colour(t(0.1), frame(0.1));
  ASSERT_TRUE(f);
  EXPECT_EQ(f->stamp, t(0.1));

  FrameSync oracle(every_frame(), /*oracle=*/true, /*lockstep=*/false,
                   common::Duration::from_seconds(2.0));
  EXPECT_FALSE(oracle.on_colour(t(1.0), frame(1.0)));
  EXPECT_TRUE(oracle.has_pending());
  uint64_t dropped = 0;
  oracle.on_instance(t(1.0), instance());
  EXPECT_TRUE(oracle.take_paired(/*ground_truth_ready=*/false, dropped).empty());  // waits
  auto paired = oracle.take_paired(true, dropped);
  ASSERT_EQ(paired.size(), 1u);
  EXPECT_TRUE(paired[0].instance);
  EXPECT_EQ(dropped, 0u);
  // A frame whose instance image never comes is dropped once newer data is 2 s ahead.
  oracle.on_colour(t(2.0), frame(2.0));
  oracle.on_instance(t(4.5), instance());
  EXPECT_TRUE(oracle.take_paired(true, dropped).empty());
  EXPECT_EQ(dropped, 1u);
  EXPECT_FALSE(oracle.has_pending());
}

}  // namespace
}  // namespace sage::clip
