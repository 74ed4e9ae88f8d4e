// The command line shared by sage-tsp and sage-sop: FILE [--time-limit-ms T]
// [--max-kicks N] [--seed S] (and --open for sage-tsp). One loop, one set of errors.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "components/common/args.h"

namespace sage::planning {

struct SolverCliArgs {
  std::string file;
  double time_limit_s = 1.0;  // CLI defaults: a 1 s budget and 20000 kicks
  int64_t max_kicks = 20000;
  uint64_t seed = 1;
  bool open = false;
  bool help = false;
};

// A non-negative finite number for `flag`; throws std::invalid_argument.
template <typename T>
T parse_solver_arg(const std::string& flag, const std::string& s) {
  T v{};
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || ptr != s.data() + s.size() || s.empty() || !(v >= T{0}) ||
      !std::isfinite(static_cast<double>(v))) {
    throw std::invalid_argument(flag + ": expected a non-negative number, got '" + s + "'");
  }
  return v;
}

// Throws std::invalid_argument on a bad value, an unknown flag (including --open when
// !allow_open), two FILEs or none (unless --help).
inline SolverCliArgs parse_solver_cli(const std::vector<std::string>& args, bool allow_open) {
  SolverCliArgs out;
  for (common::ArgCursor a(args); a.next();) {
    if (a.is_help()) {
      out.help = true;
      return out;
    } else if (a.is("--time-limit-ms")) {
      out.time_limit_s = parse_solver_arg<double>("--time-limit-ms", a.value()) * 1e-3;
    } else if (a.is("--max-kicks")) {
      out.max_kicks = parse_solver_arg<int64_t>("--max-kicks", a.value());
    } else if (a.is("--seed")) {
      out.seed = parse_solver_arg<uint64_t>("--seed", a.value());
    } else if (allow_open && a.is("--open")) {
      out.open = true;
    } else if (!a.current().empty() && a.current()[0] == '-') {
      a.unknown();
    } else if (out.file.empty()) {
      out.file = a.current();
    } else {
      throw std::invalid_argument("more than one FILE given ('" + out.file + "', '" +
                                  a.current() + "')");
    }
  }
  if (out.file.empty()) throw std::invalid_argument("missing FILE (see --help)");
  return out;
}

}  // namespace sage::planning
