#include "sim/render/image.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <gtest/gtest.h>

#include "sim/render/png_writer.h"

namespace sage::sim::render {
namespace {

TEST(Image, MakeImageLayout) {
  const Image a = make_image(5, 3, "16UC1");
  EXPECT_EQ(a.step, 10);
  EXPECT_EQ(a.data.size(), 30U);
  EXPECT_EQ(make_image(5, 3, "rgb8").step, 15);
  EXPECT_EQ(make_image(5, 3, "32FC1").step, 20);
  EXPECT_EQ(make_image(5, 3, "32SC1").step, 20);
  EXPECT_THROW(make_image(5, 3, "bgr16"), std::invalid_argument);
  EXPECT_THROW(make_image(0, 3, "rgb8"), std::invalid_argument);
}

TEST(Image, AccessorsRoundTrip) {
  Image a = make_image(4, 4, "32FC1");
  a.set<float>(3, 2, 1.25F);
  EXPECT_FLOAT_EQ(a.at<float>(3, 2), 1.25F);
  EXPECT_FLOAT_EQ(a.at<float>(2, 3), 0.0F);
}

TEST(Image, Instance16Conversion) {
  Image a = make_image(3, 1, "32SC1");
  a.set<int32_t>(0, 0, kNoHitInstance);
  a.set<int32_t>(1, 0, 0);
  a.set<int32_t>(2, 0, 42);
  const Image b = to_instance16(a);
  EXPECT_EQ(b.encoding, "16UC1");
  EXPECT_EQ(b.at<uint16_t>(0, 0), kNoHitInstance16);
  EXPECT_EQ(b.at<uint16_t>(1, 0), 0);
  EXPECT_EQ(b.at<uint16_t>(2, 0), 42);
  a.set<int32_t>(2, 0, 70000);
  EXPECT_THROW(to_instance16(a), std::out_of_range);
}

bool has_png_signature(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char sig[8] = {};
  f.read(sig, 8);
  return f.good() && static_cast<unsigned char>(sig[0]) == 0x89 && sig[1] == 'P' && sig[2] == 'N' &&
         sig[3] == 'G';
}

TEST(PngWriter, WritesRgbAndDepth) {
  const auto dir = std::filesystem::temp_directory_path();
  const std::string rgb_path = (dir / "sage_render_test_rgb.png").string();
  const std::string depth_path = (dir / "sage_render_test_depth.png").string();
  Image rgb = make_image(8, 6, "rgb8");
  rgb.data[0] = 255;
  std::string error;
  ASSERT_TRUE(write_png_rgb(rgb_path, rgb, &error)) << error;
  EXPECT_TRUE(has_png_signature(rgb_path));
  Image depth = make_image(8, 6, "16UC1");
  depth.set<uint16_t>(1, 1, 2000);
  ASSERT_TRUE(write_png(depth_path, depth, &error)) << error;
  EXPECT_TRUE(has_png_signature(depth_path));
  EXPECT_FALSE(write_png_rgb(depth_path, depth, &error));
  EXPECT_FALSE(write_png("/nonexistent-dir/x.png", rgb, &error));
  EXPECT_FALSE(error.empty());
  std::remove(rgb_path.c_str());
  std::remove(depth_path.c_str());
}

TEST(PngWriter, ColorizeInstances) {
  Image ids = make_image(2, 1, "32SC1");
  ids.set<int32_t>(0, 0, kNoHitInstance);
  ids.set<int32_t>(1, 0, 3);
  const Image c = colorize_instances(ids);
  EXPECT_EQ(c.rgb_at(0, 0)[0], 0);
  EXPECT_GE(c.rgb_at(1, 0)[0], 64);
}

}  // namespace
}  // namespace sage::sim::render
