#include "sim/eval/raster.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>

#include <png.h>

namespace sage::sim::eval {
namespace {

uint8_t to_u8(double v) { return static_cast<uint8_t>(std::clamp(std::lround(v), 0L, 255L)); }

// Pixel index range whose centres lie in [lo, hi] (clamped to [0, n)).
std::pair<int, int> centre_range(double lo, double hi, int n) {
  const int a = std::max(0, static_cast<int>(std::ceil(lo - 0.5)));
  const int b = std::min(n - 1, static_cast<int>(std::floor(hi - 0.5)));
  return {a, b};
}

double distance_to_segment(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                           const Eigen::Vector2d& b, double* s_out) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double s = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  if (s_out != nullptr) *s_out = s;
  return (p - (a + s * ab)).norm();
}

}  // namespace

RgbImage::RgbImage(int w, int h, Rgb fill)
    : width(w), height(h), rgb(static_cast<size_t>(w) * static_cast<size_t>(h) * 3) {
  for (size_t i = 0; i < rgb.size(); i += 3) {
    rgb[i] = fill.r;
    rgb[i + 1] = fill.g;
    rgb[i + 2] = fill.b;
  }
}

Rgb RgbImage::at(int x, int y) const {
  const size_t i =
      (static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)) * 3;
  return {rgb[i], rgb[i + 1], rgb[i + 2]};
}

void RgbImage::set(int x, int y, Rgb c) {
  if (x < 0 || y < 0 || x >= width || y >= height) return;
  const size_t i =
      (static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x)) * 3;
  rgb[i] = c.r;
  rgb[i + 1] = c.g;
  rgb[i + 2] = c.b;
}

Rgb viridis(double t) {
  // Key colours of matplotlib's viridis at t = 0, 1/8, ..., 1.
  static constexpr double kKeys[9][3] = {{68, 1, 84},    {71, 44, 122},  {59, 81, 139},
                                         {44, 113, 142}, {33, 144, 141}, {39, 173, 129},
                                         {92, 200, 99},  {170, 220, 50}, {253, 231, 37}};
  t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0);
  const double x = t * 8.0;
  const int i = std::min(7, static_cast<int>(std::floor(x)));
  const double f = x - i;
  auto mix = [&](int c) { return kKeys[i][c] + f * (kKeys[i + 1][c] - kKeys[i][c]); };
  return {to_u8(mix(0)), to_u8(mix(1)), to_u8(mix(2))};
}

void fill_polygon(RgbImage& img, const std::vector<Eigen::Vector2d>& poly, Rgb color) {
  if (poly.size() < 3) return;
  double ymin = poly[0].y(), ymax = poly[0].y();
  for (const Eigen::Vector2d& p : poly) {
    ymin = std::min(ymin, p.y());
    ymax = std::max(ymax, p.y());
  }
  const auto [j0, j1] = centre_range(ymin, ymax, img.height);
  std::vector<double> xs;
  for (int j = j0; j <= j1; ++j) {
    const double y = j + 0.5;
    xs.clear();
    for (size_t k = 0; k < poly.size(); ++k) {
      const Eigen::Vector2d& a = poly[k];
      const Eigen::Vector2d& b = poly[(k + 1) % poly.size()];
      // Half-open rule: an edge covers y in [min, max).
      if ((a.y() <= y && y < b.y()) || (b.y() <= y && y < a.y())) {
        xs.push_back(a.x() + (y - a.y()) * (b.x() - a.x()) / (b.y() - a.y()));
      }
    }
    std::sort(xs.begin(), xs.end());
    for (size_t k = 0; k + 1 < xs.size(); k += 2) {
      const auto [i0, i1] = centre_range(xs[k], xs[k + 1], img.width);
      for (int i = i0; i <= i1; ++i) img.set(i, j, color);
    }
  }
}

void fill_capsule(RgbImage& img, const Eigen::Vector2d& a, const Eigen::Vector2d& b, double radius,
                  const std::function<Rgb(double)>& color_at) {
  const Eigen::Vector2d lo = a.cwiseMin(b).array() - radius, hi = a.cwiseMax(b).array() + radius;
  const auto [i0, i1] = centre_range(lo.x(), hi.x(), img.width);
  const auto [j0, j1] = centre_range(lo.y(), hi.y(), img.height);
  for (int j = j0; j <= j1; ++j) {
    for (int i = i0; i <= i1; ++i) {
      double s = 0.0;
      if (distance_to_segment({i + 0.5, j + 0.5}, a, b, &s) <= radius) img.set(i, j, color_at(s));
    }
  }
}

void fill_disc(RgbImage& img, const Eigen::Vector2d& c, double radius, Rgb color) {
  fill_capsule(img, c, c, radius, [color](double) { return color; });
}

double distance_to_convex_polygon(const std::vector<Eigen::Vector2d>& poly,
                                  const Eigen::Vector2d& p) {
  if (poly.empty()) return 0.0;
  if (poly.size() == 1) return (p - poly[0]).norm();
  double area2 = 0.0;
  for (size_t k = 0; k < poly.size(); ++k) {
    const Eigen::Vector2d& a = poly[k];
    const Eigen::Vector2d& b = poly[(k + 1) % poly.size()];
    area2 += a.x() * b.y() - b.x() * a.y();
  }
  const double orient = area2 >= 0.0 ? 1.0 : -1.0;
  bool inside = poly.size() >= 3;
  double d = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < poly.size(); ++k) {
    const Eigen::Vector2d& a = poly[k];
    const Eigen::Vector2d& b = poly[(k + 1) % poly.size()];
    const Eigen::Vector2d ab = b - a, ap = p - a;
    if (orient * (ab.x() * ap.y() - ab.y() * ap.x()) < 0.0) inside = false;
    d = std::min(d, distance_to_segment(p, a, b, nullptr));
  }
  return inside ? 0.0 : d;
}

void stroke_offset_outline(RgbImage& img, const std::vector<Eigen::Vector2d>& poly, double offset,
                           double width, Rgb color) {
  if (poly.empty()) return;
  Eigen::Vector2d lo = poly[0], hi = poly[0];
  for (const Eigen::Vector2d& p : poly) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double reach = offset + 0.5 * width;
  const auto [i0, i1] = centre_range(lo.x() - reach, hi.x() + reach, img.width);
  const auto [j0, j1] = centre_range(lo.y() - reach, hi.y() + reach, img.height);
  for (int j = j0; j <= j1; ++j) {
    for (int i = i0; i <= i1; ++i) {
      const double d = distance_to_convex_polygon(poly, {i + 0.5, j + 0.5});
      if (std::abs(d - offset) <= 0.5 * width && (offset > 0.0 || d > 0.0)) img.set(i, j, color);
    }
  }
}

common::Status write_png(const std::string& path, const RgbImage& img) {
  if (img.width <= 0 || img.height <= 0 ||
      img.rgb.size() != static_cast<size_t>(img.width) * static_cast<size_t>(img.height) * 3) {
    return common::Error{"write_png: invalid image for " + path};
  }
  std::error_code ec;
  const std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path(), ec);
  png_image image;
  std::memset(&image, 0, sizeof(image));
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(img.width);
  image.height = static_cast<png_uint_32>(img.height);
  image.format = PNG_FORMAT_RGB;
  if (png_image_write_to_file(&image, path.c_str(), 0, img.rgb.data(), img.width * 3, nullptr) ==
      0) {
    const std::string msg = image.message;
    png_image_free(&image);
    return common::Error{"write_png: " + path + ": " + msg};
  }
  return common::ok_status();
}

common::Result<RgbImage> read_png(const std::string& path) {
  png_image image;
  std::memset(&image, 0, sizeof(image));
  image.version = PNG_IMAGE_VERSION;
  if (png_image_begin_read_from_file(&image, path.c_str()) == 0) {
    return common::Error{"read_png: " + path + ": " + image.message};
  }
  image.format = PNG_FORMAT_RGB;
  RgbImage img;
  img.width = static_cast<int>(image.width);
  img.height = static_cast<int>(image.height);
  img.rgb.resize(static_cast<size_t>(img.width) * static_cast<size_t>(img.height) * 3);
  if (png_image_finish_read(&image, nullptr, img.rgb.data(), 0, nullptr) == 0) {
    const std::string msg = image.message;
    png_image_free(&image);
    return common::Error{"read_png: " + path + ": " + msg};
  }
  return img;
}

}  // namespace sage::sim::eval
