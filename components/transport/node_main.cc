#include "components/transport/node_main.h"

#include <vector>

namespace sage::transport {

int node_main(int argc, char** argv, const NodeMainSpec& spec,
              const std::function<bool(common::ArgCursor&)>& parse,
              const std::function<int(const DomainOptions&)>& run) {
  DomainOptions dds;
  return common::tool_main(
      std::vector<std::string>(argv + 1, argv + argc), spec,
      [&](std::vector<std::string>& args) {
        dds = DomainOptions::from_environment();
        dds.consume_flags(args);
      },
      parse, [&] { return run(dds); });
}

}  // namespace sage::transport
