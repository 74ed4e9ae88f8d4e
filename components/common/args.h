// Command-line flags for the project's short mains: one loop shape, one set of
// error messages ("--x needs a value", "unknown option '--x' (see --help)").
//
//   for (common::ArgCursor a(args); a.next();) {
//     if (a.is("--scene")) spec = a.value();
//     else if (a.is("--lockstep")) lockstep = true;
//     else a.unknown();
//   }
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace sage::common {

class ArgCursor {
 public:
  explicit ArgCursor(const std::vector<std::string>& args) : args_(args) {}
  // Moves to the next argument; false when there is none.
  bool next() { return ++i_ < args_.size(); }
  const std::string& current() const { return args_[i_]; }
  bool is(const char* flag) const { return current() == flag; }
  bool is_help() const { return is("-h") || is("--help"); }
  // The value following the current flag (consumed). Throws std::invalid_argument.
  const std::string& value() {
    if (i_ + 1 >= args_.size()) throw std::invalid_argument(current() + " needs a value");
    return args_[++i_];
  }
  [[noreturn]] void unknown() const {
    throw std::invalid_argument("unknown option '" + current() + "' (see --help)");
  }

 private:
  const std::vector<std::string>& args_;
  size_t i_ = static_cast<size_t>(-1);
};

}  // namespace sage::common
