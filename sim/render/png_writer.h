// Debug PNG output (libpng).
#pragma once

#include <string>

#include "sim/render/image.h"

namespace sage::sim::render {

// Writes an rgb8 image as 8-bit RGB PNG, or a 16UC1 image as 16-bit grey PNG (values as
// stored, e.g. depth in mm). Returns false and fills *error (if given) on failure.
bool write_png(const std::string& path, const Image& img, std::string* error = nullptr);

// Same, for rgb8 only.
bool write_png_rgb(const std::string& path, const Image& img, std::string* error = nullptr);

// False-colour view of a 32SC1 instance image (one stable colour per id, black = no hit).
Image colorize_instances(const Image& instance32);

}  // namespace sage::sim::render
