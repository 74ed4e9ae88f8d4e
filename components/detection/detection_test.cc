#include "components/detection/detection.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "components/common/config.h"

namespace sage::detection {
namespace {

TEST(MaskCodec, RunsAlternateFromOutsideAndRoundTrip) {
  const std::vector<uint8_t> mask = {1, 1, 0, 0, 0, 1, 0, 1};
  const auto rle = encode_mask(mask);
  EXPECT_EQ(rle, (std::vector<uint32_t>{0, 2, 3, 1, 1, 1}));
  EXPECT_EQ(mask_area(rle), 4u);
  auto back = decode_mask(rle, mask.size());
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(*back, mask);
  EXPECT_EQ(encode_mask({0, 0, 0}), (std::vector<uint32_t>{3}));
  EXPECT_EQ(mask_area(encode_mask({0, 0, 0})), 0u);
}

TEST(MaskCodec, RunsThatDoNotCoverTheBoxAreAnError) {
  EXPECT_FALSE(decode_mask({1, 2}, 4).ok());
  EXPECT_FALSE(decode_mask({1, 2, 3}, 5).ok());
  EXPECT_TRUE(decode_mask({}, 0).ok());
}

DetectionFrame frame_with(Detection d) {
  DetectionFrame f;
  f.image_width = 100;
  f.image_height = 50;
  f.detections.push_back(std::move(d));
  return f;
}

Detection chair(uint32_t w, uint32_t h, uint32_t inside, float confidence = 0.9f) {
  Detection d;
  d.label = "chair";
  d.confidence = confidence;
  d.box = {10, 10, w, h};
  d.mask_rle = {w * h - inside, inside};
  return d;
}

TEST(DetectionFrame, ValidateNamesWhatIsWrong) {
  EXPECT_TRUE(validate(frame_with(chair(20, 10, 150))).ok());
  auto f = frame_with(chair(20, 10, 150));
  f.detections[0].box.x = 90;  // 90 + 20 > 100
  EXPECT_NE(validate(f).error().message.find("outside"), std::string::npos);
  f = frame_with(chair(20, 10, 150));
  f.detections[0].confidence = std::numeric_limits<float>::quiet_NaN();
  EXPECT_NE(validate(f).error().message.find("confidence"), std::string::npos);
  f = frame_with(chair(20, 10, 150));
  f.detections[0].mask_rle = {1, 2};
  EXPECT_NE(validate(f).error().message.find("mask runs"), std::string::npos);
  f = frame_with(chair(20, 10, 150));
  f.detections[0].label.clear();
  EXPECT_FALSE(validate(f).ok());
  f = frame_with(chair(20, 10, 150));
  f.image_width = 0;
  EXPECT_FALSE(validate(f).ok());
}

TEST(DetectionFilters, FtusThresholdsAndTheClosedSet) {
  DetectionFilterConfig c;  // chair, >= 0.75, >= 2 % of the image
  ASSERT_TRUE(common::validate(c).ok());
  // 2 % of 100 x 50 = 100 pixels.
  EXPECT_EQ(apply_filters(frame_with(chair(20, 10, 100)), c).size(), 1u);
  EXPECT_EQ(apply_filters(frame_with(chair(20, 10, 99)), c).size(), 0u);
  EXPECT_EQ(apply_filters(frame_with(chair(20, 10, 150, 0.75f)), c).size(), 1u);
  EXPECT_EQ(apply_filters(frame_with(chair(20, 10, 150, 0.74f)), c).size(), 0u);
  auto sofa = chair(20, 10, 150);
  sofa.label = "sofa";
  EXPECT_EQ(apply_filters(frame_with(sofa), c).size(), 0u);
  c.classes.push_back("sofa");
  EXPECT_EQ(apply_filters(frame_with(sofa), c).size(), 1u);
  EXPECT_TRUE(in_class_set(c, "sofa"));
  EXPECT_FALSE(in_class_set(c, "plant"));
  c.classes.clear();
  EXPECT_FALSE(common::validate(c).ok());
}

}  // namespace
}  // namespace sage::detection
