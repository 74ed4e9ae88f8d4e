// The declaring side of typed configs (components/common/config.h): what a header that
// declares a config struct and its `void declare_config(T&, common::ConfigDeclarer&)` needs,
// without the YAML loader and the declarer's templates. The .cc that defines declare_config()
// and code that loads, validates or prints configs include config.h.
#pragma once

namespace sage::common {
class ConfigDeclarer;
}  // namespace sage::common
