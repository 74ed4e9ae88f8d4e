#include "sim/scene/categories.h"

#include <cctype>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#ifndef SAGE_SIM_DATA_DIR
#define SAGE_SIM_DATA_DIR "sim/data"
#endif

namespace sage::sim {
namespace {

// "DiningTable" -> "dining table", "TV" -> "tv", "TVStand" -> "tv stand".
std::string split_camel(std::string_view name) {
  std::string out;
  for (size_t i = 0; i < name.size(); ++i) {
    const char c = name[i];
    const bool upper = std::isupper(static_cast<unsigned char>(c)) != 0;
    if (upper && i > 0) {
      const bool prev_lower = std::islower(static_cast<unsigned char>(name[i - 1])) != 0;
      const bool next_lower =
          i + 1 < name.size() && std::islower(static_cast<unsigned char>(name[i + 1])) != 0;
      const bool prev_upper = std::isupper(static_cast<unsigned char>(name[i - 1])) != 0;
      if (prev_lower || (prev_upper && next_lower)) out.push_back(' ');
    }
    out.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
  }
  return out;
}

std::vector<std::string> read_string_list(const YAML::Node& node) {
  std::vector<std::string> out;
  if (!node) return out;
  for (const auto& item : node) out.push_back(item.as<std::string>());
  return out;
}

}  // namespace

std::string normalize_query(std::string_view query) {
  std::string s;
  for (char c : query) {
    if (c == '_' || c == '-' || std::isspace(static_cast<unsigned char>(c))) {
      if (!s.empty() && s.back() != ' ') s.push_back(' ');
    } else {
      s.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
    }
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  for (const char* article : {"a ", "an ", "the "}) {
    const std::string a(article);
    if (s.rfind(a, 0) == 0) {
      s = s.substr(a.size());
      break;
    }
  }
  return s;
}

std::string sim_data_dir() {
  if (const char* env = std::getenv("SAGE_SIM_DATA_DIR"); env != nullptr && *env != '\0') {
    return env;
  }
  return SAGE_SIM_DATA_DIR;
}

Result<CategoryTable> CategoryTable::load(const std::string& yaml_path) {
  std::ifstream in(yaml_path);
  if (!in) return Error{"cannot open category table '" + yaml_path + "'"};
  std::stringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), yaml_path);
}

Result<CategoryTable> CategoryTable::parse(const std::string& yaml_text,
                                           const std::string& origin) {
  CategoryTable table;
  try {
    const YAML::Node root = YAML::Load(yaml_text);
    for (const char* section : {"categories", "others"}) {
      const YAML::Node list = root[section];
      if (!list) continue;
      if (!list.IsSequence()) {
        return Error{origin + ": '" + section + "' must be a list"};
      }
      for (size_t i = 0; i < list.size(); ++i) {
        const YAML::Node n = list[i];
        const std::string where = origin + ": " + section + "[" + std::to_string(i) + "]";
        if (!n["name"]) return Error{where + ": missing 'name'"};
        CategoryInfo info;
        info.name = n["name"].as<std::string>();
        if (table.by_name_.count(info.name) != 0) {
          return Error{where + ": duplicate category '" + info.name + "'"};
        }
        info.procthor_types = read_string_list(n["procthor"]);
        if (n["related"]) info.related_group = n["related"].as<std::string>();
        if (n["size"]) {
          const auto v = n["size"].as<std::vector<double>>();
          if (v.size() != 3 || v[0] <= 0 || v[1] <= 0 || v[2] <= 0) {
            return Error{where + ".size: expected 3 positive numbers"};
          }
          info.typical_size = {v[0], v[1], v[2]};
        }
        std::set<std::string> phrases;
        for (const auto& s : read_string_list(n["synonyms"])) phrases.insert(normalize_query(s));
        phrases.insert(split_camel(info.name));
        phrases.insert(normalize_query(info.name));
        std::set<std::string> plurals;
        for (const auto& p : phrases) {
          if (!p.empty() && p.back() != 's') plurals.insert(p + "s");
        }
        phrases.insert(plurals.begin(), plurals.end());
        info.synonyms.assign(phrases.begin(), phrases.end());
        table.by_name_[info.name] = table.categories_.size();
        for (const auto& t : info.procthor_types) table.by_procthor_[t] = info.name;
        for (const auto& p : info.synonyms) table.by_phrase_[p].insert(info.name);
        table.categories_.push_back(std::move(info));
      }
    }
  } catch (const YAML::Exception& e) {
    return Error{origin + ": YAML error: " + e.what()};
  }
  if (table.categories_.empty()) return Error{origin + ": no categories"};
  return table;
}

const CategoryTable& CategoryTable::default_table() {
  static std::once_flag once;
  static std::unique_ptr<CategoryTable> table;
  std::call_once(once, [] {
    auto r = CategoryTable::load(sim_data_dir() + "/categories.yaml");
    if (!r.ok()) throw std::runtime_error("sage::sim category table: " + r.error().message);
    table = std::make_unique<CategoryTable>(std::move(r).value());
  });
  return *table;
}

const CategoryInfo* CategoryTable::find(std::string_view canonical_name) const {
  const auto it = by_name_.find(canonical_name);
  return it == by_name_.end() ? nullptr : &categories_[it->second];
}

std::optional<std::string> CategoryTable::from_procthor_type(std::string_view object_type) const {
  const auto it = by_procthor_.find(object_type);
  if (it != by_procthor_.end()) return it->second;
  if (by_name_.count(object_type) != 0) return std::string(object_type);
  return std::nullopt;
}

std::set<std::string> CategoryTable::relevant_categories(std::string_view query) const {
  const std::string q = normalize_query(query);
  std::set<std::string> out;
  if (q.empty()) return out;
  if (const auto it = by_phrase_.find(q); it != by_phrase_.end()) return it->second;
  // Plurals not listed explicitly: "boxes" -> "box", "shelves" handled by synonyms.
  for (const std::string_view suffix : {"es", "s"}) {
    if (q.size() > suffix.size() && q.ends_with(suffix)) {
      const auto it = by_phrase_.find(q.substr(0, q.size() - suffix.size()));
      if (it != by_phrase_.end()) return it->second;
    }
  }
  if (by_name_.count(std::string(query)) != 0) out.insert(std::string(query));
  return out;
}

Result<std::set<std::string>> CategoryTable::relevant_categories(
    std::string_view query, const std::vector<std::string>& targets) const {
  if (targets.empty()) return relevant_categories(query);
  std::set<std::string> out;
  for (const auto& t : targets) {
    if (find(t) != nullptr) {
      out.insert(t);
      continue;
    }
    const auto s = relevant_categories(t);
    if (s.empty()) return Error{"unknown target category '" + t + "'"};
    out.insert(s.begin(), s.end());
  }
  return out;
}

std::vector<std::string> CategoryTable::related(std::string_view canonical_name) const {
  std::vector<std::string> out;
  const CategoryInfo* info = find(canonical_name);
  if (info == nullptr || info->related_group.empty()) return out;
  for (const auto& c : categories_) {
    if (c.related_group == info->related_group && c.name != info->name) out.push_back(c.name);
  }
  return out;
}

std::optional<Eigen::Vector3d> CategoryTable::typical_size(std::string_view canonical_name) const {
  const CategoryInfo* info = find(canonical_name);
  if (info == nullptr) return std::nullopt;
  return info->typical_size;
}

std::set<std::string> relevant_categories(std::string_view query) {
  return CategoryTable::default_table().relevant_categories(query);
}

}  // namespace sage::sim
