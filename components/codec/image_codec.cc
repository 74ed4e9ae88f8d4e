#include "components/codec/image_codec.h"

#include <algorithm>
#include <cctype>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace sage::codec {

using common::Error;
using common::Image;

common::Result<ImageFormat> parse_format(std::string_view format) {
  std::string f(format);
  std::transform(f.begin(), f.end(), f.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  // "rgb8; jpeg compressed bgr8": the codec is the word after ';'.
  if (auto semi = f.find(';'); semi != std::string::npos) f = f.substr(semi + 1);
  const auto first = f.find_first_not_of(' ');
  if (first == std::string::npos) return Error{"empty compressed-image format"};
  f = f.substr(first);
  const std::string codec = f.substr(0, f.find(' '));
  if (codec == "jpeg" || codec == "jpg") return ImageFormat::kJpeg;
  if (codec == "png") return ImageFormat::kPng;
  return Error{"unsupported compressed-image format '" + std::string(format) +
               "' (expected jpeg or png)"};
}

std::string_view format_string(ImageFormat format) {
  return format == ImageFormat::kJpeg ? "rgb8; jpeg compressed bgr8"
                                      : "rgb8; png compressed bgr8";
}

common::Result<Image> decode_color(std::string_view format, std::span<const uint8_t> data,
                                   size_t max_pixels) {
  auto f = parse_format(format);
  if (!f.ok()) return f.error();
  if (data.empty()) return Error{"empty compressed image"};
  // Header check first: OpenCV would otherwise try every codec and log to stderr.
  const bool jpeg_magic = data.size() >= 3 && data[0] == 0xFF && data[1] == 0xD8 && data[2] == 0xFF;
  const bool png_magic = data.size() >= 8 && data[0] == 0x89 && data[1] == 'P' && data[2] == 'N' &&
                         data[3] == 'G';
  if (*f == ImageFormat::kJpeg && !jpeg_magic) return Error{"not JPEG data (bad magic)"};
  if (*f == ImageFormat::kPng && !png_magic) return Error{"not PNG data (bad magic)"};
  cv::Mat decoded;
  try {
    const cv::Mat buf(1, static_cast<int>(data.size()), CV_8UC1,
                      const_cast<uint8_t*>(data.data()));  // NOLINT: imdecode only reads
    decoded = cv::imdecode(buf, cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    return Error{std::string("image decode failed: ") + e.what()};
  }
  if (decoded.empty()) return Error{"corrupt or truncated compressed image"};
  if (static_cast<size_t>(decoded.total()) > max_pixels) {
    return Error{"decoded image too large: " + std::to_string(decoded.cols) + "x" +
                 std::to_string(decoded.rows)};
  }
  Image out = Image::create(static_cast<uint32_t>(decoded.cols), static_cast<uint32_t>(decoded.rows),
                            common::Encoding::kRgb8);
  cv::Mat dst(decoded.rows, decoded.cols, CV_8UC3, out.data.data(), out.step);
  cv::cvtColor(decoded, dst, cv::COLOR_BGR2RGB);
  return out;
}

common::Result<std::vector<uint8_t>> encode(const Image& img, ImageFormat format, int quality) {
  if (auto s = img.validate(); !s.ok()) return s.error();
  if (format == ImageFormat::kJpeg && (quality < 1 || quality > 100)) {
    return Error{"JPEG quality must be in 1..100, got " + std::to_string(quality)};
  }
  const int w = static_cast<int>(img.width);
  const int h = static_cast<int>(img.height);
  auto* px = const_cast<uint8_t*>(img.data.data());  // NOLINT: the Mat header only reads
  cv::Mat bgr;
  switch (img.encoding) {
    case common::Encoding::kRgb8:
      cv::cvtColor(cv::Mat(h, w, CV_8UC3, px, img.step), bgr, cv::COLOR_RGB2BGR);
      break;
    case common::Encoding::kBgr8:
      bgr = cv::Mat(h, w, CV_8UC3, px, img.step);
      break;
    case common::Encoding::kMono8:
      bgr = cv::Mat(h, w, CV_8UC1, px, img.step);
      break;
    default:
      return Error{"cannot compress a " + std::string(common::to_string(img.encoding)) +
                   " image (rgb8, bgr8 or mono8 only)"};
  }
  std::vector<uint8_t> out;
  std::vector<int> params;
  if (format == ImageFormat::kJpeg) params = {cv::IMWRITE_JPEG_QUALITY, quality};
  try {
    if (!cv::imencode(format == ImageFormat::kJpeg ? ".jpg" : ".png", bgr, out, params)) {
      return Error{"image encode failed"};
    }
  } catch (const cv::Exception& e) {
    return Error{std::string("image encode failed: ") + e.what()};
  }
  return out;
}

}  // namespace sage::codec
