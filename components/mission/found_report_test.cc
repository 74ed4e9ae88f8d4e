#include "components/mission/found_report.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace sage::mission {
namespace {

FoundRecord rec(const std::string& kind, const std::string& query, uint32_t id, double t,
                std::vector<uint8_t> crop = {}) {
  FoundRecord r;
  r.mission_id = "m";
  r.kind = kind;
  r.query = query;
  r.instance_id = id;
  r.elapsed_s = t;
  r.centroid_m = Eigen::Vector3d(1, 2, 0.5);
  r.box_min_m = Eigen::Vector3d(0.5, 1.5, 0);
  r.box_max_m = Eigen::Vector3d(1.5, 2.5, 1);
  r.similarity = 0.3f;
  r.normalized_similarity = 0.9f;
  r.crop_jpeg = std::move(crop);
  return r;
}

std::string read(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST(FoundReport, RowsPerQueryInSightingOrderWithTheirReaches) {
  const std::vector<FoundRecord> rs = {rec("sighted", "bed", 7, 12.0, {1, 2, 3}),
                                       rec("sighted", "sofa", 3, 14.0),
                                       rec("sighted", "bed", 2, 13.0),
                                       rec("reached 1.5 m", "bed", 7, 20.0),
                                       rec("reached 1 m", "bed", 7, 21.5, {9}),
                                       rec("reached 1.5 m", "sofa", 9, 30.0)};
  const auto rows = summarize_found(rs);
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0].query, "bed");
  EXPECT_EQ(rows[0].instance_id, 7u);
  EXPECT_DOUBLE_EQ(rows[0].sighted_s, 12.0);
  EXPECT_EQ(rows[0].reached_1_5m_s, 20.0);
  EXPECT_EQ(rows[0].reached_1m_s, 21.5);
  EXPECT_EQ(rows[0].crop_file, "crops/bed_7_sighted.jpg") << "the sighting's picture";
  EXPECT_EQ(rows[0].size_m, Eigen::Vector3d(1, 1, 1));
  EXPECT_EQ(rows[1].instance_id, 2u);
  EXPECT_FALSE(rows[1].reached_1_5m_s.has_value());
  EXPECT_EQ(rows[2].query, "sofa");
  EXPECT_EQ(rows[3].instance_id, 9u) << "a reach without its sighting still makes a row";
  EXPECT_EQ(rows[3].reached_1_5m_s, 30.0);
}

TEST(FoundReport, WritesJsonMarkdownAndCropsAndNothingHalfWritten) {
  const auto dir = std::filesystem::temp_directory_path() / "sage_found_report_test";
  std::filesystem::remove_all(dir);
  const std::vector<FoundRecord> rs = {rec("sighted", "fire extinguisher", 4, 5.0, {0xff, 0xd8}),
                                       rec("reached 1 m", "fire extinguisher", 4, 9.0)};
  ASSERT_TRUE(write_found_report(dir.string(), "m1", rs).ok());
  EXPECT_EQ(read(dir / "crops/fire_extinguisher_4_sighted.jpg"), std::string("\xff\xd8", 2));
  const auto j = nlohmann::json::parse(read(dir / "found.json"));
  EXPECT_EQ(j["format"], "sage-found-report");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["mission_id"], "m1");
  ASSERT_EQ(j["events"].size(), 2u);
  EXPECT_EQ(j["events"][0]["crop"], "crops/fire_extinguisher_4_sighted.jpg");
  EXPECT_TRUE(j["events"][1]["crop"].is_null());
  const std::string md = read(dir / "report.md");
  EXPECT_NE(md.find("## 'fire extinguisher'"), std::string::npos) << md;
  EXPECT_NE(md.find("| 4 | 5.0 | - | 9.0 | (1.00, 2.00, 0.50) |"), std::string::npos) << md;
  EXPECT_NE(md.find("![fire extinguisher 4](crops/fire_extinguisher_4_sighted.jpg)"),
            std::string::npos);
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    EXPECT_NE(e.path().extension(), ".tmp") << "left behind: " << e.path();
  }
  // Nothing found: a page that says so. An unwritable directory: a clear error.
  ASSERT_TRUE(write_found_report(dir.string(), "m2", {}).ok());
  EXPECT_NE(read(dir / "report.md").find("Nothing was found."), std::string::npos);
  const auto err = write_found_report("/proc/sage-no-such-dir", "m", rs);
  ASSERT_FALSE(err.ok());
  EXPECT_NE(err.error().message.find("/proc/sage-no-such-dir"), std::string::npos);
  std::filesystem::remove_all(dir);
}

// The picture: free white, obstacles black (not the floor), unknown grey, +y up; a found
// box outlined in its query's colour, filled once reached within 1 m.
TEST(FoundReport, TopDownPictureOfTheMapAndTheFoundBoxes) {
  auto td = make_top_down(Eigen::Vector2d(0, 0), Eigen::Vector2d(2, 1), 0.1);
  ASSERT_TRUE(td.ok());
  EXPECT_EQ(td->width, 20u);
  EXPECT_EQ(td->height, 10u);
  add_box(*td, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 1, 1), false);           // free
  add_box(*td, Eigen::Vector3d(0.5, 0.5, 0), Eigen::Vector3d(0.6, 0.6, 1.0), true);  // wall
  add_box(*td, Eigen::Vector3d(1.5, 0, 0), Eigen::Vector3d(2, 1, 0.1), true);        // floor
  add_box(*td, Eigen::Vector3d(0.5, 0.5, 0), Eigen::Vector3d(0.6, 0.6, 1.0), false);
  EXPECT_EQ(td->cells[0], 1);
  EXPECT_EQ(td->cells[5 * 20 + 5], 2) << "free never overwrites an obstacle";
  EXPECT_EQ(td->cells[5 * 20 + 16], 0) << "the floor is not an obstacle";
  FoundSummary chair;
  chair.query = "chair";
  chair.centroid_m = Eigen::Vector3d(1.55, 0.55, 0.5);
  chair.size_m = Eigen::Vector3d(0.3, 0.3, 0.5);
  chair.reached_1m_s = 3.0;
  const auto img = render_top_down(*td, {chair}, {"door", "chair"}, 4);
  ASSERT_EQ(img.width, 80u);
  ASSERT_EQ(img.height, 40u);
  auto px = [&](uint32_t x, uint32_t y) {
    const uint8_t* p = img.data.data() + static_cast<size_t>(y) * img.step + x * 3;
    return std::array<uint8_t, 3>{p[0], p[1], p[2]};
  };
  EXPECT_EQ(px(2, 38), (std::array<uint8_t, 3>{255, 255, 255}));  // cell (0, 0): bottom left
  EXPECT_EQ(px(22, 18), (std::array<uint8_t, 3>{0, 0, 0}));       // cell (5, 5)
  EXPECT_EQ(px(78, 2), (std::array<uint8_t, 3>{70, 70, 70}));     // unknown
  EXPECT_EQ(px(62, 18), query_colour(1)) << "the chair, reached: filled in its colour";
  EXPECT_NE(query_colour(0), query_colour(1));
  EXPECT_FALSE(make_top_down(Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 1), 0.1).ok());
  EXPECT_FALSE(make_top_down(Eigen::Vector2d(0, 0), Eigen::Vector2d(1000, 1), 0.1).ok());
}

}  // namespace
}  // namespace sage::mission
