// sage-view (also `./sage view`): the live console and a Foxglove WebSocket server on one port
// (view_node.h, docs/viewer.md).
#include <chrono>
#include <iostream>
#include <string>

#include "components/common/log.h"
#include "components/common/stop_signal.h"
#include "components/transport/node_main.h"
#include "components/view_node/view_node.h"

namespace {

constexpr const char* kHelp = R"(usage: sage-view [--port P] [--bind ADDR]
Serves the SAGE console (a page with the 3-D map, the trajectory, frontiers and object boxes,
the camera, the mission status, found objects with their pictures and a query box) and speaks
the Foxglove WebSocket protocol (foxglove.websocket.v1) on one port: open
http://ADDR:P/ in a browser, or connect the Foxglove app / Lichtblick to ws://ADDR:P (every
topic decoded from its ros2msg schema). Nothing is fetched from the internet: three.js comes
from Debian's libjs-three through the same server.
  --port P      TCP port (default 8765; 0 = any free port, printed)
  --bind ADDR   address to listen on (default 127.0.0.1, this machine only; 0.0.0.0 opens it
                to the network: anyone who reaches it can add queries to the mission)
  --domain/--tag/--dds-config   DDS settings (else SAGE_DDS_* environment)
)";

}  // namespace

int main(int argc, char** argv) {
  using namespace sage;  // NOLINT: a short main
  view::ViewNodeOptions o;
  return transport::node_main(
      argc, argv, {"sage-view", kHelp},
      [&](common::ArgCursor& a) {
        if (a.is("--port")) {
          const int p = std::stoi(a.value());
          if (p < 0 || p > 65535) throw std::invalid_argument("--port must be in 0..65535");
          o.port = static_cast<uint16_t>(p);
        } else if (a.is("--bind")) {
          o.bind = a.value();
        } else {
          return false;
        }
        return true;
      },
      [&](const transport::DomainOptions& dds) {
        auto log = common::logger("sage-view");
        transport::Participant p(dds);
        view::ViewNode node(p, o, log);
        log->info("console: http://{}:{}/  (Foxglove: ws://{}:{})", o.bind, node.port(), o.bind,
                  node.port());
        while (!common::stop_requested()) node.spin_once(std::chrono::milliseconds(100));
        return transport::kExitOk;
      });
}
