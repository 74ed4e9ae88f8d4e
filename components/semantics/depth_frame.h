// One RGB-D observation as the semantic modules see it: a depth image with its camera and
// pose, plus the colour camera whose CLIP patch grid (clip::PatchEmbeddings) annotates it.
// Header-only (links only sage_common and sage_clip's headers), shared by the temporal cache
// and the semantic memory.
//
// Conventions (components/common/frames.h): optical frames x right, y down, z forward;
// pixel (u, v) = (column, row) with integer values at pixel centres. depth_m is the depth
// along the optical axis (the image value), not the ray length. A depth pixel maps to a
// patch by back-projecting it (depth camera), transforming it into the colour optical frame
// (T_color_depth), projecting it (colour camera) and locating the colour pixel in the crop
// grid: the crop rectangle is in pixel-EDGE coordinates (pixel i spans [i, i + 1), as the
// preprocessing of components/clip/preprocess.h), so with x = u_color + 0.5,
//   col = floor((x - crop.x) * cols / crop.width), row likewise; patch index = row * cols + col.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "components/clip/encoder.h"
#include "components/common/frames.h"
#include "components/common/image.h"
#include "components/common/result.h"

namespace sage::semantics {

struct DepthFrame {
  common::Image depth;                // 16UC1 (mm, 0 = no return) or 32FC1 (m, NaN/0/inf = none)
  common::PinholeIntrinsics depth_K;  // of the depth image (same width x height)
  Eigen::Isometry3d T_world_depth = Eigen::Isometry3d::Identity();  // depth optical frame
  common::PinholeIntrinsics color_K;  // of the colour image the patches were computed on
  // Depth optical frame in the colour optical frame (p_color = T_color_depth * p_depth);
  // identity when one camera produced both (aligned depth).
  Eigen::Isometry3d T_color_depth = Eigen::Isometry3d::Identity();

  // Encoding 16UC1 / 32FC1, a valid image of depth_K's size, valid intrinsics, finite and
  // rigid (proper rotation) transforms. Errors name the offending field.
  common::Status validate() const;

  // Depth at pixel (u, v) in metres; nullopt for no return (0, NaN, inf, negative) or a
  // pixel outside the image. Assumes validate() passed.
  std::optional<double> depth_at(uint32_t u, uint32_t v) const;

  // The 3-D point of pixel (u, v) at depth depth_m, in the depth optical / world frame.
  Eigen::Vector3d point_depth(double u, double v, double depth_m) const {
    return depth_K.unproject(u, v, depth_m);
  }
  Eigen::Vector3d point_world(double u, double v, double depth_m) const {
    return T_world_depth * point_depth(u, v, depth_m);
  }
  // Camera centre (origin of the depth optical frame) in the world.
  Eigen::Vector3d origin_world() const { return T_world_depth.translation(); }

  // Index (row * cols + col) of the patch of `patches` that sees the point of depth pixel
  // (u, v) at depth_m; nullopt if it is behind the colour camera, not finite, or outside
  // the crop grid. Assumes check_patches(patches) passed.
  std::optional<uint32_t> pixel_to_patch(double u, double v, double depth_m,
                                         const clip::PatchEmbeddings& patches) const;

  // Whether `patches` can annotate this frame: non-empty grid, sizes consistent (not the
  // per-value unit-norm check of PatchEmbeddings::validate()), source image size ==
  // color_K size, crop non-empty and inside the image.
  common::Status check_patches(const clip::PatchEmbeddings& patches) const;
};

// ---------------------------------------------------------------- implementation

namespace depth_frame_internal {

inline common::Status check_rigid(const Eigen::Isometry3d& T, const char* name) {
  if (!T.matrix().allFinite()) return common::Error{std::string(name) + " is not finite"};
  const Eigen::Matrix3d R = T.linear();
  const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (ortho > 1e-6 || R.determinant() < 0.0) {
    return common::Error{std::string(name) + " rotation is not a proper rotation (|R^T R - I| = " +
                         std::to_string(ortho) + ")"};
  }
  return common::ok_status();
}

}  // namespace depth_frame_internal

inline common::Status DepthFrame::validate() const {
  using common::Encoding;
  using common::Error;
  if (depth.encoding != Encoding::kDepth16UC1 && depth.encoding != Encoding::kDepth32FC1) {
    return Error{"depth frame: encoding '" + std::string(common::to_string(depth.encoding)) +
                 "' is not 16UC1 or 32FC1"};
  }
  if (common::Status s = depth.validate(); !s.ok()) {
    return Error{"depth frame: " + s.error().message};
  }
  if (common::Status s = depth_K.validate(); !s.ok()) {
    return Error{"depth frame: depth_K: " + s.error().message};
  }
  if (static_cast<int64_t>(depth.width) != depth_K.width ||
      static_cast<int64_t>(depth.height) != depth_K.height) {
    return Error{"depth frame: image " + std::to_string(depth.width) + "x" +
                 std::to_string(depth.height) + " != depth_K " + std::to_string(depth_K.width) +
                 "x" + std::to_string(depth_K.height)};
  }
  if (common::Status s = color_K.validate(); !s.ok()) {
    return Error{"depth frame: color_K: " + s.error().message};
  }
  if (common::Status s = depth_frame_internal::check_rigid(T_world_depth, "T_world_depth");
      !s.ok()) {
    return Error{"depth frame: " + s.error().message};
  }
  if (common::Status s = depth_frame_internal::check_rigid(T_color_depth, "T_color_depth");
      !s.ok()) {
    return Error{"depth frame: " + s.error().message};
  }
  return common::ok_status();
}

inline std::optional<double> DepthFrame::depth_at(uint32_t u, uint32_t v) const {
  if (u >= depth.width || v >= depth.height) return std::nullopt;
  double z = 0.0;
  if (depth.encoding == common::Encoding::kDepth16UC1) {
    z = 1e-3 * depth.at<uint16_t>(u, v);
  } else if (depth.encoding == common::Encoding::kDepth32FC1) {
    z = static_cast<double>(depth.at<float>(u, v));
  } else {
    return std::nullopt;
  }
  if (!std::isfinite(z) || z <= 0.0) return std::nullopt;
  return z;
}

inline std::optional<uint32_t> DepthFrame::pixel_to_patch(
    double u, double v, double depth_m, const clip::PatchEmbeddings& patches) const {
  const Eigen::Vector3d p_color = T_color_depth * point_depth(u, v, depth_m);
  const std::optional<Eigen::Vector2d> uv = color_K.project_unbounded(p_color);
  if (!uv || patches.cols == 0 || patches.rows == 0) return std::nullopt;
  const double gx = (uv->x() + 0.5 - static_cast<double>(patches.crop.x)) * patches.cols /
                    static_cast<double>(patches.crop.width);
  const double gy = (uv->y() + 0.5 - static_cast<double>(patches.crop.y)) * patches.rows /
                    static_cast<double>(patches.crop.height);
  // Negated comparisons also reject NaN.
  if (!(gx >= 0.0 && gx < patches.cols && gy >= 0.0 && gy < patches.rows)) return std::nullopt;
  const auto col = static_cast<uint32_t>(gx);
  const auto row = static_cast<uint32_t>(gy);
  return row * patches.cols + col;
}

inline common::Status DepthFrame::check_patches(const clip::PatchEmbeddings& p) const {
  using common::Error;
  if (p.rows == 0 || p.cols == 0 || p.dim == 0) {
    return Error{"patches: empty grid " + std::to_string(p.rows) + "x" + std::to_string(p.cols) +
                 "x" + std::to_string(p.dim)};
  }
  const size_t want = static_cast<size_t>(p.rows) * p.cols * p.dim;
  if (p.patches.size() != want) {
    return Error{"patches: " + std::to_string(p.patches.size()) +
                 " values, rows*cols*dim = " + std::to_string(want)};
  }
  if (static_cast<int64_t>(p.image_width) != color_K.width ||
      static_cast<int64_t>(p.image_height) != color_K.height) {
    return Error{"patches: source image " + std::to_string(p.image_width) + "x" +
                 std::to_string(p.image_height) + " != color_K " + std::to_string(color_K.width) +
                 "x" + std::to_string(color_K.height)};
  }
  const clip::CropRect& c = p.crop;
  const bool finite =
      std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.width) && std::isfinite(c.height);
  if (!finite || !(c.width > 0.0f) || !(c.height > 0.0f) || c.x < 0.0f || c.y < 0.0f ||
      static_cast<double>(c.x) + static_cast<double>(c.width) > p.image_width + 1e-3 ||
      static_cast<double>(c.y) + static_cast<double>(c.height) > p.image_height + 1e-3) {
    return Error{"patches: crop (" + std::to_string(c.x) + ", " + std::to_string(c.y) + ", " +
                 std::to_string(c.width) + "x" + std::to_string(c.height) +
                 ") is empty or outside the " + std::to_string(p.image_width) + "x" +
                 std::to_string(p.image_height) + " image"};
  }
  return common::ok_status();
}

}  // namespace sage::semantics
