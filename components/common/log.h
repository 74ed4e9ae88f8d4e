// Logging: one library (spdlog), loggers tagged by component, one pattern, to stderr.
//
//   auto log = sage::common::logger("mapping");
//   log->info("integrated {} frames in {:.1f} ms", n, ms);
//   -> [12:03:04.125] [mapping] [info] integrated 12 frames in 3.4 ms
//
// Level from the environment variable SAGE_LOG_LEVEL (trace, debug, info, warn, error,
// critical, off; default info), read when the first logger is created.
//
// Bad input gets one clear log line and a counter; the process keeps running:
//   RejectCounter rejects_(log, "depth image");
//   if (Status s = validate_image(...); !s.ok()) {
//     rejects_.reject("invalid", s.error().message);
//     return;
//   }
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <spdlog/spdlog.h>

namespace sage::common {

// The shared pattern: "[%H:%M:%S.%e] [component] [level] message".
inline constexpr const char* kLogPattern = "[%H:%M:%S.%e] [%n] [%^%l%$] %v";

// The logger for `component` (created on first use, shared afterwards; thread-safe). All
// component loggers write to one stderr sink.
std::shared_ptr<spdlog::logger> logger(std::string_view component);

// A logger with the SAGE pattern and level writing to `sinks` (not registered; for tests
// and tools that capture output, e.g. with spdlog::sinks::ostream_sink_mt).
std::shared_ptr<spdlog::logger> make_logger(std::string_view component,
                                            std::vector<spdlog::sink_ptr> sinks);

// "trace", "debug", "info", "warn"/"warning", "error"/"err", "critical", "off"
// (case-insensitive); nullopt otherwise.
std::optional<spdlog::level::level_enum> parse_log_level(std::string_view name);
// The level from SAGE_LOG_LEVEL, info if unset. An unparsable value gives info and
// `*invalid` (if given) is set to true.
spdlog::level::level_enum log_level_from_env(bool* invalid = nullptr);
// Changes the level of every logger created by logger() and of later ones.
void set_log_level(spdlog::level::level_enum level);

// Remembers keys; first(key) is true exactly once per key. Thread-safe.
//   if (once_.first("no camera_info")) log->warn("no camera_info yet; dropping depth");
class LogOnce {
 public:
  bool first(std::string_view key);
  size_t size() const;
  void reset();

 private:
  mutable std::mutex mu_;
  std::set<std::string, std::less<>> seen_;
};

// Named counters of rejected inputs. The first rejection for each reason logs one warning
// (with the detail of that occurrence); later ones are only counted. Thread-safe.
class RejectCounter {
 public:
  // `what` names the input in log lines, e.g. "depth image".
  RejectCounter(std::shared_ptr<spdlog::logger> log, std::string what);

  // Counts one rejection; returns the new count for `reason`. `reason` should be a short
  // stable category ("bad encoding"); `detail` the specific message.
  uint64_t reject(std::string_view reason, std::string_view detail = {});

  uint64_t count(std::string_view reason) const;
  uint64_t total() const;
  // (reason, count), sorted by reason.
  std::vector<std::pair<std::string, uint64_t>> snapshot() const;
  // Logs one info line with every count (e.g. at shutdown); nothing if there are none.
  void log_summary() const;

 private:
  std::shared_ptr<spdlog::logger> log_;
  std::string what_;
  mutable std::mutex mu_;
  std::map<std::string, uint64_t, std::less<>> counts_;
  uint64_t total_ = 0;
};

}  // namespace sage::common
