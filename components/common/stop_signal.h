// SIGINT / SIGTERM for the project's processes, written once: install the handlers, then poll
// stop_requested() in the loop (a handler only sets an atomic flag; everything else happens
// in the loop, outside the signal).
#pragma once

#include <atomic>

namespace sage::common {

// Installs the SIGINT and SIGTERM handlers (idempotent).
void install_stop_handlers();
// True once SIGINT or SIGTERM arrived (or request_stop() was called).
bool stop_requested();
// Asks the process to stop, as a signal would (e.g. a node that cannot go on).
void request_stop();
// The flag itself, for code that waits on an atomic (e.g. voxl::run_fake_voxl).
const std::atomic<bool>& stop_flag();

}  // namespace sage::common
