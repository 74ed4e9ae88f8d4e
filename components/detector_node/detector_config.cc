#include "components/detector_node/detector_config.h"

#include "components/common/config.h"

namespace sage::detection {

void declare_config(DetectorServerConfig& c, common::ConfigDeclarer& d) {
  d.name("DetectorServerConfig");
  d.field("backend", c.backend).one_of({"oracle"});
  d.field("health_rate_hz", c.health_rate_hz, "Hz").in_range(0.01, 100.0);
  d.nested("frames", c.frames);
#ifdef SAGE_HAVE_ORACLE
  d.nested("oracle", c.oracle);
#endif
  d.field("oracle_camera_offset_m", c.oracle_camera_offset_m, "m");
}

common::Result<std::unique_ptr<Detector>> make_detector(const DetectorServerConfig& config) {
  if (auto s = common::validate(config); !s.ok()) return s.error();
  if (config.backend == "oracle") {
#ifdef SAGE_HAVE_ORACLE
    auto d =
        sim::oracle::OracleDetector::create(config.oracle, sim::CategoryTable::default_table());
    if (!d.ok()) return d.error();
    return std::unique_ptr<Detector>(std::move(*d));
#else
    return common::Error{"the oracle detector needs the simulator (a build with SAGE_BUILD_SIM)"};
#endif
  }
  return common::Error{"unknown detector backend '" + config.backend + "'"};
}

}  // namespace sage::detection
