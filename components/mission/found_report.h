// The found-object report a search team hands over (`sage-mission objects --report DIR`,
// docs/missions.md "Found objects"): from the mission's found-object events (sighted, reached
// within 1.5 m / 1 m, each with its query, box, similarities and a JPEG crop), per query a
// table of the instances found, when each was sighted and reached, where, and its picture.
// Writes DIR/found.json (every event; crops by file name), DIR/report.md (the page) and
// DIR/crops/*.jpg. Each file is written to a temporary name and renamed, so a reader never
// sees a half-written one. Core (no DDS): the CLI turns FoundObject_ messages into records.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "components/common/image.h"
#include "components/common/result.h"

namespace sage::mission {

struct FoundRecord {
  std::string mission_id;
  std::string kind;  // "sighted" | "reached 1.5 m" | "reached 1 m"
  uint32_t instance_id = 0;
  std::string query;
  double elapsed_s = 0.0;
  Eigen::Vector3d centroid_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d box_min_m = Eigen::Vector3d::Zero(), box_max_m = Eigen::Vector3d::Zero();
  float similarity = 0.0f, normalized_similarity = 0.0f;
  std::vector<uint8_t> crop_jpeg;  // empty: none
};

// One row of the report: an instance found for a query.
struct FoundSummary {
  std::string query;
  uint32_t instance_id = 0;
  double sighted_s = 0.0;
  std::optional<double> reached_1_5m_s, reached_1m_s;
  Eigen::Vector3d centroid_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d size_m = Eigen::Vector3d::Zero();
  float similarity = 0.0f, normalized_similarity = 0.0f;  // at the sighting
  std::string crop_file;  // relative to the report directory ("" without a crop)
};

// Rows in query order of first appearance, then by sighting time (ties: instance id). A
// reach without a sighting (an incomplete event stream) still makes a row.
std::vector<FoundSummary> summarize_found(const std::vector<FoundRecord>& records);

// A top-down view of the explorer's map: cells of cell_m over [min_x, min_x + width cell_m) x
// [min_y, ...), row 0 at min y; 0 unknown, 1 free, 2 occupied (an obstacle at some height).
struct TopDown {
  double min_x_m = 0.0, min_y_m = 0.0, cell_m = 0.1;
  uint32_t width = 0, height = 0;
  std::vector<uint8_t> cells;
};
// An empty (unknown) top-down over the xy box, at most 4096 cells a side.
common::Result<TopDown> make_top_down(const Eigen::Vector2d& min_m, const Eigen::Vector2d& max_m,
                                      double cell_m);
// Marks the cells under a map box: occupied ones (obstacles between 0.15 m and 2 m high: not
// the floor, not the ceiling) win over free ones, free over unknown.
void add_box(TopDown& map, const Eigen::Vector3d& min_m, const Eigen::Vector3d& max_m,
             bool occupied);
// The colour of a query in the picture (a fixed palette, by the query's index).
std::array<uint8_t, 3> query_colour(size_t query_index);
// An rgb8 picture (north up: +y at the top) of the map: unknown dark grey, free white,
// obstacles black; each found instance's box outlined in its query's colour, filled when it
// was reached within 1 m. `queries` gives the colour order.
common::Image render_top_down(const TopDown& map, const std::vector<FoundSummary>& rows,
                              const std::vector<std::string>& queries, uint32_t px_per_cell);

// Writes the report into `dir` (created); with a top-down picture (PNG bytes) also
// DIR/topdown.png, shown on the page with the queries' colours. Errors: the directory cannot
// be created or a file cannot be written (the message names it).
common::Status write_found_report(const std::string& dir, const std::string& mission_id,
                                  const std::vector<FoundRecord>& records,
                                  const std::vector<uint8_t>* topdown_png = nullptr);

// The crop file name of a record ("crops/<query>_<id>_<kind>.jpg", file-name safe).
std::string crop_file_name(const FoundRecord& r);

}  // namespace sage::mission
