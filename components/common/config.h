// Typed configuration: plain structs with default member initialisers (the one place
// defaults live) plus a declare_config() that names each field, its unit and its checks.
// The same declaration loads from YAML, validates configs built in code, and prints.
//
//   struct MapConfig {
//     double resolution_m = 0.1;
//     int pixel_stride = 4;
//     std::optional<double> time_cap_s;  // unset = no cap
//     std::string mode = "tsdf";
//     Eigen::Vector3d box_min_m{-10.0, -10.0, 0.0};
//     ChildConfig child;
//   };
//   void declare_config(MapConfig& c, sage::common::ConfigDeclarer& d) {
//     d.name("MapConfig");
//     d.field("resolution_m", c.resolution_m, "m").in_range(0.01, 1.0);
//     d.field("pixel_stride", c.pixel_stride, "px").at_least(1);
//     d.field("time_cap_s", c.time_cap_s, "s").greater_than(0.0);  // checked when set
//     d.field("mode", c.mode).one_of({"tsdf", "occupancy"});
//     d.field("box_min_m", c.box_min_m, "m");
//     d.nested("child", c.child);  // ChildConfig has its own declare_config
//     d.check(c.resolution_m < 1.0, "resolution_m must be < 1");  // cross-field rule
//   }
//
//   Result<MapConfig> r = load_config_file<MapConfig>("explorer.yaml", "mapping");
//   if (!r.ok()) { log->critical("{}", r.error().message); return 1; }
//   log->info("{}", describe_config(r.value()));
//
// Loading rules: missing keys keep the defaults; unknown keys are errors naming the key
// path ("mapping.pixle_stride: unknown key; did you mean 'pixel_stride'?"); wrong types
// are errors ("mapping.resolution_m: expected a number, got 'abc'"); checks name the path
// and value ("mapping.pixel_stride: must be >= 1, got 0"). All errors of one load are
// reported together (one per line), each with "(file:line:column)" when known. Non-finite
// numbers are rejected; there is no silent repair.
//
// Field types: bool, integers (int, int64_t, uint32_t, ...), float, double, std::string,
// std::optional<T> (YAML null or absent = unset), std::vector<T> of those scalars,
// fixed-size Eigen column vectors (Eigen::Vector3d as [x, y, z]); nested structs and
// std::vector of nested structs through nested().
//
// declare_config() is found by argument-dependent lookup: define it in the namespace of
// the struct.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <yaml-cpp/yaml.h>

#include "components/common/result.h"

namespace sage::common {

class ConfigDeclarer;

namespace config_internal {

template <typename T>
struct is_optional : std::false_type {};
template <typename T>
struct is_optional<std::optional<T>> : std::true_type {};

template <typename T>
struct is_vector : std::false_type {};
template <typename T, typename A>
struct is_vector<std::vector<T, A>> : std::true_type {};

template <typename T>
struct is_eigen_vector : std::false_type {};
template <typename S, int N, int O>
struct is_eigen_vector<Eigen::Matrix<S, N, 1, O, N, 1>> : std::bool_constant<(N > 0)> {};

template <typename T>
constexpr bool is_scalar_v = std::is_arithmetic_v<T> || std::is_same_v<T, std::string>;

// The scalar type that checks apply to: T itself, or the elements of optional / vector /
// Eigen vector.
template <typename T, typename = void>
struct element {
  using type = T;
};
template <typename T>
struct element<std::optional<T>> {
  using type = typename element<T>::type;
};
template <typename T, typename A>
struct element<std::vector<T, A>> {
  using type = typename element<T>::type;
};
template <typename S, int N, int O>
struct element<Eigen::Matrix<S, N, 1, O, N, 1>> {
  using type = S;
};

template <typename T>
constexpr bool is_supported_v = [] {
  if constexpr (is_scalar_v<T> || is_eigen_vector<T>::value) {
    return true;
  } else if constexpr (is_optional<T>::value) {
    return is_supported_v<typename T::value_type> && !is_optional<typename T::value_type>::value;
  } else if constexpr (is_vector<T>::value) {
    return is_scalar_v<typename T::value_type> && !std::is_same_v<typename T::value_type, bool>;
  } else {
    return false;
  }
}();

// ---- non-template helpers (config.cc)

std::string node_kind(const YAML::Node& n);  // "'abc'", "null", "a list", "a map"
std::string format_double(double v);
std::string format_float(float v);
YAML::Mark mark_of(const YAML::Node& n);  // null mark for undefined nodes
std::string format_int(int64_t v);
std::string format_uint(uint64_t v);
std::string quote(std::string_view s);  // 'text'
// Each returns an error message ("expected a number, got 'abc'") or nullopt.
std::optional<std::string> parse_bool(const YAML::Node& n, bool& out);
std::optional<std::string> parse_double(const YAML::Node& n, double& out);
std::optional<std::string> parse_int(const YAML::Node& n, int64_t lo, int64_t hi, int64_t& out);
std::optional<std::string> parse_uint(const YAML::Node& n, uint64_t hi, uint64_t& out);
std::optional<std::string> parse_string(const YAML::Node& n, std::string& out);

// An Eigen vector indexed with size_t.
template <typename S, int N, int O>
const S& at(const Eigen::Matrix<S, N, 1, O, N, 1>& v, size_t i) {
  return v[static_cast<Eigen::Index>(i)];
}
template <typename T, typename A>
const T& at(const std::vector<T, A>& v, size_t i) {
  return v[i];
}

// ---- formatting values (for describe_config and messages)

template <typename T>
std::string format_value(const T& v, bool quote_strings) {
  if constexpr (std::is_same_v<T, bool>) {
    return v ? "true" : "false";
  } else if constexpr (std::is_same_v<T, float>) {
    return format_float(v);
  } else if constexpr (std::is_floating_point_v<T>) {
    return format_double(static_cast<double>(v));
  } else if constexpr (std::is_integral_v<T> && std::is_signed_v<T>) {
    return format_int(static_cast<int64_t>(v));
  } else if constexpr (std::is_integral_v<T>) {
    return format_uint(static_cast<uint64_t>(v));
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (quote_strings || v.empty()) return quote(v);
    return v;
  } else if constexpr (is_optional<T>::value) {
    return v ? format_value(*v, quote_strings) : std::string("unset");
  } else if constexpr (is_vector<T>::value || is_eigen_vector<T>::value) {
    std::string s = "[";
    for (size_t i = 0; i < static_cast<size_t>(v.size()); ++i) {
      if (i) s += ", ";
      s += format_value(at(v, i), quote_strings);
    }
    return s + "]";
  } else {
    static_assert(is_supported_v<T>, "unsupported config field type");
    return {};
  }
}

// ---- type names for messages

template <typename T>
std::string type_name() {
  if constexpr (std::is_same_v<T, bool>) {
    return "a boolean";
  } else if constexpr (std::is_floating_point_v<T>) {
    return "a number";
  } else if constexpr (std::is_integral_v<T> && std::is_signed_v<T>) {
    return "an integer";
  } else if constexpr (std::is_integral_v<T>) {
    return "a non-negative integer";
  } else if constexpr (std::is_same_v<T, std::string>) {
    return "a string";
  } else {
    return "a value";
  }
}

template <typename T>
std::string list_type_name() {
  if constexpr (std::is_same_v<T, bool>) {
    return "a list of booleans";
  } else if constexpr (std::is_floating_point_v<T>) {
    return "a list of numbers";
  } else if constexpr (std::is_integral_v<T>) {
    return "a list of integers";
  } else {
    return "a list of strings";
  }
}

// ---- decoding

struct DecodeError {
  std::string suffix;  // appended to the key path, e.g. "[2]"
  std::string message;
  YAML::Mark mark;
};

template <typename T>
std::optional<DecodeError> decode(const YAML::Node& n, T& out) {
  auto fail = [&](std::optional<std::string> msg) -> std::optional<DecodeError> {
    if (!msg) return std::nullopt;
    return DecodeError{"", std::move(*msg), mark_of(n)};
  };
  if constexpr (std::is_same_v<T, bool>) {
    return fail(parse_bool(n, out));
  } else if constexpr (std::is_floating_point_v<T>) {
    double d = 0.0;
    if (auto e = parse_double(n, d)) return fail(e);
    if (d > static_cast<double>(std::numeric_limits<T>::max()) ||
        d < static_cast<double>(std::numeric_limits<T>::lowest())) {
      return fail("number " + format_double(d) + " out of range");
    }
    out = static_cast<T>(d);
    return std::nullopt;
  } else if constexpr (std::is_integral_v<T> && std::is_signed_v<T>) {
    int64_t i = 0;
    if (auto e = parse_int(n, std::numeric_limits<T>::min(), std::numeric_limits<T>::max(), i)) {
      return fail(e);
    }
    out = static_cast<T>(i);
    return std::nullopt;
  } else if constexpr (std::is_integral_v<T>) {
    uint64_t u = 0;
    if (auto e = parse_uint(n, std::numeric_limits<T>::max(), u)) return fail(e);
    out = static_cast<T>(u);
    return std::nullopt;
  } else if constexpr (std::is_same_v<T, std::string>) {
    return fail(parse_string(n, out));
  } else if constexpr (is_optional<T>::value) {
    if (n.IsNull()) {
      out.reset();
      return std::nullopt;
    }
    typename T::value_type v{};
    if (auto e = decode(n, v)) return e;
    out = std::move(v);
    return std::nullopt;
  } else if constexpr (is_vector<T>::value) {
    using E = typename T::value_type;
    if (!n.IsSequence()) return fail("expected " + list_type_name<E>() + ", got " + node_kind(n));
    T v;
    v.reserve(n.size());
    for (size_t i = 0; i < n.size(); ++i) {
      E e{};
      if (auto err = decode(n[i], e)) {
        err->suffix = "[" + std::to_string(i) + "]" + err->suffix;
        return err;
      }
      v.push_back(std::move(e));
    }
    out = std::move(v);
    return std::nullopt;
  } else if constexpr (is_eigen_vector<T>::value) {
    using S = typename T::Scalar;
    constexpr int N = T::RowsAtCompileTime;
    const std::string expected = "expected a list of " + std::to_string(N) + " numbers";
    if (!n.IsSequence()) return fail(expected + ", got " + node_kind(n));
    if (n.size() != static_cast<size_t>(N)) {
      return fail(expected + ", got " + std::to_string(n.size()));
    }
    T v;
    for (int i = 0; i < N; ++i) {
      S s{};
      if (auto err = decode(n[static_cast<size_t>(i)], s)) {
        err->suffix = "[" + std::to_string(i) + "]" + err->suffix;
        return err;
      }
      v[i] = s;
    }
    out = v;
    return std::nullopt;
  } else {
    static_assert(is_supported_v<T>, "unsupported config field type");
    return std::nullopt;
  }
}

// ---- iterating the checked elements

template <typename T, typename F>
void for_each_element(const T& v, const std::string& suffix, F&& f) {
  if constexpr (is_optional<T>::value) {
    if (v) for_each_element(*v, suffix, f);
  } else if constexpr (is_vector<T>::value || is_eigen_vector<T>::value) {
    for (size_t i = 0; i < static_cast<size_t>(v.size()); ++i) {
      for_each_element(at(v, i), suffix + "[" + std::to_string(i) + "]", f);
    }
  } else {
    f(v, suffix);
  }
}

template <typename A, typename B>
constexpr bool num_less(A a, B b) {
  static_assert(std::is_arithmetic_v<A> && std::is_arithmetic_v<B>);
  static_assert(!std::is_same_v<A, bool> && !std::is_same_v<B, bool>, "no ordering of bools");
  if constexpr (std::is_integral_v<A> && std::is_integral_v<B>) {
    return std::cmp_less(a, b);
  } else {
    return static_cast<double>(a) < static_cast<double>(b);
  }
}
template <typename A, typename B>
constexpr bool num_less_equal(A a, B b) {
  if constexpr (std::is_integral_v<A> && std::is_integral_v<B>) {
    return std::cmp_less_equal(a, b);
  } else {
    return static_cast<double>(a) <= static_cast<double>(b);  // false for NaN
  }
}

}  // namespace config_internal

// A declared field; chain checks on it. Checks on optional fields apply when set; checks
// on vectors and Eigen vectors apply to every element.
template <typename T>
class FieldDecl {
 public:
  using Element = typename config_internal::element<T>::type;

  template <typename B>
  FieldDecl& at_least(B lo) {
    return each(
        ">= " + fmt(lo), [lo](const Element& e) { return config_internal::num_less_equal(lo, e); },
        [lo](const Element&) { return "must be >= " + fmt(lo); });
  }
  template <typename B>
  FieldDecl& at_most(B hi) {
    return each(
        "<= " + fmt(hi), [hi](const Element& e) { return config_internal::num_less_equal(e, hi); },
        [hi](const Element&) { return "must be <= " + fmt(hi); });
  }
  template <typename B>
  FieldDecl& greater_than(B lo) {
    return each(
        "> " + fmt(lo), [lo](const Element& e) { return config_internal::num_less(lo, e); },
        [lo](const Element&) { return "must be > " + fmt(lo); });
  }
  template <typename B>
  FieldDecl& less_than(B hi) {
    return each(
        "< " + fmt(hi), [hi](const Element& e) { return config_internal::num_less(e, hi); },
        [hi](const Element&) { return "must be < " + fmt(hi); });
  }
  // Closed interval [lo, hi].
  template <typename B1, typename B2>
  FieldDecl& in_range(B1 lo, B2 hi) {
    const std::string range = "[" + fmt(lo) + ", " + fmt(hi) + "]";
    return each(
        "in " + range,
        [lo, hi](const Element& e) {
          return config_internal::num_less_equal(lo, e) && config_internal::num_less_equal(e, hi);
        },
        [range](const Element&) { return "must be in " + range; });
  }
  FieldDecl& one_of(std::vector<Element> allowed) {
    std::string set = "{";
    for (size_t i = 0; i < allowed.size(); ++i) {
      set += (i ? ", " : "") + config_internal::format_value(allowed[i], false);
    }
    set += "}";
    return each(
        "one of " + set,
        [allowed](const Element& e) {
          for (const auto& a : allowed) {
            if (a == e) return true;
          }
          return false;
        },
        [set](const Element&) { return "must be one of " + set; });
  }
  // Custom per-element rule; `requirement` completes "must ...", e.g. "be a power of 2".
  template <typename Pred>
  FieldDecl& satisfies(Pred pred, std::string requirement) {
    return each(requirement, std::move(pred),
                [requirement](const Element&) { return "must " + requirement; });
  }
  // Strings and vectors (of an optional: when set).
  FieldDecl& non_empty() {
    return whole(
        "non-empty", [](const auto& v) { return !v.empty(); },
        [](const auto&) { return std::string("must not be empty"); });
  }
  // Vectors (of an optional: when set).
  FieldDecl& size_is(size_t n) {
    return whole(
        "size " + std::to_string(n), [n](const auto& v) { return v.size() == n; },
        [n](const auto& v) {
          return "must have " + std::to_string(n) + " elements, got " + std::to_string(v.size());
        });
  }

 private:
  friend class ConfigDeclarer;
  FieldDecl(ConfigDeclarer* d, const T* value, std::string path, YAML::Mark mark, bool active,
            size_t line)
      : d_(d), value_(value), path_(std::move(path)), mark_(mark), active_(active), line_(line) {}

  template <typename B>
  static std::string fmt(const B& b) {
    static_assert(std::is_arithmetic_v<B>, "numeric bound expected");
    return config_internal::format_value(b, true);
  }

  template <typename Pred, typename Msg>
  FieldDecl& each(const std::string& constraint, Pred pred, Msg msg);
  template <typename Pred, typename Msg>
  FieldDecl& whole(const std::string& constraint, Pred pred, Msg msg);

  ConfigDeclarer* d_;
  const T* value_;
  std::string path_;
  YAML::Mark mark_;
  bool active_;  // run checks (value is loaded or given)
  size_t line_;  // describe line, or npos
};

// Passed to declare_config(); loads, validates or describes depending on the operation.
class ConfigDeclarer {
 public:
  enum class Mode { kLoad, kValidate, kDescribe };

  // Struct name for describe_config() ("MapConfig").
  void name(std::string_view type_name);

  template <typename T>
  FieldDecl<T> field(std::string_view key, T& value, std::string_view unit = {});

  // A nested struct with its own declare_config(), under `key`.
  template <typename C>
  void nested(std::string_view key, C& sub);
  // A list of nested structs. A list in YAML replaces the default list; each element
  // starts from C's defaults.
  template <typename C>
  void nested(std::string_view key, std::vector<C>& subs);

  // Cross-field rule, e.g. d.check(c.min_m < c.max_m, "min_m must be < max_m"). Reported
  // as "<struct path>: <message>"; skipped if a field of this struct already failed.
  void check(bool condition, std::string_view message);

  Mode mode() const { return ctx_->mode; }

  // ---- used by load_config() & co.; not needed in declare_config()
  struct Line {
    int depth = 0;
    std::string key;  // empty for the root header
    std::string value;
    std::string unit;
    std::string constraints;
    bool header = false;  // a struct
    std::string type_name;
  };
  struct Context {
    Mode mode = Mode::kLoad;
    std::string source;  // file name for error locations
    std::vector<std::string> errors;
    std::vector<Line> lines;
  };
  ConfigDeclarer(Context* ctx, YAML::Node node, std::string path, int depth, size_t header);
  // Reports unknown and duplicate keys of this struct (load mode).
  void finish();
  static std::string render(const std::vector<Line>& lines);

 private:
  template <typename T>
  friend class FieldDecl;

  std::string child_path(std::string_view key) const;
  void declare_key(std::string_view key);  // asserts each key is declared once
  void add_error(const std::string& path, const std::string& message, const YAML::Mark& mark);
  void add_constraint(size_t line, const std::string& constraint);
  // Looks up `key` in a map node (load mode); undefined node if absent.
  YAML::Node lookup(std::string_view key);
  size_t add_line(Line line);
  template <typename C>
  void declare_child(C& sub, const YAML::Node& node, std::string path, std::string key);

  Context* ctx_;
  YAML::Node node_;  // this struct's map (load mode); may be undefined
  std::string path_;
  int depth_;
  size_t header_;
  size_t errors_at_start_;
  std::vector<std::string> declared_;
};

// ---------------------------------------------------------------- operations

// Loads T from a YAML map node; `key_path` prefixes error messages ("mapping").
template <typename T>
Result<T> load_config(const YAML::Node& node, std::string_view key_path = {},
                      std::string_view source = {});
// Parses YAML text and loads the (dotted) `section` of it, or the whole document.
template <typename T>
Result<T> load_config_from_string(std::string_view yaml_text, std::string_view section = {});
// Loads the (dotted) `section` of a YAML file, or the whole file. A missing section gives
// the defaults. Missing files and YAML syntax errors (with line) are errors.
template <typename T>
Result<T> load_config_file(const std::string& path, std::string_view section = {});
// Re-runs every check on a config built in code.
template <typename T>
Status validate(const T& config);
// Multi-line description, one field per line with value, unit and checks; nested structs
// indented. For start-up logging.
template <typename T>
std::string describe_config(const T& config);

// YAML helpers with errors instead of exceptions.
Result<YAML::Node> load_yaml_file(const std::string& path);
Result<YAML::Node> parse_yaml(std::string_view text, std::string_view source_name = {});
// Node at a dotted path ("explorer.mapping"); an undefined node if absent; an error if an
// intermediate node is not a map.
Result<YAML::Node> find_section(const YAML::Node& root, std::string_view section);

// ---------------------------------------------------------------- implementation

template <typename T>
template <typename Pred, typename Msg>
FieldDecl<T>& FieldDecl<T>::each(const std::string& constraint, Pred pred, Msg msg) {
  if (line_ != std::string::npos) d_->add_constraint(line_, constraint);
  if (!active_) return *this;
  config_internal::for_each_element(*value_, "", [&](const Element& e, const std::string& sfx) {
    if (!pred(e)) {
      d_->add_error(path_ + sfx, msg(e) + ", got " + config_internal::format_value(e, true), mark_);
    }
  });
  return *this;
}

template <typename T>
template <typename Pred, typename Msg>
FieldDecl<T>& FieldDecl<T>::whole(const std::string& constraint, Pred pred, Msg msg) {
  if (line_ != std::string::npos) d_->add_constraint(line_, constraint);
  if (!active_) return *this;
  auto run = [&](const auto& v) {
    if (!pred(v)) d_->add_error(path_, msg(v), mark_);
  };
  if constexpr (config_internal::is_optional<T>::value) {
    if (*value_) run(**value_);
  } else {
    run(*value_);
  }
  return *this;
}

template <typename T>
FieldDecl<T> ConfigDeclarer::field(std::string_view key, T& value, std::string_view unit) {
  static_assert(config_internal::is_supported_v<T>,
                "unsupported config field type (nested structs: use nested())");
  declare_key(key);
  const std::string path = child_path(key);
  switch (ctx_->mode) {
    case Mode::kDescribe: {
      Line line;
      line.depth = depth_ + 1;
      line.key = std::string(key);
      line.value = config_internal::format_value(value, false);
      line.unit = std::string(unit);
      const size_t index = add_line(std::move(line));
      return FieldDecl<T>(this, &value, path, YAML::Mark::null_mark(), false, index);
    }
    case Mode::kValidate: {
      bool finite = true;
      if constexpr (std::is_floating_point_v<typename FieldDecl<T>::Element>) {
        config_internal::for_each_element(value, "", [&](const auto& e, const std::string& sfx) {
          if (!std::isfinite(e)) {
            add_error(path + sfx, "must be finite, got " + config_internal::format_value(e, true),
                      YAML::Mark::null_mark());
            finite = false;
          }
        });
      }
      return FieldDecl<T>(this, &value, path, YAML::Mark::null_mark(), finite, std::string::npos);
    }
    case Mode::kLoad:
      break;
  }
  using config_internal::mark_of;
  const YAML::Node n = lookup(key);
  if (!n.IsDefined()) {
    // Absent: keep the default, still check it.
    return FieldDecl<T>(this, &value, path, config_internal::mark_of(node_), true,
                        std::string::npos);
  }
  T parsed{};
  if (auto err = config_internal::decode(n, parsed)) {
    add_error(path + err->suffix, err->message, err->mark);
    return FieldDecl<T>(this, &value, path, mark_of(n), false, std::string::npos);
  }
  value = std::move(parsed);
  return FieldDecl<T>(this, &value, path, mark_of(n), true, std::string::npos);
}

template <typename C>
void ConfigDeclarer::declare_child(C& sub, const YAML::Node& node, std::string path,
                                   std::string key) {
  size_t header = std::string::npos;
  if (ctx_->mode == Mode::kDescribe) {
    Line line;
    line.depth = depth_ + 1;
    line.key = std::move(key);
    line.header = true;
    header = add_line(std::move(line));
  }
  ConfigDeclarer child(ctx_, node, std::move(path), depth_ + 1, header);
  declare_config(sub, child);
  child.finish();
}

template <typename C>
void ConfigDeclarer::nested(std::string_view key, C& sub) {
  declare_key(key);
  const YAML::Node n = lookup(key);  // undefined unless loading
  if (ctx_->mode == Mode::kLoad) {
    if (n.IsDefined() && !n.IsMap() && !n.IsNull()) {
      add_error(child_path(key), "expected a map, got " + config_internal::node_kind(n),
                config_internal::mark_of(n));
      return;
    }
  }
  declare_child(sub, n, child_path(key), std::string(key));
}

template <typename C>
void ConfigDeclarer::nested(std::string_view key, std::vector<C>& subs) {
  declare_key(key);
  const std::string path = child_path(key);
  if (ctx_->mode == Mode::kLoad) {
    const YAML::Node n = lookup(key);
    if (!n.IsDefined()) {
      // Defaults are kept; still check them.
    } else if (!n.IsSequence()) {
      add_error(path, "expected a list, got " + config_internal::node_kind(n),
                config_internal::mark_of(n));
      return;
    } else {
      std::vector<C> loaded(n.size());
      for (size_t i = 0; i < n.size(); ++i) {
        const YAML::Node item = n[i];
        const std::string item_path = path + "[" + std::to_string(i) + "]";
        if (!item.IsMap() && !item.IsNull()) {
          add_error(item_path, "expected a map, got " + config_internal::node_kind(item),
                    config_internal::mark_of(item));
          continue;
        }
        declare_child(loaded[i], item, item_path, std::string(key) + "[" + std::to_string(i) + "]");
      }
      subs = std::move(loaded);
      return;
    }
  }
  if (ctx_->mode == Mode::kDescribe && subs.empty()) {
    Line line;
    line.depth = depth_ + 1;
    line.key = std::string(key);
    line.value = "[]";
    add_line(std::move(line));
    return;
  }
  for (size_t i = 0; i < subs.size(); ++i) {
    declare_child(subs[i], YAML::Node(YAML::NodeType::Undefined),
                  path + "[" + std::to_string(i) + "]",
                  std::string(key) + "[" + std::to_string(i) + "]");
  }
}

template <typename T>
Result<T> load_config(const YAML::Node& node, std::string_view key_path, std::string_view source) {
  ConfigDeclarer::Context ctx;
  ctx.mode = ConfigDeclarer::Mode::kLoad;
  ctx.source = std::string(source);
  T config{};
  try {
    if (node.IsDefined() && !node.IsMap() && !node.IsNull()) {
      return Error{(key_path.empty() ? std::string("config") : std::string(key_path)) +
                   ": expected a map of config keys, got " + config_internal::node_kind(node)};
    }
    ConfigDeclarer d(&ctx, node, std::string(key_path), 0, std::string::npos);
    declare_config(config, d);
    d.finish();
  } catch (const YAML::Exception& e) {
    ctx.errors.push_back(std::string(key_path) + ": YAML error: " + e.what());
  }
  if (!ctx.errors.empty()) {
    std::string msg;
    for (size_t i = 0; i < ctx.errors.size(); ++i) msg += (i ? "\n" : "") + ctx.errors[i];
    return Error{std::move(msg)};
  }
  return config;
}

template <typename T>
Result<T> load_config_from_string(std::string_view yaml_text, std::string_view section) {
  Result<YAML::Node> root = parse_yaml(yaml_text);
  if (!root.ok()) return root.error();
  Result<YAML::Node> node = find_section(root.value(), section);
  if (!node.ok()) return node.error();
  return load_config<T>(node.value(), section);
}

template <typename T>
Result<T> load_config_file(const std::string& path, std::string_view section) {
  Result<YAML::Node> root = load_yaml_file(path);
  if (!root.ok()) return root.error();
  Result<YAML::Node> node = find_section(root.value(), section);
  if (!node.ok()) return Error{path + ": " + node.error().message};
  return load_config<T>(node.value(), section, path);
}

template <typename T>
Status validate(const T& config) {
  ConfigDeclarer::Context ctx;
  ctx.mode = ConfigDeclarer::Mode::kValidate;
  T copy = config;
  ConfigDeclarer d(&ctx, YAML::Node(YAML::NodeType::Undefined), "", 0, std::string::npos);
  declare_config(copy, d);
  if (!ctx.errors.empty()) {
    std::string msg;
    for (size_t i = 0; i < ctx.errors.size(); ++i) msg += (i ? "\n" : "") + ctx.errors[i];
    return Error{std::move(msg)};
  }
  return ok_status();
}

template <typename T>
std::string describe_config(const T& config) {
  ConfigDeclarer::Context ctx;
  ctx.mode = ConfigDeclarer::Mode::kDescribe;
  ConfigDeclarer::Line root;
  root.header = true;
  ctx.lines.push_back(root);
  T copy = config;
  ConfigDeclarer d(&ctx, YAML::Node(YAML::NodeType::Undefined), "", 0, 0);
  declare_config(copy, d);
  return ConfigDeclarer::render(ctx.lines);
}

}  // namespace sage::common
