#include "sim/core/images.h"

#include <algorithm>
#include <cstring>

namespace sage::sim {

common::PinholeIntrinsics intrinsics(const render::PinholeCamera& c) {
  return {c.width, c.height, c.fx, c.fy, c.cx, c.cy};
}

common::Image to_common_image(const render::Image& in, common::Encoding e, common::Time stamp) {
  common::Image img = common::Image::create(static_cast<uint32_t>(in.width),
                                            static_cast<uint32_t>(in.height), e, stamp);
  const size_t row = std::min(static_cast<size_t>(img.step), static_cast<size_t>(in.step));
  for (int v = 0; v < in.height; ++v) {
    std::memcpy(img.row_bytes(static_cast<uint32_t>(v)).data(),
                in.data.data() + static_cast<size_t>(v) * static_cast<size_t>(in.step), row);
  }
  return img;
}

}  // namespace sage::sim
