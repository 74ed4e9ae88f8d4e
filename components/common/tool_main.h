// The one main scaffold of the project's executables (like PX4's module base): --help, the
// flag loop, unknown options, the stop signals and the exit codes are written here once; a
// main declares its flags and what it runs. The DDS processes use transport::node_main,
// which is this plus the DDS flags (--domain / --tag / --dds-config).
//
//   int main(int argc, char** argv) {
//     Options o;
//     return common::tool_main(
//         argc, argv, {"sage-fake-voxl", kHelp},
//         [&](common::ArgCursor& a) {
//           if (a.is("--scene")) return o.scene = a.value(), true;
//           return false;  // an unknown option (a clear error)
//         },
//         [&] { return run(o); });
//   }
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "components/common/args.h"

namespace sage::common {

inline constexpr int kExitOk = 0;
// A request that failed (a command-line tool: no explorer listening, no sample in time).
inline constexpr int kExitFailure = 1;
// Bad arguments or a configuration that cannot work (the reason is logged).
inline constexpr int kExitUsage = 2;

struct MainSpec {
  std::string name;             // the process's logger name, e.g. "sage-explorer"
  std::string_view help;        // printed by --help / -h, verbatim
  int usage_exit = kExitUsage;  // the exit code of bad arguments (std::invalid_argument)
  // The exit code of any other exception. A node that throws before it runs could not
  // start with what it was given (a missing model, a domain that cannot be created): a
  // usage error by default; command-line tools set kExitFailure.
  int failure_exit = kExitUsage;
  // SIGINT / SIGTERM set stop_requested() for the main's loop to end cleanly. false keeps
  // the signals' default action: a supervisor (sage-eval) whose ProcessGroup kills its
  // children and dies with the signal.
  bool stop_handlers = true;
};

// Runs a main: installs the stop handlers (stop_requested(); unless spec.stop_handlers is
// false), lets `take` remove the flags
// that belong to a layer above (transport::node_main: the DDS flags), answers --help, hands
// every other argument to `parse` (false = unknown option) and then returns `run()`. An
// exception from any of them is logged once and exits with spec.usage_exit
// (std::invalid_argument: bad input) or spec.failure_exit (anything else).
int tool_main(std::vector<std::string> args, const MainSpec& spec,
              const std::function<void(std::vector<std::string>&)>& take,
              const std::function<bool(ArgCursor&)>& parse, const std::function<int()>& run);

inline int tool_main(int argc, char** argv, const MainSpec& spec,
                     const std::function<bool(ArgCursor&)>& parse,
                     const std::function<int()>& run) {
  return tool_main(std::vector<std::string>(argv + 1, argv + argc), spec, {}, parse, run);
}

}  // namespace sage::common
