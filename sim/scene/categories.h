// Object category table: canonical categories, query synonyms, ProcTHOR objectType
// mapping, typical sizes and "related" groups. Loaded from sim/data/categories.yaml.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "sim/scene/scene.h"

namespace sage::sim {

struct CategoryInfo {
  std::string name;                   // canonical, e.g. "DiningTable"
  std::vector<std::string> synonyms;  // normalised query phrases (incl. automatic ones)
  std::vector<std::string> procthor_types;
  Eigen::Vector3d typical_size = Eigen::Vector3d::Constant(0.3);  // m: width, depth, height
  std::string related_group;                                      // "" = none
};

class CategoryTable {
 public:
  // Parses the YAML file (format: see sim/data/categories.yaml).
  static Result<CategoryTable> load(const std::string& yaml_path);
  static Result<CategoryTable> parse(const std::string& yaml_text, const std::string& origin);
  // The project's table (sim_data_dir()/categories.yaml), loaded once; throws
  // std::runtime_error if it cannot be read (a broken installation).
  static const CategoryTable& default_table();

  const std::vector<CategoryInfo>& categories() const { return categories_; }
  const CategoryInfo* find(std::string_view canonical_name) const;
  // Canonical category for a ProcTHOR objectType; nullopt if the type is unknown.
  std::optional<std::string> from_procthor_type(std::string_view object_type) const;
  // Categories a query targets: every category whose canonical name or a synonym equals
  // the normalised query (lower case, '_'/'-' -> ' ', articles "a/an/the" dropped, a plural
  // "s"/"es" also tried). Related categories are NOT included. Empty if nothing matches.
  std::set<std::string> relevant_categories(std::string_view query) const;
  // Same, but an explicit non-empty `targets` list (canonical names or synonyms, e.g. from
  // `--targets Chair,ArmChair`) overrides the query. Unknown target names are an error.
  Result<std::set<std::string>> relevant_categories(std::string_view query,
                                                    const std::vector<std::string>& targets) const;
  // Other categories in the same related group (not including `canonical_name`).
  std::vector<std::string> related(std::string_view canonical_name) const;
  // Typical size, or nullopt for unknown categories.
  std::optional<Eigen::Vector3d> typical_size(std::string_view canonical_name) const;

 private:
  std::vector<CategoryInfo> categories_;
  std::map<std::string, size_t, std::less<>> by_name_;
  std::map<std::string, std::string, std::less<>> by_procthor_;
  std::map<std::string, std::set<std::string>, std::less<>> by_phrase_;
};

// Lower case, trims, collapses whitespace, '_' and '-' -> ' ', drops leading articles.
std::string normalize_query(std::string_view query);

// Directory of the simulator's data files: env SAGE_SIM_DATA_DIR if set, else the
// compile-time source path (sim/data).
std::string sim_data_dir();

// Shorthand for CategoryTable::default_table().relevant_categories(query).
std::set<std::string> relevant_categories(std::string_view query);

}  // namespace sage::sim
