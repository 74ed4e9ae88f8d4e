// The main scaffold of the project's DDS processes: common::tool_main (--help, unknown
// options, the stop signals, the exit codes) plus the DDS flags (--domain N / --tag T /
// --dds-config URI, else SAGE_DDS_*) and the configuration flags (--config FILE /
// --section S / --print-config); a main declares its own flags and what it runs:
//
//   int main(int argc, char** argv) {
//     ExplorerNodeOptions o;
//     transport::ConfigFlags<ExplorerConfig> config;
//     return transport::node_main(
//         argc, argv, {"sage-explorer", kHelp},
//         [&](common::ArgCursor& a) {
//           if (a.is("--lockstep")) return o.lockstep = true;
//           return config.parse(a);  // false: an unknown option (a clear error)
//         },
//         [&](const transport::DomainOptions& dds) {
//           o.config = config.load(o.config);
//           if (config.print(o.config)) return transport::kExitOk;
//           return run_explorer_node(o, dds);
//         });
//   }
#pragma once

#include <functional>
#include <iostream>
#include <stdexcept>
#include <string>
#include <string_view>

#include "components/common/args.h"
#include "components/common/config.h"
#include "components/common/tool_main.h"
#include "components/transport/participant.h"

namespace sage::transport {

using common::kExitFailure;
using common::kExitOk;
using common::kExitUsage;
using NodeMainSpec = common::MainSpec;

// common::tool_main (stop handlers, --help, the flag loop, exit codes) with the DDS flags
// taken out of the arguments first (over the SAGE_DDS_* environment) and handed to `run`.
int node_main(int argc, char** argv, const NodeMainSpec& spec,
              const std::function<bool(common::ArgCursor&)>& parse,
              const std::function<int(const DomainOptions&)>& run);

// --config FILE (YAML; unknown keys are errors), --section S (the key holding the config;
// default: the whole file), --print-config (print the configuration with units and exit).
template <class Config>
class ConfigFlags {
 public:
  // Consumes the current flag when it is one of the three; false otherwise.
  bool parse(common::ArgCursor& a) {
    if (a.is("--config")) {
      file_ = a.value();
    } else if (a.is("--section")) {
      section_ = a.value();
    } else if (a.is("--print-config")) {
      print_ = true;
    } else {
      return false;
    }
    return true;
  }
  bool has_file() const { return !file_.empty(); }
  // The file's configuration when --config was given, else `defaults`. Throws
  // std::invalid_argument with the loader's message (file, key path, range).
  Config load(const Config& defaults) const {
    if (file_.empty()) {
      if (!section_.empty()) throw std::invalid_argument("--section needs --config");
      return defaults;
    }
    auto c = common::load_config_file<Config>(file_, section_);
    if (!c.ok()) throw std::invalid_argument(c.error().message);
    return *c;
  }
  // With --print-config: prints `c` with units and returns true (the main exits 0).
  bool print(const Config& c) const {
    if (print_) std::cout << common::describe_config(c) << "\n";
    return print_;
  }

 private:
  std::string file_, section_;
  bool print_ = false;
};

}  // namespace sage::transport
