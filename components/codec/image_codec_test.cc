#include "components/codec/image_codec.h"

#include <cstdlib>

#include <gtest/gtest.h>

namespace sage::codec {
namespace {

using common::Encoding;
using common::Image;

// A smooth colour gradient (JPEG-friendly) with a distinct value per channel.
Image gradient(uint32_t w, uint32_t h) {
  Image img = Image::create(w, h, Encoding::kRgb8);
  for (uint32_t y = 0; y < h; ++y) {
    for (uint32_t x = 0; x < w; ++x) {
      uint8_t* p = img.data.data() + y * img.step + x * 3;
      p[0] = static_cast<uint8_t>(x * 255 / (w - 1));
      p[1] = static_cast<uint8_t>(y * 255 / (h - 1));
      p[2] = 200;
    }
  }
  return img;
}

double mean_abs_diff(const Image& a, const Image& b) {
  double s = 0;
  for (size_t i = 0; i < a.data.size(); ++i) s += std::abs(int{a.data[i]} - int{b.data[i]});
  return s / static_cast<double>(a.data.size());
}

TEST(ImageCodec, ParsesFormatStrings) {
  EXPECT_EQ(*parse_format("jpeg"), ImageFormat::kJpeg);
  EXPECT_EQ(*parse_format("JPG"), ImageFormat::kJpeg);
  EXPECT_EQ(*parse_format("rgb8; jpeg compressed bgr8"), ImageFormat::kJpeg);
  EXPECT_EQ(*parse_format("bgr8; png compressed bgr8"), ImageFormat::kPng);
  EXPECT_EQ(*parse_format(format_string(ImageFormat::kPng)), ImageFormat::kPng);
  EXPECT_FALSE(parse_format("16UC1; compressedDepth").ok());
  EXPECT_FALSE(parse_format("").ok());
  EXPECT_FALSE(parse_format("tiff").ok());
}

TEST(ImageCodec, PngRoundTripIsExactAndKeepsChannelOrder) {
  const Image in = gradient(64, 48);
  auto bytes = encode(in, ImageFormat::kPng);
  ASSERT_TRUE(bytes.ok()) << bytes.error().message;
  auto out = decode_color(format_string(ImageFormat::kPng), *bytes);
  ASSERT_TRUE(out.ok()) << out.error().message;
  EXPECT_EQ(out->encoding, Encoding::kRgb8);
  ASSERT_EQ(out->width, 64u);
  ASSERT_EQ(out->height, 48u);
  EXPECT_EQ(out->data, in.data);
}

TEST(ImageCodec, JpegRoundTripIsCloseAndBgrInputIsConverted) {
  const Image in = gradient(128, 96);
  auto bytes = encode(in, ImageFormat::kJpeg, 95);
  ASSERT_TRUE(bytes.ok()) << bytes.error().message;
  EXPECT_LT(bytes->size(), in.data.size());
  auto out = decode_color("jpeg", *bytes);
  ASSERT_TRUE(out.ok()) << out.error().message;
  EXPECT_LT(mean_abs_diff(in, *out), 2.0);
  // The same pixels given as bgr8 decode to the same rgb8.
  Image bgr = Image::create(in.width, in.height, Encoding::kBgr8);
  for (size_t i = 0; i < in.data.size(); i += 3) {
    bgr.data[i] = in.data[i + 2];
    bgr.data[i + 1] = in.data[i + 1];
    bgr.data[i + 2] = in.data[i];
  }
  auto out2 = decode_color("jpeg", *encode(bgr, ImageFormat::kJpeg, 95));
  ASSERT_TRUE(out2.ok());
  EXPECT_LT(mean_abs_diff(in, *out2), 2.0);
}

TEST(ImageCodec, BadDataIsAnErrorNotACrash) {
  const Image in = gradient(64, 48);
  auto bytes = *encode(in, ImageFormat::kJpeg, 90);
  EXPECT_FALSE(decode_color("jpeg", {}).ok());
  // Truncated to the header: no image.
  std::vector<uint8_t> head(bytes.begin(), bytes.begin() + 20);
  EXPECT_FALSE(decode_color("jpeg", head).ok());
  std::vector<uint8_t> garbage(500, 0x5A);
  auto g = decode_color("jpeg", garbage);
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.error().message.find("magic"), std::string::npos);
  // PNG bytes announced as JPEG.
  EXPECT_FALSE(decode_color("jpeg", *encode(in, ImageFormat::kPng)).ok());
  // Size cap.
  EXPECT_FALSE(decode_color("jpeg", bytes, 100).ok());
  // Unsupported source encodings and qualities.
  EXPECT_FALSE(encode(Image::create(4, 4, Encoding::kDepth16UC1), ImageFormat::kPng).ok());
  EXPECT_FALSE(encode(in, ImageFormat::kJpeg, 0).ok());
}

}  // namespace
}  // namespace sage::codec
