// Compressed colour images (JPEG / PNG) <-> common::Image, with OpenCV's codecs (core, no
// DDS). A colour frame crosses the drone-workstation Wi-Fi link as JPEG
// (sensor_msgs/CompressedImage); the CLIP server decodes it, the VOXL bridge encodes it.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "components/common/image.h"
#include "components/common/result.h"

namespace sage::codec {

enum class ImageFormat { kJpeg, kPng };

// The codec named by a sensor_msgs/CompressedImage `format` string: "jpeg", "jpg", "png",
// or the image_transport form "rgb8; jpeg compressed bgr8" (case-insensitive). Error for
// anything else (e.g. "compressedDepth", "tiff").
common::Result<ImageFormat> parse_format(std::string_view format);

// Decodes a colour image into rgb8 (grey-scale input is expanded to three channels).
// Errors: unsupported format, empty / truncated / corrupt data (never a crash), or a
// decoded size above max_pixels.
common::Result<common::Image> decode_color(std::string_view format, std::span<const uint8_t> data,
                                           size_t max_pixels = size_t{1} << 26);

// Encodes an rgb8 / bgr8 / mono8 image. quality: JPEG 1..100 (ignored for PNG).
common::Result<std::vector<uint8_t>> encode(const common::Image& img, ImageFormat format,
                                            int quality = 90);

// The CompressedImage format string this project writes for `format` from rgb8 data:
// "rgb8; jpeg compressed bgr8" / "rgb8; png compressed bgr8" (image_transport's convention).
std::string_view format_string(ImageFormat format);

}  // namespace sage::codec
