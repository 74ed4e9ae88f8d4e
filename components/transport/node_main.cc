#include "components/transport/node_main.h"

#include <exception>
#include <vector>

#include "components/common/log.h"
#include "components/common/stop_signal.h"

namespace sage::transport {

int node_main(int argc, char** argv, const NodeMainSpec& spec,
              const std::function<bool(common::ArgCursor&)>& parse,
              const std::function<int(const DomainOptions&)>& run) {
  std::vector<std::string> args(argv + 1, argv + argc);
  auto log = common::logger(spec.name);
  try {
    common::install_stop_handlers();
    auto dds = DomainOptions::from_environment();
    dds.consume_flags(args);
    for (common::ArgCursor a(args); a.next();) {
      if (a.is_help()) {
        std::cout << spec.help;
        return kExitOk;
      }
      if (!parse(a)) a.unknown();
    }
    return run(dds);
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return spec.usage_exit;
  }
}

}  // namespace sage::transport
