// TSPLIB reader for explicit-matrix instances (ATSP, TSP and SOP with
// EDGE_WEIGHT_TYPE: EXPLICIT, EDGE_WEIGHT_FORMAT: FULL_MATRIX), plus the small CSV
// tables of known optima that sit next to the benchmark files.
//
//   Result<TsplibInstance> inst = load_tsplib_file("ft53.atsp");
//   double c = inst->weight(0, 1);     // row-major FULL_MATRIX, node i -> node j
//
// Format: "KEY : value" specification lines (NAME, TYPE, COMMENT, DIMENSION,
// EDGE_WEIGHT_TYPE, EDGE_WEIGHT_FORMAT; CAPACITY, EDGE_DATA_FORMAT, NODE_COORD_TYPE,
// DISPLAY_DATA_TYPE are accepted and ignored), then EDGE_WEIGHT_SECTION with
// DIMENSION x DIMENSION numbers in free layout, then an optional EOF. TYPE: SOP has one
// extra number right after EDGE_WEIGHT_SECTION that repeats the dimension (checked). The
// numbers are read as doubles (no integer scaling); -1 entries of a SOP are precedence
// marks, interpreted by sop_problem_from_tsplib() (sop_solver.h), not here.
//
// Every error names "<source>:<line>:" and what was expected: unknown keys, missing or
// bad DIMENSION, unsupported types/formats, non-numeric or non-finite entries, a
// truncated matrix (with the count read), extra numbers after the matrix.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "components/common/result.h"

namespace sage::planning {

struct TsplibInstance {
  std::string name;             // NAME, or the file stem when absent
  std::string type;             // TYPE: "ATSP", "TSP" or "SOP"
  std::string comment;          // COMMENT (may be empty)
  int dimension = 0;            // number of nodes
  std::vector<double> weights;  // dimension x dimension, row-major: weights[i * n + j]

  double weight(int i, int j) const {
    return weights[static_cast<size_t>(i) * static_cast<size_t>(dimension) +
                   static_cast<size_t>(j)];
  }
};

// Parses TSPLIB text; `source` prefixes error messages ("ft53.atsp:12: ...").
common::Result<TsplibInstance> parse_tsplib(std::string_view text, std::string_view source);
// Reads and parses a file (errors name the path).
common::Result<TsplibInstance> load_tsplib_file(const std::string& path);

// Reads a CSV with a header line whose first column is the instance name and whose LAST
// column is a number (optima.csv: instance,dimension,optimal_tour_length;
// best_known.csv: instance,best_known_cost). Errors name the line.
common::Result<std::map<std::string, double>> load_known_values_csv(const std::string& path);

// The value for `instance_path`'s instance in the CSV `csv_name` in the same directory,
// looked up by `instance_name` and then by the file stem without its extension. nullopt
// when the CSV does not exist or has no row for it; an error when the CSV is malformed.
common::Result<std::optional<double>> find_known_value(const std::string& instance_path,
                                                       const std::string& instance_name,
                                                       const std::string& csv_name);

}  // namespace sage::planning
