#include "components/ftu/sampler.h"

#include "components/common/config.h"

namespace sage::ftu {

void declare_config(SamplerConfig& c, common::ConfigDeclarer& d) {
  d.name("FtuSamplerConfig");
  d.field("candidates", c.candidates).in_range(1, 1000);
  d.field("max_rejections", c.max_rejections).in_range(0, 100000);
  d.field("object_probability", c.object_probability).in_range(0.0, 1.0);
}

}  // namespace sage::ftu
