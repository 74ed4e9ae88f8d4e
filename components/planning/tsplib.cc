#include "components/planning/tsplib.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

namespace sage::planning {
namespace {

using common::Error;
using common::Result;

constexpr int kMaxDimension = 10000;  // 10^8 doubles = 800 MB: beyond that, refuse

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::string upper(std::string_view s) {
  std::string r(s);
  for (char& ch : r) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  return r;
}

bool parse_number(std::string_view tok, double& out) {
  if (!tok.empty() && tok.front() == '+') tok.remove_prefix(1);
  const auto [ptr, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), out);
  return ec == std::errc() && ptr == tok.data() + tok.size() && !tok.empty();
}

bool parse_int(std::string_view tok, long long& out) {
  const auto [ptr, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), out);
  return ec == std::errc() && ptr == tok.data() + tok.size() && !tok.empty();
}

std::string in_quotes(std::string_view s) { return "'" + std::string(s) + "'"; }

std::string strip_extension(const std::string& name) {
  for (const char* ext : {".atsp", ".tsp", ".sop"}) {
    const std::string e(ext);
    if (name.size() > e.size() && name.compare(name.size() - e.size(), e.size(), e) == 0) {
      return name.substr(0, name.size() - e.size());
    }
  }
  return name;
}

}  // namespace

Result<TsplibInstance> parse_tsplib(std::string_view text, std::string_view source) {
  const std::string src = source.empty() ? std::string("tsplib") : std::string(source);
  auto fail = [&](size_t line, const std::string& msg) -> Result<TsplibInstance> {
    return Error{src + ":" + std::to_string(line) + ": " + msg};
  };

  TsplibInstance inst;
  std::string edge_weight_type, edge_weight_format;
  bool have_dimension = false;
  bool in_section = false;
  bool got_repeat = false;  // SOP: the dimension repeated after EDGE_WEIGHT_SECTION
  bool seen_eof = false;
  size_t expected = 0;
  size_t section_line = 0;
  size_t line_no = 0;
  size_t last_value_line = 0;

  std::vector<std::string_view> lines;
  for (size_t start = 0; start < text.size();) {
    size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    lines.push_back(text.substr(start, end - start));
    start = end + 1;
  }

  for (size_t li = 0; li < lines.size() && !seen_eof; ++li) {
    line_no = li + 1;
    const std::string_view line = trim(lines[li]);
    if (line.empty()) continue;

    if (in_section) {
      size_t p = 0;
      while (p < line.size()) {
        while (p < line.size() && std::isspace(static_cast<unsigned char>(line[p]))) ++p;
        if (p >= line.size()) break;
        size_t q = p;
        while (q < line.size() && !std::isspace(static_cast<unsigned char>(line[q]))) ++q;
        const std::string_view tok = line.substr(p, q - p);
        p = q;
        if (tok == "EOF") {
          seen_eof = true;
          break;
        }
        if (inst.type == "SOP" && !got_repeat) {
          long long rep = 0;
          if (!parse_int(tok, rep)) {
            return fail(line_no,
                        "SOP: expected the dimension repeated after EDGE_WEIGHT_SECTION, got " +
                            in_quotes(tok));
          }
          if (rep != inst.dimension) {
            return fail(line_no, "SOP: the number after EDGE_WEIGHT_SECTION (" +
                                     std::to_string(rep) + ") differs from DIMENSION (" +
                                     std::to_string(inst.dimension) + ")");
          }
          got_repeat = true;
          continue;
        }
        double v = 0.0;
        if (!parse_number(tok, v)) {
          return fail(line_no, "expected a number in EDGE_WEIGHT_SECTION, got " + in_quotes(tok));
        }
        if (!std::isfinite(v)) {
          return fail(line_no, "non-finite edge weight " + in_quotes(tok));
        }
        if (inst.weights.size() >= expected) {
          return fail(line_no, "extra value " + in_quotes(tok) + " after the " +
                                   std::to_string(inst.dimension) + " x " +
                                   std::to_string(inst.dimension) + " matrix");
        }
        inst.weights.push_back(v);
        last_value_line = line_no;
      }
      continue;
    }

    // Specification part.
    if (line == "EOF") {
      return fail(line_no, "EOF before EDGE_WEIGHT_SECTION");
    }
    const size_t colon = line.find(':');
    const std::string key =
        upper(trim(colon == std::string_view::npos ? line : line.substr(0, colon)));
    const std::string_view value =
        colon == std::string_view::npos ? std::string_view{} : trim(line.substr(colon + 1));
    if (key == "EDGE_WEIGHT_SECTION") {
      if (!have_dimension) return fail(line_no, "EDGE_WEIGHT_SECTION before DIMENSION");
      if (inst.type.empty()) return fail(line_no, "EDGE_WEIGHT_SECTION before TYPE");
      if (edge_weight_type != "EXPLICIT") {
        return fail(line_no,
                    "EDGE_WEIGHT_TYPE must be EXPLICIT (the only supported type), got " +
                        in_quotes(edge_weight_type.empty() ? "<missing>" : edge_weight_type));
      }
      if (edge_weight_format != "FULL_MATRIX") {
        return fail(line_no,
                    "EDGE_WEIGHT_FORMAT must be FULL_MATRIX (the only supported format), got " +
                        in_quotes(edge_weight_format.empty() ? "<missing>" : edge_weight_format));
      }
      in_section = true;
      section_line = line_no;
      expected = static_cast<size_t>(inst.dimension) * static_cast<size_t>(inst.dimension);
      inst.weights.reserve(expected);
      continue;
    }
    if (key.size() > 8 && key.compare(key.size() - 8, 8, "_SECTION") == 0) {
      return fail(line_no, key + " is not supported (only EDGE_WEIGHT_SECTION, FULL_MATRIX)");
    }
    if (colon == std::string_view::npos) {
      return fail(line_no, "expected 'KEY : value', got " + in_quotes(line));
    }
    if (key == "NAME") {
      inst.name = std::string(value);
    } else if (key == "TYPE") {
      const std::string t = upper(value);
      if (t != "ATSP" && t != "TSP" && t != "SOP") {
        return fail(line_no, "TYPE must be ATSP, TSP or SOP, got " + in_quotes(value));
      }
      inst.type = t;
    } else if (key == "COMMENT") {
      if (!inst.comment.empty()) inst.comment += "\n";
      inst.comment += std::string(value);
    } else if (key == "DIMENSION") {
      long long d = 0;
      if (!parse_int(value, d) || d < 1) {
        return fail(line_no, "DIMENSION must be a positive integer, got " + in_quotes(value));
      }
      if (d > kMaxDimension) {
        return fail(line_no, "DIMENSION " + std::to_string(d) + " is too large (max " +
                                 std::to_string(kMaxDimension) + ")");
      }
      inst.dimension = static_cast<int>(d);
      have_dimension = true;
    } else if (key == "EDGE_WEIGHT_TYPE") {
      edge_weight_type = upper(value);
    } else if (key == "EDGE_WEIGHT_FORMAT") {
      edge_weight_format = upper(value);
    } else if (key == "CAPACITY" || key == "EDGE_DATA_FORMAT" || key == "NODE_COORD_TYPE" ||
               key == "DISPLAY_DATA_TYPE") {
      // Valid TSPLIB keys with no meaning for explicit matrices.
    } else {
      return fail(line_no, "unknown TSPLIB key " + in_quotes(key));
    }
  }

  if (!in_section) {
    return fail(line_no, "no EDGE_WEIGHT_SECTION (file truncated?)");
  }
  if (inst.type == "SOP" && !got_repeat) {
    return fail(line_no, "EDGE_WEIGHT_SECTION (line " + std::to_string(section_line) +
                             ") is empty: expected the dimension and the matrix");
  }
  if (inst.weights.size() != expected) {
    return fail(last_value_line ? last_value_line : line_no,
                "truncated EDGE_WEIGHT_SECTION (from line " + std::to_string(section_line) +
                    "): expected " + std::to_string(expected) + " values (" +
                    std::to_string(inst.dimension) + " x " + std::to_string(inst.dimension) +
                    "), got " + std::to_string(inst.weights.size()));
  }
  if (inst.name.empty()) {
    inst.name = strip_extension(std::filesystem::path(src).filename().string());
  }
  return inst;
}

Result<TsplibInstance> load_tsplib_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot open file"};
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return Error{path + ": read error"};
  return parse_tsplib(ss.str(), path);
}

Result<std::map<std::string, double>> load_known_values_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot open file"};
  std::map<std::string, double> values;
  std::string line;
  size_t line_no = 0;
  bool header = true;
  while (std::getline(in, line)) {
    ++line_no;
    const std::string_view l = trim(line);
    if (l.empty()) continue;
    if (header) {
      header = false;
      continue;
    }
    const size_t first = l.find(',');
    const size_t last = l.rfind(',');
    if (first == std::string_view::npos) {
      return Error{path + ":" + std::to_string(line_no) + ": expected 'name,...,value', got " +
                   in_quotes(l)};
    }
    const std::string name(trim(l.substr(0, first)));
    const std::string_view val = trim(l.substr(last + 1));
    double v = 0.0;
    if (name.empty() || !parse_number(val, v) || !std::isfinite(v)) {
      return Error{path + ":" + std::to_string(line_no) + ": expected a name and a finite " +
                   "number in the last column, got " + in_quotes(l)};
    }
    values[name] = v;
  }
  return values;
}

Result<std::optional<double>> find_known_value(const std::string& instance_path,
                                               const std::string& instance_name,
                                               const std::string& csv_name) {
  const std::filesystem::path p(instance_path);
  const std::filesystem::path csv = p.parent_path() / csv_name;
  std::error_code ec;
  if (!std::filesystem::exists(csv, ec)) return std::optional<double>{};
  Result<std::map<std::string, double>> table = load_known_values_csv(csv.string());
  if (!table.ok()) return table.error();
  for (const std::string& key :
       {instance_name, strip_extension(instance_name), p.stem().string()}) {
    auto it = table->find(key);
    if (it != table->end()) return std::optional<double>{it->second};
  }
  return std::optional<double>{};
}

}  // namespace sage::planning
