#include "sim/eval/raster.h"

#include <cmath>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

namespace sage::sim::eval {
namespace {

int count(const RgbImage& img, Rgb c) {
  int n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) n += img.at(x, y) == c ? 1 : 0;
  return n;
}

constexpr Rgb kWhite{255, 255, 255}, kRed{255, 0, 0};

TEST(EvalRaster, PolygonFillSamplesPixelCentres) {
  RgbImage img(20, 20, kWhite);
  fill_polygon(img, {{2.0, 3.0}, {12.0, 3.0}, {12.0, 8.0}, {2.0, 8.0}}, kRed);  // 10 x 5 px
  EXPECT_EQ(count(img, kRed), 50);
  EXPECT_EQ(img.at(2, 3), kRed);
  EXPECT_EQ(img.at(11, 7), kRed);
  EXPECT_EQ(img.at(12, 7), kWhite);
  // A triangle: half of a 10 x 10 square (pixels strictly below the diagonal plus those whose
  // centre lies on it are counted once: 55 of 100).
  RgbImage tri(20, 20, kWhite);
  fill_polygon(tri, {{0.0, 0.0}, {10.0, 10.0}, {0.0, 10.0}}, kRed);
  EXPECT_EQ(count(tri, kRed), 55);
}

TEST(EvalRaster, CapsuleDiscAndOutline) {
  RgbImage img(40, 40, kWhite);
  fill_capsule(img, {10.0, 20.0}, {30.0, 20.0}, 2.0, [](double) { return kRed; });
  EXPECT_EQ(img.at(20, 21), kRed);
  EXPECT_EQ(img.at(20, 18), kRed);    // centre 18.5: 1.5 px away
  EXPECT_EQ(img.at(20, 17), kWhite);  // 2.5 px away
  EXPECT_EQ(img.at(31, 19), kRed);    // round cap
  RgbImage disc(40, 40, kWhite);
  fill_disc(disc, {20.0, 20.0}, 10.0, kRed);
  EXPECT_NEAR(count(disc, kRed), 3.14159265 * 100.0, 12.0);
  // Offset outline of a square at 5 px: a rounded square ring.
  RgbImage ring(60, 60, kWhite);
  const std::vector<Eigen::Vector2d> square = {
      {20.0, 20.0}, {40.0, 20.0}, {40.0, 40.0}, {20.0, 40.0}};
  stroke_offset_outline(ring, square, 5.0, 1.0, kRed);
  EXPECT_EQ(ring.at(30, 14), kRed);    // 5.5 px above the top edge -> |5.5 - 5| <= 0.5
  EXPECT_EQ(ring.at(30, 30), kWhite);  // inside
  EXPECT_EQ(ring.at(30, 17), kWhite);  // 2.5 px away
  EXPECT_NEAR(distance_to_convex_polygon(square, {43.0, 44.0}), 5.0, 1e-12);
  EXPECT_DOUBLE_EQ(distance_to_convex_polygon(square, {25.0, 25.0}), 0.0);
}

TEST(EvalRaster, ViridisEnds) {
  EXPECT_EQ(viridis(0.0), (Rgb{68, 1, 84}));
  EXPECT_EQ(viridis(1.0), (Rgb{253, 231, 37}));
  EXPECT_EQ(viridis(-3.0), viridis(0.0));
  EXPECT_EQ(viridis(0.5), (Rgb{33, 144, 141}));
}

TEST(EvalRaster, PngRoundTrip) {
  RgbImage img(7, 5, kWhite);
  img.set(3, 2, kRed);
  img.set(6, 4, Rgb{1, 2, 3});
  const std::string path = std::string(SAGE_BINARY_DIR) + "/sim_eval_test_out/raster_roundtrip.png";
  ASSERT_TRUE(write_png(path, img).ok());
  auto back = read_png(path);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->width, 7);
  EXPECT_EQ(back->height, 5);
  EXPECT_EQ(back->rgb, img.rgb);
  EXPECT_FALSE(read_png(path + ".missing").ok());
}

}  // namespace
}  // namespace sage::sim::eval
