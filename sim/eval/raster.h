// A tiny exact rasteriser for the evaluator's top-down pictures: RGB8 canvas, pixel-centre
// sampling (pixel (i, j) covers [i, i+1) x [j, j+1), sampled at (i + 0.5, j + 0.5)), no
// anti-aliasing. Coordinates are pixels (double), x right, y down.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "components/common/result.h"

namespace sage::sim::eval {

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb&) const = default;
};

struct RgbImage {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // row-major, 3 bytes per pixel

  RgbImage() = default;
  RgbImage(int w, int h, Rgb fill);
  Rgb at(int x, int y) const;
  void set(int x, int y, Rgb c);  // ignores pixels outside the image
};

// Viridis-like ramp, t in [0, 1] (clamped): dark purple -> blue -> green -> yellow.
Rgb viridis(double t);

// Filled polygon (even-odd rule; any simple or self-intersecting polygon).
void fill_polygon(RgbImage& img, const std::vector<Eigen::Vector2d>& poly, Rgb color);
// Pixels whose centre is within `radius` of the segment [a, b] (a capsule: thick line with
// round caps). color_at receives the segment parameter s in [0, 1] of the closest point.
void fill_capsule(RgbImage& img, const Eigen::Vector2d& a, const Eigen::Vector2d& b, double radius,
                  const std::function<Rgb(double)>& color_at);
void fill_disc(RgbImage& img, const Eigen::Vector2d& c, double radius, Rgb color);
// Pixels whose centre's distance to the convex polygon `poly` (0 inside) lies in
// [offset - width/2, offset + width/2]: the polygon's outline offset by `offset` (rounded
// corners), drawn `width` thick. offset = 0 strokes the outline itself (outer half only).
void stroke_offset_outline(RgbImage& img, const std::vector<Eigen::Vector2d>& poly, double offset,
                           double width, Rgb color);

// Distance from p to a convex polygon (either orientation); 0 inside.
double distance_to_convex_polygon(const std::vector<Eigen::Vector2d>& poly,
                                  const Eigen::Vector2d& p);

// 8-bit RGB PNG (libpng). Errors name the path.
common::Status write_png(const std::string& path, const RgbImage& img);
common::Result<RgbImage> read_png(const std::string& path);

}  // namespace sage::sim::eval
