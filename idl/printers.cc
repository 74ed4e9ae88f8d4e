#include "sage_msgs/printers.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

namespace sage::msgs {
namespace {

constexpr size_t kSummaryFirst = 4;  // elements shown in a summary

// ---- value formatting shared by both printers

template <class T>
void append_integer(std::string& out, T v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);
  out.append(buf, res.ptr);
}

// Shortest round-trip form; always looks like a floating-point number ("1.0", "1e+30").
template <class T>
void append_finite_float(std::string& out, T v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);
  const std::string_view s(buf, static_cast<size_t>(res.ptr - buf));
  out += s;
  if (s.find_first_of(".e") == std::string_view::npos) out += ".0";
}

template <class T>
void append_float(std::string& out, T v, bool json) {
  if (std::isfinite(v)) {
    append_finite_float(out, v);
  } else if (json) {
    out += "null";
  } else if (std::isnan(v)) {
    out += "nan";
  } else {
    out += v < 0 ? "-inf" : "inf";
  }
}

// Length of the valid UTF-8 sequence at s[i], or 0 if it is not valid.
size_t utf8_sequence_length(std::string_view s, size_t i) {
  const auto b = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  size_t n = 0;
  uint32_t cp = 0;
  if (c < 0x80) return 1;
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
    cp = c & 0x1Fu;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    cp = c & 0x0Fu;
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    cp = c & 0x07u;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  for (size_t k = 1; k < n; ++k) {
    if ((b(i + k) & 0xC0u) != 0x80u) return 0;
    cp = (cp << 6) | (b(i + k) & 0x3Fu);
  }
  const bool overlong = (n == 3 && cp < 0x800) || (n == 4 && cp < 0x10000);
  const bool surrogate = cp >= 0xD800 && cp <= 0xDFFF;
  if (overlong || surrogate || cp > 0x10FFFF) return 0;
  return n;
}

void append_json_string(std::string& out, std::string_view s) {
  static constexpr char kHex[] = "0123456789abcdef";
  out += '"';
  for (size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\b':
        out += "\\b";
        break;
      case '\f':
        out += "\\f";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (c < 0x20) {
          out += "\\u00";
          out += kHex[c >> 4];
          out += kHex[c & 0xF];
        } else if (c < 0x80) {
          out += static_cast<char>(c);
        } else if (const size_t n = utf8_sequence_length(s, i); n > 0) {
          out.append(s.substr(i, n));
          i += n;
          continue;
        } else {
          out += "\\ufffd";
        }
    }
    ++i;
  }
  out += '"';
}

std::string_view c_string(const char* s) { return s ? std::string_view(s) : std::string_view(); }

bool yaml_plain_safe(std::string_view s) {
  if (s.empty() || s.front() == ' ' || s.back() == ' ' || s.back() == ':') return false;
  for (const char c : s) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '.' || c == '/' || c == '-' || c == '+' || c == ':' ||
                    c == ' ' || c == '(' || c == ')' || c == ';' || c == '=';
    if (!ok) return false;
  }
  if (s.find(": ") != std::string_view::npos || s.front() == '-') return false;
  // Scalars YAML would read as something other than a string.
  static constexpr std::string_view kReserved[] = {"true", "false", "True", "False", "null",
                                                   "Null", "yes",   "no",   "on",    "off",
                                                   "nan",  "inf",   ".nan", ".inf"};
  for (const auto r : kReserved) {
    if (s == r) return false;
  }
  double d = 0.0;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), d);
  return !(res.ec == std::errc() && res.ptr == s.data() + s.size());
}

// Appends element i of a primitive array (or a single value when i == 0).
void append_prim(std::string& out, Prim p, const void* data, size_t i, bool json) {
  switch (p) {
    case Prim::kBool:
      out += static_cast<const bool*>(data)[i] ? "true" : "false";
      break;
    case Prim::kInt8:
      append_integer(out, static_cast<const int8_t*>(data)[i]);
      break;
    case Prim::kUInt8:
      append_integer(out, static_cast<const uint8_t*>(data)[i]);
      break;
    case Prim::kInt16:
      append_integer(out, static_cast<const int16_t*>(data)[i]);
      break;
    case Prim::kUInt16:
      append_integer(out, static_cast<const uint16_t*>(data)[i]);
      break;
    case Prim::kInt32:
      append_integer(out, static_cast<const int32_t*>(data)[i]);
      break;
    case Prim::kUInt32:
      append_integer(out, static_cast<const uint32_t*>(data)[i]);
      break;
    case Prim::kInt64:
      append_integer(out, static_cast<const int64_t*>(data)[i]);
      break;
    case Prim::kUInt64:
      append_integer(out, static_cast<const uint64_t*>(data)[i]);
      break;
    case Prim::kFloat:
      append_float(out, static_cast<const float*>(data)[i], json);
      break;
    case Prim::kDouble:
      append_float(out, static_cast<const double*>(data)[i], json);
      break;
    case Prim::kChar: {
      const char c = static_cast<const char*>(data)[i];
      append_json_string(out, std::string_view(&c, 1));
      break;
    }
    case Prim::kString: {
      const std::string_view s = c_string(static_cast<const char* const*>(data)[i]);
      if (!json && yaml_plain_safe(s)) {
        out += s;
      } else if (!json && s.empty()) {
        out += "''";
      } else {
        append_json_string(out, s);
      }
      break;
    }
  }
}

std::string array_type_name(Prim p, size_t n, bool is_sequence) {
  std::string t;
  if (is_sequence) {
    t = "sequence<";
    t += prim_name(p);
    t += '>';
  } else {
    t = prim_name(p);
    t += '[';
    append_integer(t, n);
    t += ']';
  }
  return t;
}

size_t array_bytes(Prim p, const void* data, size_t n) {
  if (p != Prim::kString) return n * prim_size(p);
  size_t bytes = 0;
  for (size_t i = 0; i < n; ++i) bytes += c_string(static_cast<const char* const*>(data)[i]).size();
  return bytes;
}

// ---- JSON

class JsonPrinter final : public Visitor {
 public:
  explicit JsonPrinter(const PrintOptions& options) : options_(options) {}
  std::string take() { return std::move(out_); }

  void begin_struct(std::string_view /*type_name*/) override {
    before_value();
    out_ += '{';
    stack_.push_back({false, 0});
  }
  void end_struct() override {
    stack_.pop_back();
    out_ += '}';
  }
  void field(std::string_view name) override {
    if (stack_.back().count++ > 0) out_ += ',';
    append_json_string(out_, name);
    out_ += ':';
  }
  void value(Prim p, const void* v) override {
    before_value();
    append_prim(out_, p, v, 0, true);
  }
  void primitive_array(Prim p, const void* data, size_t n, bool is_sequence) override {
    before_value();
    if (n > options_.max_array_elements) {
      out_ += "{\"_summary\":";
      append_json_string(out_, array_type_name(p, n, is_sequence));
      out_ += ",\"length\":";
      append_integer(out_, n);
      out_ += ",\"bytes\":";
      append_integer(out_, array_bytes(p, data, n));
      out_ += ",\"first\":";
      append_elements(p, data, std::min(n, kSummaryFirst));
      out_ += '}';
    } else {
      append_elements(p, data, n);
    }
  }
  void begin_struct_array(size_t /*n*/, bool /*is_sequence*/) override {
    before_value();
    out_ += '[';
    stack_.push_back({true, 0});
  }
  void end_struct_array() override {
    stack_.pop_back();
    out_ += ']';
  }

 private:
  struct Frame {
    bool array;
    size_t count;
  };

  void before_value() {
    if (!stack_.empty() && stack_.back().array && stack_.back().count++ > 0) out_ += ',';
  }
  void append_elements(Prim p, const void* data, size_t n) {
    out_ += '[';
    for (size_t i = 0; i < n; ++i) {
      if (i > 0) out_ += ',';
      append_prim(out_, p, data, i, true);
    }
    out_ += ']';
  }

  const PrintOptions& options_;
  std::string out_;
  std::vector<Frame> stack_;
};

// ---- YAML-like text

class TextPrinter final : public Visitor {
 public:
  explicit TextPrinter(const PrintOptions& options) : options_(options) {}
  std::string take() { return std::move(out_); }

  void begin_struct(std::string_view /*type_name*/) override {
    if (stack_.empty()) {  // the message itself
      stack_.push_back({Frame::kStruct, 0, false});
    } else if (stack_.back().kind == Frame::kArray) {  // element of a struct sequence
      stack_.push_back({Frame::kStruct, stack_.back().indent + 2, true});
    } else {  // struct-valued member
      start_line();
      out_ += pending_;
      out_ += ":\n";
      stack_.push_back({Frame::kStruct, stack_.back().indent + 2, false});
    }
  }
  void end_struct() override {
    const Frame f = stack_.back();
    stack_.pop_back();
    if (f.dash_pending) {  // element without members
      out_.append(f.indent - 2, ' ');
      out_ += "- {}\n";
    }
  }
  void field(std::string_view name) override { pending_ = name; }
  void value(Prim p, const void* v) override {
    start_line();
    out_ += pending_;
    out_ += ": ";
    append_prim(out_, p, v, 0, false);
    out_ += '\n';
  }
  void primitive_array(Prim p, const void* data, size_t n, bool is_sequence) override {
    start_line();
    out_ += pending_;
    out_ += ": ";
    if (n > options_.max_array_elements) {
      out_ += '<';
      out_ += array_type_name(p, n, is_sequence);
      out_ += ", ";
      append_integer(out_, n);
      out_ += " elements, ";
      append_integer(out_, array_bytes(p, data, n));
      out_ += " bytes>";
    } else {
      out_ += '[';
      for (size_t i = 0; i < n; ++i) {
        if (i > 0) out_ += ", ";
        append_prim(out_, p, data, i, false);
      }
      out_ += ']';
    }
    out_ += '\n';
  }
  void begin_struct_array(size_t n, bool /*is_sequence*/) override {
    start_line();
    out_ += pending_;
    out_ += n == 0 ? ": []\n" : ":\n";
    // List items ("- ") sit at the indent of the member name, as in `ros2 topic echo`.
    stack_.push_back({Frame::kArray, stack_.back().indent, false});
  }
  void end_struct_array() override { stack_.pop_back(); }

 private:
  struct Frame {
    enum Kind { kStruct, kArray } kind;
    size_t indent;      // column of this struct's member names
    bool dash_pending;  // first member line of a list element still to print ("- name: ...")
  };

  void start_line() {
    Frame& f = stack_.back();
    if (f.dash_pending) {
      out_.append(f.indent - 2, ' ');
      out_ += "- ";
      f.dash_pending = false;
      return;
    }
    out_.append(f.indent, ' ');
  }

  const PrintOptions& options_;
  std::string out_;
  std::string_view pending_;
  std::vector<Frame> stack_;
};

}  // namespace

std::string to_json(const TypeInfo& type, const void* sample, const PrintOptions& options) {
  JsonPrinter printer(options);
  type.visit(sample, printer);
  return printer.take();
}

std::string to_text(const TypeInfo& type, const void* sample, const PrintOptions& options) {
  TextPrinter printer(options);
  type.visit(sample, printer);
  return printer.take();
}

}  // namespace sage::msgs
