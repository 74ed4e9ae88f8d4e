// Tests of the simulation oracle detector (SIMULATED perception): the closed set, masks and
// boxes from the instance image, the confidence model, FTU's filters on its output, seeded
// misses and noise, errors.
#include "sim/oracle/oracle_detector.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "components/common/config.h"

namespace sage::sim::oracle {
namespace {

using common::Encoding;
using common::Image;
using common::SimulatedPerception;
using common::Time;

const CategoryTable& table() { return CategoryTable::default_table(); }

std::unique_ptr<OracleDetector> make(const OracleDetectorConfig& cfg) {
  auto r = OracleDetector::create(cfg, table());
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return std::move(r).value();
}

OracleDetectorConfig exact() {  // no noise, no misses
  OracleDetectorConfig c;
  c.noise_sigma = 0.0;
  c.miss_probability = 0.0;
  return c;
}

Image instance_image(uint32_t w, uint32_t h) {
  Image img = Image::create(w, h, Encoding::kInstance32SC1);
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x) img.set<int32_t>(x, y, 0);
  return img;
}
void paint(Image& img, uint32_t x0, uint32_t y0, uint32_t x1, uint32_t y1, int32_t id) {
  for (uint32_t y = y0; y < y1; ++y)
    for (uint32_t x = x0; x < x1; ++x) img.set<int32_t>(x, y, id);
}

OracleObject object(int32_t id, const std::string& category, Eigen::Vector3d centre) {
  return {id, category, centre, Eigen::Vector3d(0.5, 0.5, 0.9)};
}

TEST(OracleDetector, ReportsOnlyTheClosedSetWithExactMasksAndBoxes) {
  auto cfg = exact();
  cfg.classes = {"chair", "sofa"};
  auto det = make(cfg);
  ASSERT_TRUE(det->set_ground_truth({object(3, "Chair", {2, 0, 0}), object(4, "Plant", {2, 1, 0}),
                                     object(5, "Sofa", {3, 0, 0})})
                  .ok());
  EXPECT_EQ(det->class_of("Chair"), "chair");
  EXPECT_EQ(det->class_of("Sofa"), "sofa");
  Image inst = instance_image(100, 80);
  paint(inst, 10, 20, 40, 60, 3);  // chair: 30 x 40
  inst.set<int32_t>(25, 30, 0);    // a hole in its mask
  paint(inst, 50, 10, 70, 30, 4);  // a plant: not of this closed set
  paint(inst, 60, 40, 90, 70, 5);  // sofa
  Image rgb = Image::create(100, 80, Encoding::kRgb8, Time::from_nanoseconds(7));
  SimulatedPerception sim{&inst, Eigen::Vector3d(0, 0, 0)};
  auto f = det->detect(rgb, &sim);
  ASSERT_TRUE(f.ok()) << f.error().message;
  ASSERT_EQ(f->detections.size(), 2u);
  EXPECT_TRUE(detection::validate(*f).ok());
  EXPECT_EQ(f->stamp, rgb.stamp);
  const auto& chair = f->detections[0];
  EXPECT_EQ(chair.label, "chair");
  EXPECT_EQ(chair.box.x, 10u);
  EXPECT_EQ(chair.box.y, 20u);
  EXPECT_EQ(chair.box.width, 30u);
  EXPECT_EQ(chair.box.height, 40u);
  EXPECT_EQ(detection::mask_area(chair.mask_rle), 30u * 40u - 1u);
  auto mask = detection::decode_mask(chair.mask_rle, chair.box.area());
  ASSERT_TRUE(mask.ok());
  EXPECT_EQ((*mask)[(30 - 20) * 30 + (25 - 10)], 0);  // the hole
  EXPECT_EQ(f->detections[1].label, "sofa");
}

TEST(OracleDetector, ConfidenceIsLowerWhenSmallFarOrCut) {
  auto det = make(exact());
  const double full = det->confidence(0.10, 1.0, false);
  EXPECT_NEAR(full, 0.98, 1e-12);
  EXPECT_LT(det->confidence(0.01, 1.0, false), full);
  EXPECT_LT(det->confidence(0.10, 6.0, false), full);
  EXPECT_NEAR(det->confidence(0.10, 20.0, false), 0.98 * 0.7, 1e-12);
  EXPECT_NEAR(det->confidence(0.10, 1.0, true), 0.98 * 0.85, 1e-12);
  // Hand-computed: area 2 % -> s = 0.4 -> 0.98 * (0.6 + 0.4 * 0.4) = 0.7448 (< FTU's 0.75).
  EXPECT_NEAR(det->confidence(0.02, std::nullopt, false), 0.7448, 1e-12);
}

TEST(OracleDetector, FtusFiltersDropSmallAndUnsureDetections) {
  auto det = make(exact());
  ASSERT_TRUE(det->set_ground_truth({object(1, "Chair", {1, 0, 0}), object(2, "Chair", {1, 1, 0}),
                                     object(3, "Chair", {9, 0, 0})})
                  .ok());
  Image inst = instance_image(200, 100);  // 20000 px: 2 % = 400 px
  paint(inst, 10, 10, 50, 50, 1);         // 1600 px, near: kept
  paint(inst, 60, 10, 75, 30, 2);         // 300 px (1.5 %): below the mask filter
  paint(inst, 100, 10, 130, 50, 3);  // 1200 px but 8.5 m away: 0.98*(0.6+0.4*1.2)... * 0.7 < 0.75
  Image rgb = Image::create(200, 100, Encoding::kRgb8);
  SimulatedPerception sim{&inst, Eigen::Vector3d(0, 0, 0)};
  auto f = det->detect(rgb, &sim);
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->detections.size(), 3u);
  const auto kept = detection::apply_filters(*f, detection::DetectionFilterConfig{});
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(kept[0].box.x, 10u);
}

TEST(OracleDetector, MissesAndNoiseAreSeededPerFrameAndObject) {
  auto cfg = exact();
  cfg.miss_probability = 0.3;
  cfg.noise_sigma = 0.05;
  auto det = make(cfg);
  ASSERT_TRUE(det->set_ground_truth({object(1, "Chair", {1, 0, 0})}).ok());
  Image inst = instance_image(40, 40);
  paint(inst, 5, 5, 30, 30, 1);
  SimulatedPerception sim{&inst, Eigen::Vector3d(0, 0, 0)};
  int found = 0;
  std::set<float> confidences;
  const int frames = 2000;
  for (int i = 0; i < frames; ++i) {
    Image rgb = Image::create(40, 40, Encoding::kRgb8, Time::from_nanoseconds(1000000 * i));
    auto a = det->detect(rgb, &sim);
    auto b = det->detect(rgb, &sim);
    ASSERT_TRUE(a.ok() && b.ok());
    ASSERT_EQ(a->detections.size(), b->detections.size());  // same frame, same answer
    if (!a->detections.empty()) {
      ++found;
      EXPECT_EQ(a->detections[0].confidence, b->detections[0].confidence);
      confidences.insert(a->detections[0].confidence);
    }
  }
  EXPECT_NEAR(static_cast<double>(found) / frames, 0.7, 0.04);
  EXPECT_GT(confidences.size(), 100u);  // noise differs between frames
  cfg.seed = 1;
  auto other = make(cfg);
  ASSERT_TRUE(other->set_ground_truth({object(1, "Chair", {1, 0, 0})}).ok());
  int differ = 0;
  for (int i = 0; i < 200; ++i) {
    Image rgb = Image::create(40, 40, Encoding::kRgb8, Time::from_nanoseconds(1000000 * i));
    differ +=
        det->detect(rgb, &sim)->detections.size() != other->detect(rgb, &sim)->detections.size();
  }
  EXPECT_GT(differ, 20);  // another seed, other misses
}

TEST(OracleDetector, BadInputAndConfigAreClearErrors) {
  auto det = make(exact());
  Image rgb = Image::create(10, 10, Encoding::kRgb8);
  EXPECT_FALSE(det->detect(rgb, nullptr).ok());
  Image small = instance_image(5, 5);
  SimulatedPerception sim{&small, std::nullopt};
  EXPECT_FALSE(det->detect(rgb, &sim).ok());
  EXPECT_FALSE(det->set_ground_truth({object(0, "Chair", {0, 0, 0})}).ok());
  EXPECT_FALSE(
      det->set_ground_truth({object(1, "Chair", {0, 0, 0}), object(1, "Sofa", {0, 0, 0})}).ok());
  auto cfg = exact();
  cfg.classes = {"chair", "no such thing"};
  auto r = OracleDetector::create(cfg, table());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("no such thing"), std::string::npos);
  cfg.classes = {"chair", "chair"};
  EXPECT_FALSE(OracleDetector::create(cfg, table()).ok());
}

TEST(OracleDetector, EveryDefaultClassNamesACategory) {
  auto r = OracleDetector::create(OracleDetectorConfig{}, table());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ((*r)->class_of("Plant"), "potted plant");
}

}  // namespace
}  // namespace sage::sim::oracle
