// The renderer's camera and image types as the project's common ones (sim/render has no
// dependency on components/common): written once for the simulator node, the depth tour
// and the benches.
#pragma once

#include "components/common/frames.h"
#include "components/common/image.h"
#include "components/common/time.h"
#include "sim/render/camera.h"
#include "sim/render/image.h"

namespace sage::sim {

common::PinholeIntrinsics intrinsics(const render::PinholeCamera& c);

// A copy of `in` (rows of width x pixel size bytes) as a common::Image of encoding `e`, which
// must have in's pixel size.
common::Image to_common_image(const render::Image& in, common::Encoding e,
                              common::Time stamp = common::Time());

}  // namespace sage::sim
