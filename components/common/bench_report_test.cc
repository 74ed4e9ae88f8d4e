#include "components/common/bench_report.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace sage::common {
namespace {

TEST(BenchReport, RatioDirection) {
  BenchResult lat{"latency", 2.0, "ms", Better::kLower, "baseline", 4.0, ""};
  EXPECT_DOUBLE_EQ(*lat.ratio(), 2.0);
  BenchResult thr{"throughput", 30.0, "frames/s", Better::kHigher, "baseline", 10.0, ""};
  EXPECT_DOUBLE_EQ(*thr.ratio(), 3.0);
  BenchResult none{"x", 1.0, "ms", Better::kLower, std::nullopt, std::nullopt, ""};
  EXPECT_FALSE(none.ratio().has_value());
  BenchResult zero{"x", 1.0, "ms", Better::kHigher, "b", 0.0, ""};
  EXPECT_FALSE(zero.ratio().has_value());
}

TEST(BenchReport, JsonAndTable) {
  BenchReport r("mapping");
  r.add({"integrate_p50", 3.0, "ms", Better::kLower, "octomap", 9.0, "640x480"});
  r.add({"alone", 1.0, "ms", Better::kLower, std::nullopt, std::nullopt, ""});
  const auto j = nlohmann::json::parse(r.to_json());
  EXPECT_EQ(j["suite"], "mapping");
  ASSERT_EQ(j["results"].size(), 2u);
  EXPECT_DOUBLE_EQ(j["results"][0]["ratio"].get<double>(), 3.0);
  EXPECT_EQ(j["results"][0]["baseline"]["name"], "octomap");
  EXPECT_TRUE(j["results"][1]["baseline"].is_null());
  std::ostringstream table;
  r.print_table(table);
  EXPECT_NE(table.str().find("integrate_p50"), std::string::npos);
  EXPECT_NE(table.str().find("3x"), std::string::npos);

  const auto dir = std::filesystem::temp_directory_path() / "sage_bench_report_test";
  std::filesystem::remove_all(dir);
  const std::string path = (dir / "sub" / "report.json").string();
  r.write_json(path);
  std::ifstream f(path);
  EXPECT_EQ(nlohmann::json::parse(f)["suite"], "mapping");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace sage::common
