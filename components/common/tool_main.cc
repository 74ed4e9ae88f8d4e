#include "components/common/tool_main.h"

#include <exception>
#include <iostream>
#include <stdexcept>

#include "components/common/log.h"
#include "components/common/stop_signal.h"

namespace sage::common {

int tool_main(std::vector<std::string> args, const MainSpec& spec,
              const std::function<void(std::vector<std::string>&)>& take,
              const std::function<bool(ArgCursor&)>& parse, const std::function<int()>& run) {
  auto log = logger(spec.name);
  try {
    if (spec.stop_handlers) install_stop_handlers();
    if (take) take(args);
    for (ArgCursor a(args); a.next();) {
      if (a.is_help()) {
        std::cout << spec.help;
        return kExitOk;
      }
      if (!parse(a)) a.unknown();
    }
    return run();
  } catch (const std::invalid_argument& e) {
    log->error("{}", e.what());
    return spec.usage_exit;
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return spec.failure_exit;
  }
}

}  // namespace sage::common
