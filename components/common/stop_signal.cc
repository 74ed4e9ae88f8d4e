#include "components/common/stop_signal.h"

#include <atomic>
#include <csignal>

namespace sage::common {
namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop.store(true); }
}  // namespace

void install_stop_handlers() {
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
}

bool stop_requested() { return g_stop.load(); }

void request_stop() { g_stop.store(true); }

const std::atomic<bool>& stop_flag() { return g_stop; }

}  // namespace sage::common
