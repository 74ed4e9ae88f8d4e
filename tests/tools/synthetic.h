// The synthetic streams of the transport tests and the demo: a deterministic
// 16UC1 depth pattern and odometry, keyed by a frame sequence number. Used by
// the publisher to generate and by the subscriber to check content bit-exact.
#pragma once

#include <cstdint>

#include "components/common/image.h"
#include "components/common/odometry.h"

namespace sage::testing {

// Sequence number <-> stamp: 1 s + seq ms (synthetic time, independent of rate).
inline common::Time synthetic_stamp(uint64_t seq) {
  return common::Time::from_nanoseconds(1'000'000'000 + static_cast<int64_t>(seq) * 1'000'000);
}
inline int64_t synthetic_seq(common::Time t) {
  return (t.nanoseconds() - 1'000'000'000) / 1'000'000;
}

inline uint16_t synthetic_depth_mm(uint32_t x, uint32_t y, uint64_t seq) {
  // Spans the full 16-bit range, changes every frame, differs per pixel.
  return static_cast<uint16_t>((x * 7u + y * 13u + static_cast<uint32_t>(seq) * 31u) & 0xffffu);
}

inline common::Image synthetic_depth(uint32_t width, uint32_t height, uint64_t seq) {
  auto img = common::Image::create(width, height, common::Encoding::kDepth16UC1,
                                   synthetic_stamp(seq), "sage_depth_optical");
  for (uint32_t y = 0; y < height; ++y) {
    auto row = img.row<uint16_t>(y);
    for (uint32_t x = 0; x < width; ++x) row[x] = synthetic_depth_mm(x, y, seq);
  }
  return img;
}

// First mismatching pixel index, or -1 when the image is the expected one.
inline int64_t first_depth_mismatch(const common::Image& img, uint64_t seq) {
  for (uint32_t y = 0; y < img.height; ++y) {
    auto row = img.row<uint16_t>(y);
    for (uint32_t x = 0; x < img.width; ++x) {
      if (row[x] != synthetic_depth_mm(x, y, seq)) return static_cast<int64_t>(y) * img.width + x;
    }
  }
  return -1;
}

inline common::Odometry synthetic_odometry(uint64_t seq) {
  common::Odometry o;
  o.stamp = synthetic_stamp(seq);
  o.frame_id = "world";
  o.child_frame_id = "body";
  const double t = static_cast<double>(seq) * 0.01;
  o.T_world_body.position = common::Vec3(t, 0.5 * t, 1.2);
  o.T_world_body.orientation = common::quaternion_from_yaw(0.1 * t);
  o.linear_velocity_body = common::Vec3(1.0, 0.5, 0.0);
  return o;
}

}  // namespace sage::testing
