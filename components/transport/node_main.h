// The one main scaffold of the project's DDS processes (like PX4's module base): the DDS
// flags (--domain N / --tag T / --dds-config URI, else SAGE_DDS_*), --help, unknown options,
// the configuration flags (--config FILE / --section S / --print-config), the stop signals
// and the exit codes are written here once; a main declares its own flags and what it runs:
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
#include "components/transport/participant.h"

namespace sage::transport {

inline constexpr int kExitOk = 0;
// Bad arguments or a configuration that cannot work (the reason is logged).
inline constexpr int kExitUsage = 2;

struct NodeMainSpec {
  std::string name;             // the process's logger name, e.g. "sage-explorer"
  std::string_view help;        // printed by --help / -h, verbatim
  int usage_exit = kExitUsage;  // the exit code of bad arguments / configuration
};

// Runs a process's main: installs the stop handlers (common::stop_requested()), takes the DDS
// flags out of the arguments (over the SAGE_DDS_* environment), answers --help, hands every
// other argument to `parse` (false = unknown option) and then calls `run`. An exception from
// either (std::invalid_argument for bad input) is logged once and exits with
// spec.usage_exit.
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
