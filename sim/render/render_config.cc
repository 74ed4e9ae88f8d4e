#include "sim/render/render_config.h"

#include <cmath>

namespace sage::sim::render {

std::vector<std::string> RendererConfig::validate() const {
  std::vector<std::string> errors;
  if (threads < 1 || threads > 64) errors.push_back("threads must be in [1, 64]");
  if (tile_size_px < 4 || tile_size_px > 256 || tile_size_px % 4 != 0) {
    errors.push_back("tile_size_px must be a multiple of 4 in [4, 256]");
  }
  if (!(noise_sigma_m_at_1m >= 0.0) || !std::isfinite(noise_sigma_m_at_1m)) {
    errors.push_back("noise_sigma_m_at_1m must be finite and >= 0");
  }
  if (!(dropout_probability >= 0.0 && dropout_probability <= 1.0)) {
    errors.push_back("dropout_probability must be in [0, 1]");
  }
  if (!(ambient >= 0.0 && ambient <= 1.0)) errors.push_back("ambient must be in [0, 1]");
  if (!(attenuation_per_m >= 0.0) || !std::isfinite(attenuation_per_m)) {
    errors.push_back("attenuation_per_m must be finite and >= 0");
  }
  return errors;
}

}  // namespace sage::sim::render
