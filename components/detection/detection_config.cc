// The filter config's declaration, apart from detection.cc: what links the message
// conversions (transport, and with it the operator tools) does not link the YAML loader.
#include "components/common/config.h"
#include "components/detection/detection.h"

namespace sage::detection {

void declare_config(DetectionFilterConfig& c, common::ConfigDeclarer& d) {
  d.name("DetectionFilterConfig");
  d.field("classes", c.classes).non_empty();
  d.field("min_confidence", c.min_confidence).in_range(0.0, 1.0);
  d.field("min_mask_fraction", c.min_mask_fraction).in_range(0.0, 1.0);
}

}  // namespace sage::detection
