// Multi-process transport tests: separate processes on a private DDS domain +
// discovery tag, exactly as the product's processes talk.
#include <chrono>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/harness/process_group.h"

namespace sage::testing {
namespace {

using std::chrono::seconds;

std::string test_name() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return std::string(info->test_suite_name()) + "_" + info->name();
}

nlohmann::json last_json_line(const std::string& text) {
  std::istringstream in(text);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty() && line.front() == '{') last = line;
  }
  return last.empty() ? nlohmann::json() : nlohmann::json::parse(last);
}

// A 640x480 16UC1 depth stream and odometry from one process to another, content
// checked bit-exact, with one of each malformed input half-way: each is rejected
// with one log line and a counter, and the stream goes on.
TEST(TransportMultiprocess, DepthAndOdometryBitExactWithMalformedInputs) {
  ProcessGroup group(DdsTestEnv::make_private(test_name()));
  auto& sub = group.start("sage-test-subscriber", {"--expect", "60", "--malformed",
                                                   "--timeout-s", "60"});
  auto& pub = group.start("sage-test-publisher", {"--count", "60", "--rate-hz", "30",
                                                  "--malformed", "--wait-readers", "1"});
  auto sr = sub.wait(std::chrono::seconds(90));
  ASSERT_TRUE(sr.has_value()) << "subscriber did not finish";
  auto pr = pub.wait(std::chrono::seconds(10));
  const std::string sub_out = sub.stdout_text(), sub_err = sub.stderr_text();
  EXPECT_EQ(sr->exit_code, 0) << sub_out << "\n" << sub_err << "\npublisher:\n"
                              << pub.stderr_text();
  ASSERT_TRUE(pr.has_value());
  EXPECT_EQ(pr->exit_code, 0) << pub.stderr_text();

  auto j = last_json_line(sub_out);
  ASSERT_FALSE(j.is_null()) << sub_out;
  EXPECT_EQ(j["corrupt"], 0);
  EXPECT_EQ(j["odom_wrong"], 0);
  EXPECT_TRUE(j["got_last"].get<bool>());
  EXPECT_GE(j["depth_unique"].get<int>(), 57);  // reliable; a loaded CI box may overwrite <5%
  EXPECT_EQ(j["rejected"]["data length"], 1);
  EXPECT_EQ(j["rejected"]["unknown encoding"], 1);
  EXPECT_EQ(j["rejected"]["bad quaternion"], 2);
  EXPECT_EQ(j["rejected"]["empty grid"], 1);
  // One log line per reason, not one per occurrence.
  size_t quaternion_lines = 0;
  const std::string needle = "rejected odometry: bad quaternion";
  for (size_t p = sub_err.find(needle); p != std::string::npos; p = sub_err.find(needle, p + 1)) {
    ++quaternion_lines;
  }
  EXPECT_EQ(quaternion_lines, 1u) << sub_err;
}

// A publisher with another discovery tag on the same domain is invisible.
TEST(TransportMultiprocess, DiscoveryTagIsolatesParallelRuns) {
  ProcessGroup group(DdsTestEnv::make_private(test_name()));
  auto& sub = group.start("sage-test-subscriber", {"--expect", "30", "--timeout-s", "40"});
  // Same domain, another tag, another frame id: must never reach the subscriber.
  auto& foreign = group.start("sage-test-publisher",
                              {"--count", "0", "--rate-hz", "30", "--frame-id", "foreign"},
                              {{"SAGE_DDS_TAG", group.env().tag + "_other"}});
  auto& pub = group.start("sage-test-publisher", {"--count", "30", "--rate-hz", "30",
                                                  "--wait-readers", "1"});
  auto sr = sub.wait(std::chrono::seconds(60));
  ASSERT_TRUE(sr.has_value());
  EXPECT_EQ(sr->exit_code, 0) << sub.stdout_text() << sub.stderr_text();
  auto j = last_json_line(sub.stdout_text());
  EXPECT_EQ(j["foreign"], 0) << j.dump();
  EXPECT_TRUE(foreign.running()) << foreign.stderr_text();
  pub.wait(std::chrono::seconds(10));
}

// `sage topic echo` shows the live depth stream of a running publisher: header,
// sizes, and a summary of the payload instead of its bytes.
// Names that share a long prefix (every ProcTHOR mission of an evaluation begins with the
// same house path) get tags of their own; the same name the same tag.
TEST(DdsTestEnv, NamesWithACommonPrefixGetTheirOwnTags) {
  const std::string prefix = "eval_procthor__work_shared_data_procthor_houses_zg_houses20_";
  const DdsTestEnv a = DdsTestEnv::make_private(prefix + "house_2_sofa_semantics_0");
  const DdsTestEnv b = DdsTestEnv::make_private(prefix + "house_2_toilet_semantics_0");
  EXPECT_NE(a.tag, b.tag);
  EXPECT_EQ(a.tag, DdsTestEnv::make_private(prefix + "house_2_sofa_semantics_0").tag);
  EXPECT_GE(a.domain_id, 1u);
  EXPECT_LE(a.domain_id, 230u);
}

TEST(TransportMultiprocess, TopicEchoShowsTheDepthStream) {
  ProcessGroup group(DdsTestEnv::make_private(test_name()));
  group.start("sage-test-publisher", {"--count", "0", "--rate-hz", "20"});
  auto& echo = group.start("sage-topic", {"echo", "rt/sage/camera/depth", "--count", "2",
                                          "--json", "--timeout-s", "20"});
  auto r = echo.wait(std::chrono::seconds(40));
  ASSERT_TRUE(r.has_value());
  ASSERT_EQ(r->exit_code, 0) << echo.stderr_text();
  std::istringstream in(echo.stdout_text());
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    auto j = nlohmann::json::parse(line);
    EXPECT_EQ(j["height"], 480);
    EXPECT_EQ(j["width"], 640);
    EXPECT_EQ(j["encoding"], "16UC1");
    EXPECT_EQ(j["step"], 1280);
    EXPECT_EQ(j["header"]["frame_id"], "sage_depth_optical");
    EXPECT_EQ(j["data"]["length"], 614400) << line;
    EXPECT_LT(line.size(), 2000u) << "payload bytes were printed";
    ++n;
  }
  EXPECT_EQ(n, 2);

  // Text mode, like ros2 topic echo.
  auto& text = group.start("sage-topic", {"echo", "/sage/camera/depth", "--count", "1"});
  ASSERT_TRUE(text.wait(std::chrono::seconds(30)).has_value());
  EXPECT_NE(text.stdout_text().find("encoding: 16UC1"), std::string::npos) << text.stdout_text();
  EXPECT_NE(text.stdout_text().find("614400"), std::string::npos);
}

TEST(TransportMultiprocess, TopicEchoFailsClearlyWithoutAPublisher) {
  ProcessGroup group(DdsTestEnv::make_private(test_name()));
  auto& echo = group.start("sage-topic", {"echo", "rt/sage/odometry", "--timeout-s", "1"});
  auto r = echo.wait(std::chrono::seconds(20));
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->exit_code, 1);
  EXPECT_NE(echo.stderr_text().find("no sample on rt/sage/odometry"), std::string::npos)
      << echo.stderr_text();
  auto& bad = group.start("sage-topic", {"echo", "rt/not/a/topic", "--timeout-s", "1"});
  r = bad.wait(std::chrono::seconds(20));
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->exit_code, 2);
  EXPECT_NE(bad.stderr_text().find("not a SAGE topic"), std::string::npos) << bad.stderr_text();
}

}  // namespace
}  // namespace sage::testing
