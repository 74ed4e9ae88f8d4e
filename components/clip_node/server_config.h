// Configuration of sage-clip-server and the encoder it builds (core, no DDS).
//
//   backend: libtorch       # libtorch (real CLIP, TorchScript) | oracle (SIMULATED perception)
//   input: raw              # raw (sensor_msgs/Image) | compressed (sensor_msgs/CompressedImage)
//   vocab_path: ...         # CLIP BPE vocabulary (bpe_simple_vocab_16e6.txt.gz), libtorch only
//   frames: {every_n_frames: 1, rate_hz: 2.0, queue_depth: 2}
//   libtorch: {...}         # LibTorchConfig (components/clip/libtorch_encoder.h)
//   oracle: {...}           # OracleConfig (sim/oracle/oracle_encoder.h)
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>

#include "components/clip/encoder.h"
#include "components/clip/libtorch_encoder.h"
#include "components/clip/serving.h"
#include "components/common/config_fwd.h"
#include "components/common/result.h"
#ifdef SAGE_HAVE_ORACLE
#include "sim/oracle/oracle_encoder.h"
#endif

namespace sage::clip {

struct ClipServerConfig {
  std::string backend = "libtorch";  // "libtorch" | "oracle"
  std::string input = "raw";         // "raw" | "compressed"
  std::string vocab_path;            // path, BPE vocabulary (libtorch backend; required)
  double health_rate_hz = 1.0;       // Hz, ComponentHealth_ on rt/sage/clip/health
  FrameSelectionConfig frames;
  LibTorchConfig libtorch;
#ifdef SAGE_HAVE_ORACLE
  sim::oracle::OracleConfig oracle;
#endif
  // m, body FLU: the colour camera centre, for the oracle's distance falloff (the
  // simulator's EPEE rig: the body origin).
  Eigen::Vector3d oracle_camera_offset_m = Eigen::Vector3d::Zero();
};
void declare_config(ClipServerConfig& c, common::ConfigDeclarer& d);

// The encoder `config.backend` names. Errors: unknown backend, a missing / corrupt model or
// vocabulary file, an oracle requested in a build without the simulator.
common::Result<std::unique_ptr<Encoder>> make_encoder(const ClipServerConfig& config);

}  // namespace sage::clip
