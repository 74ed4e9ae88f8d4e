#include "components/common/log.h"

#include <cctype>
#include <cstdlib>
#include <sstream>

#include <spdlog/sinks/stdout_color_sinks.h>

namespace sage::common {
namespace {

// Process-wide logging state: the one stderr sink and the component loggers. Logging is
// the one deliberate piece of global state in the core.
struct Registry {
  std::mutex mu;
  spdlog::sink_ptr stderr_sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  std::map<std::string, std::shared_ptr<spdlog::logger>, std::less<>> loggers;
  bool level_read = false;
  bool level_invalid = false;
  spdlog::level::level_enum level = spdlog::level::info;
};

Registry& registry() {
  static Registry* r = new Registry();  // never destroyed: loggers may run at exit
  return *r;
}

std::shared_ptr<spdlog::logger> configure(std::shared_ptr<spdlog::logger> l,
                                          spdlog::level::level_enum level) {
  l->set_pattern(kLogPattern);
  l->set_level(level);
  l->flush_on(spdlog::level::warn);
  return l;
}

}  // namespace

std::optional<spdlog::level::level_enum> parse_log_level(std::string_view name) {
  std::string n(name);
  for (char& c : n) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (n == "trace") return spdlog::level::trace;
  if (n == "debug") return spdlog::level::debug;
  if (n == "info") return spdlog::level::info;
  if (n == "warn" || n == "warning") return spdlog::level::warn;
  if (n == "error" || n == "err") return spdlog::level::err;
  if (n == "critical") return spdlog::level::critical;
  if (n == "off") return spdlog::level::off;
  return std::nullopt;
}

spdlog::level::level_enum log_level_from_env(bool* invalid) {
  if (invalid) *invalid = false;
  const char* env = std::getenv("SAGE_LOG_LEVEL");
  if (env == nullptr || *env == '\0') return spdlog::level::info;
  if (auto l = parse_log_level(env)) return *l;
  if (invalid) *invalid = true;
  return spdlog::level::info;
}

std::shared_ptr<spdlog::logger> logger(std::string_view component) {
  Registry& r = registry();
  std::shared_ptr<spdlog::logger> created;
  bool warn_invalid = false;
  {
    std::lock_guard<std::mutex> lock(r.mu);
    if (!r.level_read) {
      r.level = log_level_from_env(&r.level_invalid);
      r.level_read = true;
      warn_invalid = r.level_invalid;
    }
    auto it = r.loggers.find(component);
    if (it != r.loggers.end()) return it->second;
    created =
        configure(std::make_shared<spdlog::logger>(std::string(component), r.stderr_sink), r.level);
    r.loggers.emplace(std::string(component), created);
  }
  if (warn_invalid) {
    created->warn(
        "SAGE_LOG_LEVEL='{}' is not one of trace, debug, info, warn, error, "
        "critical, off; using info",
        std::getenv("SAGE_LOG_LEVEL"));
  }
  return created;
}

std::shared_ptr<spdlog::logger> make_logger(std::string_view component,
                                            std::vector<spdlog::sink_ptr> sinks) {
  return configure(
      std::make_shared<spdlog::logger>(std::string(component), sinks.begin(), sinks.end()),
      log_level_from_env());
}

void set_log_level(spdlog::level::level_enum level) {
  Registry& r = registry();
  std::lock_guard<std::mutex> lock(r.mu);
  r.level = level;
  r.level_read = true;
  for (auto& [name, l] : r.loggers) l->set_level(level);
}

// ---------------------------------------------------------------- LogOnce

bool LogOnce::first(std::string_view key) {
  std::lock_guard<std::mutex> lock(mu_);
  if (seen_.find(key) != seen_.end()) return false;
  seen_.emplace(key);
  return true;
}

size_t LogOnce::size() const {
  std::lock_guard<std::mutex> lock(mu_);
  return seen_.size();
}

void LogOnce::reset() {
  std::lock_guard<std::mutex> lock(mu_);
  seen_.clear();
}

// ---------------------------------------------------------------- RejectCounter

RejectCounter::RejectCounter(std::shared_ptr<spdlog::logger> log, std::string what)
    : log_(std::move(log)), what_(std::move(what)) {}

uint64_t RejectCounter::reject(std::string_view reason, std::string_view detail) {
  uint64_t n = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = counts_.find(reason);
    if (it == counts_.end()) it = counts_.emplace(std::string(reason), 0).first;
    n = ++it->second;
    ++total_;
  }
  if (n == 1 && log_) {
    if (detail.empty()) {
      log_->warn("rejected {}: {} (first occurrence; further ones are counted)", what_, reason);
    } else {
      log_->warn("rejected {}: {}: {} (first occurrence; further ones are counted)", what_, reason,
                 detail);
    }
  }
  return n;
}

uint64_t RejectCounter::count(std::string_view reason) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = counts_.find(reason);
  return it == counts_.end() ? 0 : it->second;
}

uint64_t RejectCounter::total() const {
  std::lock_guard<std::mutex> lock(mu_);
  return total_;
}

std::vector<std::pair<std::string, uint64_t>> RejectCounter::snapshot() const {
  std::lock_guard<std::mutex> lock(mu_);
  return {counts_.begin(), counts_.end()};
}

void RejectCounter::log_summary() const {
  auto snap = snapshot();
  if (snap.empty() || !log_) return;
  std::ostringstream s;
  uint64_t total = 0;
  for (size_t i = 0; i < snap.size(); ++i) {
    s << (i ? ", " : "") << snap[i].first << ": " << snap[i].second;
    total += snap[i].second;
  }
  log_->info("rejected {} total {} ({})", what_, total, s.str());
}

}  // namespace sage::common
