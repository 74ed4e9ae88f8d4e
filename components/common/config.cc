#include "components/common/config.h"

#include <algorithm>
#include <cassert>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace sage::common {
namespace config_internal {
namespace {

// The scalar text of a node, or nullopt with an error for non-scalars.
std::optional<std::string> scalar_error(const YAML::Node& n, const std::string& expected) {
  if (n.IsScalar()) return std::nullopt;
  return "expected " + expected + ", got " + node_kind(n);
}

std::string trimmed(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

}  // namespace

YAML::Mark mark_of(const YAML::Node& n) {
  return n.IsDefined() ? n.Mark() : YAML::Mark::null_mark();
}

std::string node_kind(const YAML::Node& n) {
  if (!n.IsDefined()) return "nothing";
  switch (n.Type()) {
    case YAML::NodeType::Null:
      return "null";
    case YAML::NodeType::Scalar:
      return quote(n.Scalar());
    case YAML::NodeType::Sequence:
      return "a list";
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Undefined:
      break;
  }
  return "nothing";
}

std::string format_double(double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

std::string format_float(float v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

std::string format_int(int64_t v) { return std::to_string(v); }
std::string format_uint(uint64_t v) { return std::to_string(v); }
std::string quote(std::string_view s) { return "'" + std::string(s) + "'"; }

std::optional<std::string> parse_bool(const YAML::Node& n, bool& out) {
  if (auto e = scalar_error(n, "a boolean (true/false)")) return e;
  const std::string& s = n.Scalar();
  // YAML 1.2 core schema spellings only; "yes"/"on" are rejected as ambiguous.
  if (s == "true" || s == "True" || s == "TRUE") {
    out = true;
    return std::nullopt;
  }
  if (s == "false" || s == "False" || s == "FALSE") {
    out = false;
    return std::nullopt;
  }
  return "expected a boolean (true/false), got " + quote(s);
}

std::optional<std::string> parse_double(const YAML::Node& n, double& out) {
  if (auto e = scalar_error(n, "a number")) return e;
  const std::string s = trimmed(n.Scalar());
  const std::string bad = "expected a number, got " + quote(n.Scalar());
  if (s.empty()) return bad;
  const char* begin = s.data();
  const char* end = s.data() + s.size();
  if (*begin == '+') ++begin;  // from_chars does not take a leading '+'
  double v = 0.0;
  auto r = std::from_chars(begin, end, v);
  if (r.ec == std::errc::result_out_of_range) return "number " + quote(s) + " out of range";
  if (r.ec != std::errc() || r.ptr != end) {
    std::string lower = s;
    std::transform(lower.begin(), lower.end(), lower.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (lower.find("inf") != std::string::npos || lower.find("nan") != std::string::npos) {
      return "expected a finite number, got " + quote(n.Scalar());
    }
    return bad;
  }
  if (!std::isfinite(v)) return "expected a finite number, got " + quote(n.Scalar());
  out = v;
  return std::nullopt;
}

namespace {
// Parses an unsigned magnitude (decimal, or hex with 0x).
bool parse_magnitude(std::string_view s, uint64_t& out, bool& overflow) {
  overflow = false;
  int base = 10;
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
    base = 16;
    s.remove_prefix(2);
  }
  if (s.empty()) return false;
  auto r = std::from_chars(s.data(), s.data() + s.size(), out, base);
  if (r.ec == std::errc::result_out_of_range) {
    overflow = true;
    return false;
  }
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}
}  // namespace

std::optional<std::string> parse_int(const YAML::Node& n, int64_t lo, int64_t hi, int64_t& out) {
  if (auto e = scalar_error(n, "an integer")) return e;
  const std::string s = trimmed(n.Scalar());
  std::string_view body = s;
  bool negative = false;
  if (!body.empty() && (body[0] == '-' || body[0] == '+')) {
    negative = body[0] == '-';
    body.remove_prefix(1);
  }
  uint64_t mag = 0;
  bool overflow = false;
  const std::string range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (!parse_magnitude(body, mag, overflow)) {
    if (overflow) return "integer " + quote(s) + " out of range " + range;
    return "expected an integer, got " + quote(n.Scalar());
  }
  const uint64_t max_neg = static_cast<uint64_t>(-(lo + 1)) + 1;
  if ((negative && mag > max_neg) || (!negative && mag > static_cast<uint64_t>(hi))) {
    return "integer " + quote(s) + " out of range " + range;
  }
  out = negative ? (mag == max_neg ? lo : -static_cast<int64_t>(mag)) : static_cast<int64_t>(mag);
  return std::nullopt;
}

std::optional<std::string> parse_uint(const YAML::Node& n, uint64_t hi, uint64_t& out) {
  if (auto e = scalar_error(n, "a non-negative integer")) return e;
  const std::string s = trimmed(n.Scalar());
  std::string_view body = s;
  if (!body.empty() && body[0] == '+') body.remove_prefix(1);
  uint64_t mag = 0;
  bool overflow = false;
  const std::string range = "[0, " + std::to_string(hi) + "]";
  if (!parse_magnitude(body, mag, overflow)) {
    if (overflow) return "integer " + quote(s) + " out of range " + range;
    return "expected a non-negative integer, got " + quote(n.Scalar());
  }
  if (mag > hi) return "integer " + quote(s) + " out of range " + range;
  out = mag;
  return std::nullopt;
}

std::optional<std::string> parse_string(const YAML::Node& n, std::string& out) {
  if (auto e = scalar_error(n, "a string")) return e;
  out = n.Scalar();
  return std::nullopt;
}

}  // namespace config_internal

// ---------------------------------------------------------------- ConfigDeclarer

namespace {

std::string location(const std::string& source, const YAML::Mark& mark) {
  if (mark.is_null()) return source.empty() ? std::string() : " (" + source + ")";
  const std::string lc = std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
  if (source.empty()) return " (line " + lc + ")";
  return " (" + source + ":" + lc + ")";
}

size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] != b[j - 1])});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

}  // namespace

ConfigDeclarer::ConfigDeclarer(Context* ctx, YAML::Node node, std::string path, int depth,
                               size_t header)
    : ctx_(ctx),
      node_(std::move(node)),
      path_(std::move(path)),
      depth_(depth),
      header_(header),
      errors_at_start_(ctx->errors.size()) {}

void ConfigDeclarer::name(std::string_view type_name) {
  if (header_ != std::string::npos && header_ < ctx_->lines.size()) {
    ctx_->lines[header_].type_name = std::string(type_name);
  }
}

void ConfigDeclarer::check(bool condition, std::string_view message) {
  if (ctx_->mode == Mode::kDescribe || condition) return;
  if (ctx_->errors.size() > errors_at_start_) return;  // a field already failed
  add_error(path_, std::string(message), config_internal::mark_of(node_));
}

void ConfigDeclarer::declare_key(std::string_view key) {
  assert(!key.empty() && "config key must not be empty");
  assert(std::find(declared_.begin(), declared_.end(), key) == declared_.end() &&
         "config key declared twice in declare_config()");
  declared_.emplace_back(key);
}

std::string ConfigDeclarer::child_path(std::string_view key) const {
  if (path_.empty()) return std::string(key);
  return path_ + "." + std::string(key);
}

void ConfigDeclarer::add_error(const std::string& path, const std::string& message,
                               const YAML::Mark& mark) {
  ctx_->errors.push_back((path.empty() ? std::string("config") : path) + ": " + message +
                         location(ctx_->source, mark));
}

void ConfigDeclarer::add_constraint(size_t line, const std::string& constraint) {
  std::string& c = ctx_->lines[line].constraints;
  if (!c.empty()) c += ", ";
  c += constraint;
}

size_t ConfigDeclarer::add_line(Line line) {
  ctx_->lines.push_back(std::move(line));
  return ctx_->lines.size() - 1;
}

YAML::Node ConfigDeclarer::lookup(std::string_view key) {
  if (ctx_->mode != Mode::kLoad || !node_.IsDefined() || !node_.IsMap()) {
    return YAML::Node(YAML::NodeType::Undefined);
  }
  const YAML::Node& map = node_;
  for (auto it = map.begin(); it != map.end(); ++it) {
    if (it->first.IsScalar() && it->first.Scalar() == key) return it->second;
  }
  return YAML::Node(YAML::NodeType::Undefined);
}

void ConfigDeclarer::finish() {
  if (ctx_->mode != Mode::kLoad || !node_.IsDefined() || !node_.IsMap()) return;
  std::map<std::string, int> seen;
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const YAML::Node key_node = it->first;
    const YAML::Mark mark = config_internal::mark_of(key_node);
    if (!key_node.IsScalar()) {
      add_error(path_, "non-scalar key " + config_internal::node_kind(key_node), mark);
      continue;
    }
    const std::string& key = key_node.Scalar();
    if (++seen[key] == 2) {
      add_error(child_path(key), "duplicate key", mark);
      continue;
    }
    if (std::find(declared_.begin(), declared_.end(), key) != declared_.end()) continue;
    std::string message = "unknown key";
    size_t best = std::string::npos;
    std::string suggestion;
    for (const auto& d : declared_) {
      const size_t dist = edit_distance(key, d);
      if (dist < best) {
        best = dist;
        suggestion = d;
      }
    }
    if (!suggestion.empty() && best <= std::max<size_t>(2, suggestion.size() / 3)) {
      message += "; did you mean '" + suggestion + "'?";
    }
    add_error(child_path(key), message, mark);
  }
}

std::string ConfigDeclarer::render(const std::vector<Line>& lines) {
  std::ostringstream s;
  for (size_t i = 0; i < lines.size(); ++i) {
    const Line& l = lines[i];
    if (i) s << "\n";
    s << std::string(static_cast<size_t>(2 * l.depth), ' ');
    if (l.header) {
      if (l.key.empty()) {
        s << (l.type_name.empty() ? std::string("config") : l.type_name) << ":";
      } else {
        s << l.key;
        if (!l.type_name.empty()) s << " (" << l.type_name << ")";
        s << ":";
      }
      continue;
    }
    s << l.key << ": " << l.value;
    if (!l.unit.empty()) s << (l.value == "unset" ? " [" + l.unit + "]" : " " + l.unit);
    if (!l.constraints.empty()) s << "  (" << l.constraints << ")";
  }
  return s.str();
}

// ---------------------------------------------------------------- YAML helpers

Result<YAML::Node> parse_yaml(std::string_view text, std::string_view source_name) {
  try {
    return YAML::Load(std::string(text));
  } catch (const YAML::ParserException& e) {
    std::string where = source_name.empty() ? std::string("YAML") : std::string(source_name);
    return Error{where + ":" + std::to_string(e.mark.line + 1) + ":" +
                 std::to_string(e.mark.column + 1) + ": YAML syntax error: " + e.msg};
  } catch (const YAML::Exception& e) {
    return Error{(source_name.empty() ? std::string("YAML") : std::string(source_name)) + ": " +
                 e.what()};
  }
}

Result<YAML::Node> load_yaml_file(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) {
    return Error{"cannot open config file '" + path + "': no such file"};
  }
  if (std::filesystem::is_directory(path, ec)) {
    return Error{"cannot open config file '" + path + "': is a directory"};
  }
  std::ifstream f(path);
  if (!f) return Error{"cannot open config file '" + path + "': " + std::strerror(errno)};
  std::ostringstream buf;
  buf << f.rdbuf();
  return parse_yaml(buf.str(), path);
}

Result<YAML::Node> find_section(const YAML::Node& root, std::string_view section) {
  if (section.empty()) return root;
  YAML::Node node = root;  // copies share data; never assigned to below
  std::string path;
  size_t start = 0;
  while (start <= section.size()) {
    const size_t dot = std::min(section.find('.', start), section.size());
    const std::string key(section.substr(start, dot - start));
    if (!node.IsDefined() || node.IsNull()) return YAML::Node(YAML::NodeType::Undefined);
    if (!node.IsMap()) {
      return Error{(path.empty() ? std::string("config") : path) + ": expected a map, got " +
                   config_internal::node_kind(node)};
    }
    path += (path.empty() ? "" : ".") + key;
    const YAML::Node& cnode = node;
    YAML::Node next(YAML::NodeType::Undefined);
    for (auto it = cnode.begin(); it != cnode.end(); ++it) {
      if (it->first.IsScalar() && it->first.Scalar() == key) {
        next.reset(it->second);
        break;
      }
    }
    node.reset(next);
    start = dot + 1;
  }
  return node;
}

}  // namespace sage::common
