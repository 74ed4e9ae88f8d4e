#include "components/clip/serving.h"

#include <vector>

#include <gtest/gtest.h>

#include "components/clip/encoder.h"

namespace sage::clip {
namespace {

using common::Time;

std::vector<int> taken_indices(FrameSelectionConfig c, double fps, int frames) {
  FrameSelector s(c);
  std::vector<int> out;
  for (int i = 0; i < frames; ++i) {
    if (s.offer(Time::from_nanoseconds(static_cast<int64_t>(i * 1e9 / fps)))) out.push_back(i);
  }
  return out;
}

TEST(FrameSelector, RateIsMetOnAverageFromStamps) {
  FrameSelectionConfig c;
  c.rate_hz = 2.0;
  EXPECT_EQ(taken_indices(c, 15.0, 31), (std::vector<int>{0, 8, 15, 23, 30}));
  // Over a minute the average rate is 2 Hz (+- one frame).
  const auto many = taken_indices(c, 15.0, 15 * 60);
  EXPECT_NEAR(static_cast<double>(many.size()), 120.0, 1.0);
  // Faster than the camera: every frame.
  c.rate_hz = 100.0;
  EXPECT_EQ(taken_indices(c, 10.0, 5), (std::vector<int>{0, 1, 2, 3, 4}));
}

TEST(FrameSelector, EveryNthAndUnlimited) {
  FrameSelectionConfig c;
  c.rate_hz = 0.0;
  c.every_n_frames = 3;
  EXPECT_EQ(taken_indices(c, 30.0, 10), (std::vector<int>{0, 3, 6, 9}));
  c.every_n_frames = 1;
  EXPECT_EQ(taken_indices(c, 30.0, 4).size(), 4u);
}

TEST(FrameSelector, GapReanchorsAndOldStampsAreRefused) {
  FrameSelectionConfig c;
  c.rate_hz = 1.0;
  FrameSelector s(c);
  EXPECT_TRUE(s.offer(Time::from_seconds(0.0)));
  EXPECT_FALSE(s.offer(Time::from_seconds(0.5)));
  EXPECT_TRUE(s.offer(Time::from_seconds(10.0)));  // after a gap: taken, due = 11 s
  EXPECT_FALSE(s.offer(Time::from_seconds(10.9)));
  EXPECT_TRUE(s.offer(Time::from_seconds(11.0)));
  EXPECT_FALSE(s.offer(Time::from_seconds(5.0)));  // replayed
  EXPECT_EQ(s.taken(), 3u);
  EXPECT_EQ(s.offered(), 6u);
}

TEST(DropOldestQueue, DropsTheOldest) {
  DropOldestQueue<int> q(2);
  EXPECT_FALSE(q.push(1).has_value());
  EXPECT_FALSE(q.push(2).has_value());
  auto d = q.push(3);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(*d, 1);
  EXPECT_EQ(*q.pop(), 2);
  EXPECT_EQ(*q.pop(), 3);
  EXPECT_FALSE(q.pop().has_value());
}

TEST(ThroughputMeter, RateAndLatencyOverTheWindow) {
  ThroughputMeter m(2.0);
  for (int i = 0; i <= 10; ++i) m.record(Time::from_seconds(0.5 * i), 10.0 * (i % 2 + 1));
  // Window [3, 5] s: items at 3.0, 3.5, 4.0, 4.5, 5.0 -> 4 intervals over 2 s.
  EXPECT_NEAR(m.rate_hz(Time::from_seconds(5.0)), 2.0, 1e-9);
  EXPECT_NEAR(m.mean_latency_ms(Time::from_seconds(5.0)), (10 + 20 + 10 + 20 + 10) / 5.0, 1e-9);
  EXPECT_EQ(m.total(), 11u);
  EXPECT_EQ(m.rate_hz(Time::from_seconds(100.0)), 0.0);
}

TEST(GridCrop, CenterAndSquash) {
  const CropRect c = grid_crop(640, 480, CropMode::kCenter);
  EXPECT_FLOAT_EQ(c.x, 80.0f);
  EXPECT_FLOAT_EQ(c.y, 0.0f);
  EXPECT_FLOAT_EQ(c.width, 480.0f);
  EXPECT_FLOAT_EQ(c.height, 480.0f);
  const CropRect s = grid_crop(640, 480, CropMode::kSquash);
  EXPECT_FLOAT_EQ(s.width, 640.0f);
  EXPECT_FLOAT_EQ(s.height, 480.0f);
  EXPECT_EQ(*parse_crop_mode("center"), CropMode::kCenter);
  EXPECT_FALSE(parse_crop_mode("tiles").has_value());
}

TEST(PatchEmbeddings, ValidateNamesTheProblem) {
  PatchEmbeddings p;
  p.rows = p.cols = 2;
  p.dim = 2;
  p.crop = {0, 0, 10, 10};
  p.global = {1.0f, 0.0f};
  p.patches = {1, 0, 0, 1, 1, 0, 0, 1};
  EXPECT_TRUE(p.validate().ok());
  p.patches[3] = 2.0f;
  EXPECT_NE(p.validate().error().message.find("patch (0, 1)"), std::string::npos);
  p.patches.pop_back();
  EXPECT_FALSE(p.validate().ok());
  std::vector<float> v{3.0f, 4.0f};
  EXPECT_TRUE(l2_normalize(v));
  EXPECT_FLOAT_EQ(v[0], 0.6f);
  std::vector<float> z{0.0f, 0.0f};
  EXPECT_FALSE(l2_normalize(z));
  EXPECT_FLOAT_EQ(dot(v, std::vector<float>{1.0f, 1.0f}), 1.4f);
}

}  // namespace
}  // namespace sage::clip
