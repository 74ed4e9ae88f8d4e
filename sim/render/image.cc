#include "sim/render/image.h"

#include <stdexcept>

namespace sage::sim::render {

int bytes_per_pixel(const std::string& encoding) {
  if (encoding == "16UC1") return 2;
  if (encoding == "32FC1" || encoding == "32SC1") return 4;
  if (encoding == "rgb8") return 3;
  return 0;
}

void reshape_image(Image* img, int width, int height, const std::string& encoding) {
  const int bpp = bytes_per_pixel(encoding);
  if (bpp == 0) throw std::invalid_argument("unsupported image encoding '" + encoding + "'");
  if (width <= 0 || height <= 0) throw std::invalid_argument("image size must be > 0");
  img->width = width;
  img->height = height;
  img->step = width * bpp;
  img->encoding = encoding;
  img->data.resize(static_cast<std::size_t>(img->step) * static_cast<std::size_t>(height));
}

Image make_image(int width, int height, const std::string& encoding) {
  Image img;
  reshape_image(&img, width, height, encoding);
  return img;
}

Image to_instance16(const Image& instance32) {
  if (instance32.encoding != "32SC1") throw std::invalid_argument("to_instance16 needs 32SC1");
  Image out = make_image(instance32.width, instance32.height, "16UC1");
  for (int v = 0; v < instance32.height; ++v) {
    for (int u = 0; u < instance32.width; ++u) {
      const int32_t id = instance32.at<int32_t>(u, v);
      if (id == kNoHitInstance) {
        out.set<uint16_t>(u, v, kNoHitInstance16);
      } else if (id < 0 || id >= kNoHitInstance16) {
        throw std::out_of_range("instance id " + std::to_string(id) + " does not fit 16UC1");
      } else {
        out.set<uint16_t>(u, v, static_cast<uint16_t>(id));
      }
    }
  }
  return out;
}

}  // namespace sage::sim::render
