#include "components/common/image.h"

#include <gtest/gtest.h>

namespace sage::common {
namespace {

TEST(Encoding, ParseAndNames) {
  const std::pair<const char*, Encoding> cases[] = {
      {"mono8", Encoding::kMono8},         {"mono16", Encoding::kMono16},
      {"rgb8", Encoding::kRgb8},           {"bgr8", Encoding::kBgr8},
      {"16UC1", Encoding::kDepth16UC1},    {"32FC1", Encoding::kDepth32FC1},
      {"32SC1", Encoding::kInstance32SC1},
  };
  for (const auto& [name, enc] : cases) {
    ASSERT_EQ(parse_encoding(name), enc) << name;
    EXPECT_EQ(to_string(enc), name);
  }
  EXPECT_FALSE(parse_encoding("foo").has_value());
  EXPECT_FALSE(parse_encoding("RGB8").has_value());
  EXPECT_EQ(bytes_per_pixel(Encoding::kRgb8), 3u);
  EXPECT_EQ(bytes_per_pixel(Encoding::kDepth16UC1), 2u);
  EXPECT_EQ(bytes_per_pixel(Encoding::kDepth32FC1), 4u);
  EXPECT_EQ(channels(Encoding::kBgr8), 3u);
}

TEST(ValidateImage, Cases) {
  EXPECT_TRUE(validate_image(640, 480, 1280, "16UC1", 614400).ok());
  EXPECT_TRUE(validate_image(640, 480, 1536, "16UC1", 480 * 1536).ok());  // padded rows

  auto msg = [](Status s) { return s.ok() ? std::string("ok") : s.error().message; };
  EXPECT_EQ(msg(validate_image(640, 480, 1280, "16UC1", 614399)),
            "data length 614399 != height*step 614400");
  EXPECT_EQ(msg(validate_image(640, 480, 1280, "foo", 614400)), "unknown encoding 'foo'");
  EXPECT_EQ(msg(validate_image(640, 480, 100, "16UC1", 48000)), "step 100 < width*bpp 1280");
  EXPECT_EQ(msg(validate_image(0, 480, 0, "mono8", 0)), "zero-sized image 0x480");
  EXPECT_EQ(msg(validate_image(640, 0, 640, "mono8", 0)), "zero-sized image 640x0");
  // No overflow in height*step.
  EXPECT_EQ(msg(validate_image(4000000000u, 4000000000u, 4000000000u, "mono8", 16)),
            "data length 16 != height*step 16000000000000000000");
}

TEST(Image, CreateAndTypedAccess) {
  Image img = Image::create(4, 3, Encoding::kDepth16UC1, Time::from_seconds(1.0), "camera");
  EXPECT_EQ(img.step, 8u);
  EXPECT_EQ(img.data.size(), 24u);
  EXPECT_TRUE(img.validate().ok());
  img.row<uint16_t>(1)[2] = 1500;
  EXPECT_EQ(img.at<uint16_t>(2, 1), 1500);
  img.set<uint16_t>(3, 2, 42);
  EXPECT_EQ(img.row<uint16_t>(2)[3], 42);
  EXPECT_EQ(img.row<uint16_t>(0).size(), 4u);
  EXPECT_EQ(img.row_bytes(0).size(), 8u);

  Image rgb = Image::create(2, 2, Encoding::kRgb8);
  rgb.set(1, 0, Rgb8{10, 20, 30});
  EXPECT_EQ(rgb.data[3], 10);
  EXPECT_EQ(rgb.data[5], 30);
  EXPECT_EQ(rgb.row<Rgb8>(0)[1].g, 20);

  Image f = Image::create(2, 1, Encoding::kDepth32FC1);
  f.row<float>(0)[1] = 2.5f;
  EXPECT_EQ(f.at<float>(1, 0), 2.5f);

  EXPECT_TRUE(pixel_type_matches<int32_t>(Encoding::kInstance32SC1));
  EXPECT_FALSE(pixel_type_matches<uint16_t>(Encoding::kDepth32FC1));

  img.data.pop_back();
  EXPECT_FALSE(img.validate().ok());
}

TEST(Image, PaddedRows) {
  Image img;
  img.width = 3;
  img.height = 2;
  img.step = 8;  // 6 bytes of pixels + 2 padding
  img.encoding = Encoding::kMono16;
  img.data.assign(16, 0);
  ASSERT_TRUE(img.validate().ok());
  img.set<uint16_t>(0, 1, 7);
  EXPECT_EQ(img.data[8], 7);
  EXPECT_EQ(img.row<uint16_t>(1)[0], 7);
  EXPECT_EQ(img.row_bytes(1).size(), 6u);
}

}  // namespace
}  // namespace sage::common
