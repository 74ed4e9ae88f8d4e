#include "components/common/image.h"

#include <sstream>

namespace sage::common {

namespace {
struct EncodingName {
  Encoding encoding;
  std::string_view name;
  uint32_t bytes_per_pixel;
  uint32_t channels;
};

constexpr EncodingName kEncodings[] = {
    {Encoding::kMono8, "mono8", 1, 1},         {Encoding::kMono16, "mono16", 2, 1},
    {Encoding::kRgb8, "rgb8", 3, 3},           {Encoding::kBgr8, "bgr8", 3, 3},
    {Encoding::kDepth16UC1, "16UC1", 2, 1},    {Encoding::kDepth32FC1, "32FC1", 4, 1},
    {Encoding::kInstance32SC1, "32SC1", 4, 1},
};

const EncodingName& info(Encoding e) {
  for (const auto& n : kEncodings) {
    if (n.encoding == e) return n;
  }
  assert(false && "invalid Encoding value");
  return kEncodings[0];
}
}  // namespace

std::optional<Encoding> parse_encoding(std::string_view ros_encoding) {
  for (const auto& n : kEncodings) {
    if (n.name == ros_encoding) return n.encoding;
  }
  return std::nullopt;
}

std::string_view to_string(Encoding e) { return info(e).name; }
uint32_t bytes_per_pixel(Encoding e) { return info(e).bytes_per_pixel; }
uint32_t channels(Encoding e) { return info(e).channels; }

Status validate_image(uint32_t width, uint32_t height, uint32_t step, std::string_view encoding,
                      size_t data_size) {
  std::ostringstream s;
  const std::optional<Encoding> e = parse_encoding(encoding);
  if (width == 0 || height == 0) {
    s << "zero-sized image " << width << "x" << height;
  } else if (!e) {
    s << "unknown encoding '" << encoding << "'";
  } else if (const uint64_t min_step = static_cast<uint64_t>(width) * bytes_per_pixel(*e);
             step < min_step) {
    s << "step " << step << " < width*bpp " << min_step;
  } else if (const uint64_t expected = static_cast<uint64_t>(height) * step;
             data_size != expected) {
    s << "data length " << data_size << " != height*step " << expected;
  } else {
    return ok_status();
  }
  return Error{s.str()};
}

Image Image::create(uint32_t width, uint32_t height, Encoding encoding, Time stamp,
                    std::string frame_id) {
  Image img;
  img.stamp = stamp;
  img.frame_id = std::move(frame_id);
  img.width = width;
  img.height = height;
  img.encoding = encoding;
  img.step = width * bytes_per_pixel(encoding);
  img.data.assign(static_cast<size_t>(img.step) * height, 0);
  return img;
}

Status Image::validate() const {
  return validate_image(width, height, step, to_string(encoding), data.size());
}

}  // namespace sage::common
