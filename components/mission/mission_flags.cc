#include "components/mission/mission_flags.h"

#include <charconv>
#include <stdexcept>

namespace sage::mission {

namespace {

// Shortest text that reads back as the same double.
std::string exact(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

}  // namespace

bool parse_mission_option(common::ArgCursor& a, MissionRequest& r) {
  if (a.is("--keep-out")) {
    auto b = parse_task_box(a.value());
    if (!b.ok()) throw std::invalid_argument("--keep-out: " + b.error().message);
    r.keep_out.push_back(*b);
  } else if (a.is("--budget-s")) {
    r.time_budget_s = std::stod(a.value());
  } else if (a.is("--mode")) {
    auto m = parse_mode(a.value());
    if (!m.ok()) throw std::invalid_argument("--mode: " + m.error().message);
    r.mode = *m;
  } else if (a.is("--count")) {
    r.search_count = static_cast<uint32_t>(std::stoul(a.value()));
  } else {
    return false;
  }
  return true;
}

std::vector<std::string> mission_option_flags(const MissionRequest& r) {
  std::vector<std::string> f;
  for (const TaskBox& b : r.keep_out) {
    f.push_back("--keep-out");
    f.push_back(exact(b.min_m.x()) + "," + exact(b.min_m.y()) + "," + exact(b.min_m.z()) + "," +
                exact(b.max_m.x()) + "," + exact(b.max_m.y()) + "," + exact(b.max_m.z()));
  }
  if (r.time_budget_s != 0.0) f.insert(f.end(), {"--budget-s", exact(r.time_budget_s)});
  if (r.mode != Mode::kMap) f.insert(f.end(), {"--mode", std::string(to_string(r.mode))});
  if (r.search_count != 1) f.insert(f.end(), {"--count", std::to_string(r.search_count)});
  return f;
}

}  // namespace sage::mission
