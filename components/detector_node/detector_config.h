// Configuration of sage-detector and the detector it builds (no DDS).
//
//   backend: oracle          # oracle (SIMULATED perception); a real model adds its name here
//   frames: {every_n_frames: 1, rate_hz: 0.0, queue_depth: 2}
//   oracle: {...}            # OracleDetectorConfig (sim/oracle/oracle_detector.h)
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>

#include "components/clip/serving.h"
#include "components/common/config_fwd.h"
#include "components/common/result.h"
#include "components/detection/detection.h"
#ifdef SAGE_HAVE_ORACLE
#include "sim/oracle/oracle_detector.h"
#endif

namespace sage::detection {

struct DetectorServerConfig {
  std::string backend = "oracle";  // "oracle" (the only backend built here; no model is downloaded)
  double health_rate_hz = 1.0;     // Hz, ComponentHealth_ on rt/sage/detector/health
  // Which colour frames are detected: every frame by default (the simulator's colour rate).
  clip::FrameSelectionConfig frames = [] {
    clip::FrameSelectionConfig f;
    f.rate_hz = 0.0;
    return f;
  }();
#ifdef SAGE_HAVE_ORACLE
  sim::oracle::OracleDetectorConfig oracle;
#endif
  // m, body FLU: the colour camera centre, for the oracle's distance model (the
  // simulator's rig: the body origin).
  Eigen::Vector3d oracle_camera_offset_m = Eigen::Vector3d::Zero();
};
void declare_config(DetectorServerConfig& c, common::ConfigDeclarer& d);

// The detector `config.backend` names. Errors: an unknown backend, an oracle requested in a
// build without the simulator, an oracle config the category table cannot resolve.
common::Result<std::unique_ptr<Detector>> make_detector(const DetectorServerConfig& config);

}  // namespace sage::detection
