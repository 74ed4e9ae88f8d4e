// The found-object report a search team hands over (`sage-mission objects --report DIR`,
// docs/missions.md "Found objects"): from the mission's found-object events (sighted, reached
// within 1.5 m / 1 m, each with its query, box, similarities and a JPEG crop), per query a
// table of the instances found, when each was sighted and reached, where, and its picture.
// Writes DIR/found.json (every event; crops by file name), DIR/report.md (the page) and
// DIR/crops/*.jpg. Each file is written to a temporary name and renamed, so a reader never
// sees a half-written one. Core (no DDS): the CLI turns FoundObject_ messages into records.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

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

// Writes the report into `dir` (created). Errors: the directory cannot be created or a file
// cannot be written (the message names it).
common::Status write_found_report(const std::string& dir, const std::string& mission_id,
                                  const std::vector<FoundRecord>& records);

// The crop file name of a record ("crops/<query>_<id>_<kind>.jpg", file-name safe).
std::string crop_file_name(const FoundRecord& r);

}  // namespace sage::mission
