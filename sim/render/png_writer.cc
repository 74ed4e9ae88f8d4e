#include "sim/render/png_writer.h"

#include <cstdio>
#include <memory>
#include <stdexcept>
#include <utility>
#include <vector>

#include <png.h>

namespace sage::sim::render {

namespace {

bool fail(std::string* error, const std::string& message) {
  if (error != nullptr) *error = message;
  return false;
}

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

// The libpng part, kept free of objects with destructors because of its setjmp error path.
bool write_rows(std::FILE* file, int width, int height, int bit_depth, int color_type,
                png_bytep* rows) {
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  if (png == nullptr) return false;
  png_infop info = png_create_info_struct(png);
  if (info == nullptr) {
    png_destroy_write_struct(&png, nullptr);
    return false;
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, file);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height),
               bit_depth, color_type, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

}  // namespace

bool write_png(const std::string& path, const Image& img, std::string* error) {
  int color_type = 0;
  int bit_depth = 0;
  if (img.encoding == "rgb8") {
    color_type = PNG_COLOR_TYPE_RGB;
    bit_depth = 8;
  } else if (img.encoding == "16UC1") {
    color_type = PNG_COLOR_TYPE_GRAY;
    bit_depth = 16;
  } else {
    return fail(error, "write_png: unsupported encoding '" + img.encoding + "'");
  }
  if (img.width <= 0 || img.height <= 0 ||
      img.data.size() < static_cast<std::size_t>(img.step) * static_cast<std::size_t>(img.height)) {
    return fail(error, "write_png: malformed image");
  }
  std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "wb"));
  if (!file) return fail(error, "write_png: cannot open '" + path + "'");

  std::vector<std::vector<uint8_t>> rows(static_cast<std::size_t>(img.height));
  const std::size_t row_bytes = static_cast<std::size_t>(img.width) * (bit_depth == 16 ? 2 : 3);
  for (int v = 0; v < img.height; ++v) {
    const uint8_t* src = img.data.data() + static_cast<std::size_t>(v) * img.step;
    auto& row = rows[static_cast<std::size_t>(v)];
    row.assign(src, src + row_bytes);
    if (bit_depth == 16) {  // PNG stores 16-bit samples big-endian.
      for (std::size_t i = 0; i + 1 < row.size(); i += 2) std::swap(row[i], row[i + 1]);
    }
  }
  std::vector<png_bytep> row_ptrs;
  for (auto& r : rows) row_ptrs.push_back(r.data());
  if (!write_rows(file.get(), img.width, img.height, bit_depth, color_type, row_ptrs.data())) {
    return fail(error, "write_png: libpng error while writing '" + path + "'");
  }
  return true;
}

bool write_png_rgb(const std::string& path, const Image& img, std::string* error) {
  if (img.encoding != "rgb8") return fail(error, "write_png_rgb: image is not rgb8");
  return write_png(path, img, error);
}

Image colorize_instances(const Image& instance32) {
  if (instance32.encoding != "32SC1") {
    throw std::invalid_argument("colorize_instances needs a 32SC1 image");
  }
  Image out = make_image(instance32.width, instance32.height, "rgb8");
  for (int v = 0; v < instance32.height; ++v) {
    for (int u = 0; u < instance32.width; ++u) {
      const int32_t id = instance32.at<int32_t>(u, v);
      uint8_t* p = out.data.data() + static_cast<std::size_t>(v) * out.step +
                   static_cast<std::size_t>(u) * 3;
      if (id < 0) {
        p[0] = p[1] = p[2] = 0;
        continue;
      }
      uint32_t h = static_cast<uint32_t>(id) * 2654435761U + 0x9E3779B9U;
      h ^= h >> 15;
      h *= 2246822519U;
      h ^= h >> 13;
      p[0] = static_cast<uint8_t>(64 + (h & 0xBF));
      p[1] = static_cast<uint8_t>(64 + ((h >> 8) & 0xBF));
      p[2] = static_cast<uint8_t>(64 + ((h >> 16) & 0xBF));
    }
  }
  return out;
}

}  // namespace sage::sim::render
