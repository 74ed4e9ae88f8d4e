// Side information that only a simulator has, for the simulation oracles (SIMULATED
// perception: sim/oracle). Real encoders and detectors ignore it.
#pragma once

#include <optional>

#include <Eigen/Core>

#include "components/common/image.h"

namespace sage::common {

struct SimulatedPerception {
  const Image* instance = nullptr;                   // 32SC1, pixel-aligned with the colour frame
  std::optional<Eigen::Vector3d> camera_position_m;  // world ENU, colour camera centre
};

}  // namespace sage::common
