#include "components/common/bench_report.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>

namespace sage::common {

std::optional<double> BenchResult::ratio() const {
  if (!baseline_value || !std::isfinite(*baseline_value) || !std::isfinite(value)) {
    return std::nullopt;
  }
  if (better == Better::kHigher) {
    if (*baseline_value == 0.0) return std::nullopt;
    return value / *baseline_value;
  }
  if (value == 0.0) return std::nullopt;
  return *baseline_value / value;
}

std::string BenchReport::to_json() const {
  nlohmann::json j;
  j["suite"] = suite_;
  char host[256] = {0};
  gethostname(host, sizeof(host) - 1);
  j["machine"] = {{"host", host}, {"hardware_threads", std::thread::hardware_concurrency()}};
  j["results"] = nlohmann::json::array();
  for (const auto& r : results_) {
    nlohmann::json e;
    e["name"] = r.name;
    e["value"] = r.value;
    e["unit"] = r.unit;
    e["better"] = r.better == Better::kHigher ? "higher" : "lower";
    if (r.baseline_name) {
      e["baseline"] = {{"name", *r.baseline_name},
                       {"value", r.baseline_value ? nlohmann::json(*r.baseline_value)
                                                  : nlohmann::json(nullptr)}};
    } else {
      e["baseline"] = nullptr;
    }
    auto q = r.ratio();
    e["ratio"] = q ? nlohmann::json(*q) : nlohmann::json(nullptr);
    if (!r.note.empty()) e["note"] = r.note;
    j["results"].push_back(std::move(e));
  }
  return j.dump(2);
}

void BenchReport::print_table(std::ostream& os) const {
  auto fmt = [](double v) {
    std::ostringstream s;
    s << std::setprecision(4) << v;
    return s.str();
  };
  size_t wname = 4;
  size_t wbase = 8;
  for (const auto& r : results_) {
    wname = std::max(wname, r.name.size());
    if (r.baseline_name) wbase = std::max(wbase, r.baseline_name->size() + 1 + 10);
  }
  os << "bench suite: " << suite_ << "\n";
  os << std::left << std::setw(static_cast<int>(wname) + 2) << "name" << std::setw(12) << "value"
     << std::setw(10) << "unit" << std::setw(static_cast<int>(wbase) + 2) << "baseline" << std::setw(9) << "ratio"
     << "note\n";
  for (const auto& r : results_) {
    std::string base = "-";
    if (r.baseline_name) {
      base = *r.baseline_name + " " + (r.baseline_value ? fmt(*r.baseline_value) : "n/a");
    }
    auto q = r.ratio();
    os << std::left << std::setw(static_cast<int>(wname) + 2) << r.name << std::setw(12)
       << fmt(r.value) << std::setw(10) << r.unit << std::setw(static_cast<int>(wbase) + 2) << base << std::setw(9)
       << (q ? fmt(*q) + "x" : std::string("-")) << r.note << "\n";
  }
  os << "(ratio > 1: the project beats the baseline measured in the same run)\n";
}

void BenchReport::write_json(const std::string& path) const {
  std::filesystem::path p(path);
  if (p.has_parent_path()) std::filesystem::create_directories(p.parent_path());
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write bench report to " + path);
  f << to_json() << "\n";
  if (!f) throw std::runtime_error("error writing bench report to " + path);
}

}  // namespace sage::common
