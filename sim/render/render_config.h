// Configuration and outputs shared by the Embree renderer and the brute-force reference.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/render/image.h"

namespace sage::sim::render {

struct RendererConfig {
  // Threads rendering one image (the calling thread + threads - 1 helpers), 1..64.
  int threads = 2;
  // Square tiles handed to threads, px; a multiple of 4 (rays go in 4x4 packets), 4..256.
  int tile_size_px = 16;
  // true: rtcIntersect16 on 4x4 pixel packets; false: rtcIntersect1 per pixel.
  bool use_ray_packets = true;

  // Depth noise, applied to returns only: z += N(0, sigma), sigma = noise_sigma_m_at_1m * z^2
  // (z in m). 0 disables it. Deterministic for a given per-frame seed (counter-based RNG per
  // pixel), independent of the thread count.
  double noise_sigma_m_at_1m = 0.0;
  // Probability that a valid depth pixel is dropped (reported as no return), [0, 1].
  double dropout_probability = 0.0;

  // Colour shading: brightness = (ambient + (1 - ambient) |cos(normal, ray)|)
  //                              / (1 + attenuation_per_m * range_m), headlight at the camera.
  double ambient = 0.3;                               // [0, 1]
  double attenuation_per_m = 0.06;                    // >= 0, per m of ray length
  std::array<uint8_t, 3> background_rgb = {0, 0, 0};  // pixels with no return
  // Optional albedo per category index (rgb8). Categories without an entry get a stable
  // generated colour; category 0 (structure) uses wall / floor / ceiling colours chosen by
  // the triangle's normal unless an entry is given here.
  std::vector<std::array<uint8_t, 3>> category_rgb;

  // Empty when valid, otherwise one message per problem.
  std::vector<std::string> validate() const;
};

// Depth of one camera for one pose. Both images hold the same returns.
struct DepthImages {
  Image depth_mm;  // 16UC1, optical-frame z in mm (rounded), 0 = no return
  Image depth_m;   // 32FC1, optical-frame z in m, NaN = no return (ROS 32FC1 convention)
};

// Colour-camera outputs, pixel-aligned.
struct ColorImages {
  Image rgb;       // rgb8, shaded category colours, background_rgb = no return
  Image instance;  // 32SC1, instance id of the visible triangle, 0 = structure, -1 = no return
};

struct RigImages {
  DepthImages depth;
  ColorImages color;
};

}  // namespace sage::sim::render
