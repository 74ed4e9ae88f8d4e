// End to end: sage-eval runs lockstep missions through the real processes
// (sage-sim + sage-explorer [+ sage-clip-server for SAGE], or + sage-scripted-planner, over
// DDS) and writes the paper's metrics.
// The same arguments must give the same JSON, apart from wall-clock fields.
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/harness/process_group.h"

namespace sage::testing {
namespace {

std::string test_name() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return std::string(info->test_suite_name()) + "_" + info->name();
}

nlohmann::json run_eval(ProcessGroup& g, const std::string& scene, const std::string& planner,
                        const std::string& out, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args{"--scene",  scene, "--query", "chair", "--planner", planner,
                                "--trials", "1",   "--seed",  "4",     "--out",     out};
  args.insert(args.end(), extra.begin(), extra.end());
  auto& p = g.start("sage-eval", args);
  auto r = p.wait(std::chrono::minutes(10));
  EXPECT_TRUE(r.has_value());
  EXPECT_EQ(r ? r->exit_code : -1, 0) << p.stderr_text();
  std::ifstream f(out);
  std::stringstream ss;
  ss << f.rdbuf();
  return nlohmann::json::parse(ss.str());
}

// Wall-clock fields differ between runs by nature; everything else must not.
nlohmann::json without_wall_clock(nlohmann::json j) {
  for (auto& r : j["runs"]) {
    r.erase("wall_s");
    r.erase("replan_ms");
  }
  for (auto& s : j["summary"]) s.erase("wall_s");
  return j;
}

void check_twice(const std::string& scene, const std::string& planner = "scripted") {
  ProcessGroup g(DdsTestEnv::make_private(test_name()));
  const auto dir = std::filesystem::temp_directory_path() / ("sage-" + test_name());
  std::filesystem::create_directories(dir);
  const auto a = run_eval(g, scene, planner, (dir / "a.json").string());
  const auto b = run_eval(g, scene, planner, (dir / "b.json").string());
  ASSERT_EQ(a["runs"].size(), 1u) << a.dump(2);
  const auto& run = a["runs"][0];
  EXPECT_TRUE(run["completed"].get<bool>()) << run.dump();
  EXPECT_EQ(run["collisions"], 0) << run.dump();
  EXPECT_GT(run["path_m"].get<double>(), 10.0);
  EXPECT_GT(run["total"].get<int>(), 0);
  EXPECT_LE(run["reached"]["1.0"].get<int>(), run["reached"]["1.5"].get<int>());
  EXPECT_LE(run["reached"]["1.5"].get<int>(), run["total"].get<int>());
  if (planner == "scripted") {
    // The tour visits every room: most of the reachable volume is observed.
    EXPECT_GT(run["reachable_covered"].get<double>(), 0.6) << run.dump();
  } else {
    // The explorer finishes on its own with the reachable volume observed (issue 4/7).
    EXPECT_GE(run["reachable_covered"].get<double>(), 0.95) << run.dump();
  }
  EXPECT_EQ(without_wall_clock(a), without_wall_clock(b)) << a.dump(2) << "\n---\n" << b.dump(2);
  EXPECT_TRUE(std::filesystem::exists(dir / "a_pictures"));
  std::filesystem::remove_all(dir);
}

TEST(SimEval, ScriptedMissionOnABuiltinHouseIsDeterministic) { check_twice("builtin:apartment"); }

TEST(SimEval, ScriptedMissionOnAProcthorHouseIsDeterministic) {
  const std::string data = SAGE_SHARED_DATA_DIR;
  const std::string house = data + "/procthor/houses/mq_temp_4room.json";
  if (!std::filesystem::exists(house)) GTEST_SKIP() << "no ProcTHOR data at " << data;
  check_twice("procthor:" + house + ",assets=" + data + "/procthor/asset-database.json");
}

TEST(SimEval, FalconMissionOnAProcthorHouseCoversItAndIsDeterministic) {
  const std::string data = SAGE_SHARED_DATA_DIR;
  const std::string house = data + "/procthor/houses/mq_temp_4room.json";
  if (!std::filesystem::exists(house)) GTEST_SKIP() << "no ProcTHOR data at " << data;
  check_twice("procthor:" + house + ",assets=" + data + "/procthor/asset-database.json", "falcon");
}

TEST(SimEval, QueryAgnosticPlannersFlyOnceAndAreScoredForEveryQuery) {
  ProcessGroup g(DdsTestEnv::make_private(test_name()));
  const auto dir = std::filesystem::temp_directory_path() / ("sage-" + test_name());
  std::filesystem::create_directories(dir);
  const auto j = run_eval(g, "builtin:apartment", "scripted", (dir / "q.json").string(),
                          {"--query", "tv", "--max-mission-s", "40"});
  ASSERT_EQ(j["runs"].size(), 2u) << j.dump(2);
  const auto& a = j["runs"][0];
  const auto& b = j["runs"][1];
  EXPECT_EQ(a["query"], "chair");
  EXPECT_EQ(b["query"], "tv");
  EXPECT_EQ(a["path_m"], b["path_m"]);  // one flight
  EXPECT_EQ(a["duration_s"], b["duration_s"]);
  EXPECT_EQ(a["total"], 4) << a.dump();  // the apartment's four chairs
  EXPECT_EQ(b["total"], 1) << b.dump();  // and its television
  // --resume: the finished mission is read back, not flown again.
  const auto again = run_eval(g, "builtin:apartment", "scripted", (dir / "q.json").string(),
                              {"--query", "tv", "--max-mission-s", "40", "--resume"});
  EXPECT_EQ(again["runs"], j["runs"]);
  std::filesystem::remove_all(dir);
}

// SAGE through every process (sage-sim, sage-clip-server with the oracle, sage-explorer), in
// lockstep: the same mission twice, and the explorer's object instances matched to the
// ground truth. Cut at 30 s of mission time to keep the suite short.
TEST(SimEval, SageMissionIsDeterministicAndReportsItsObjects) {
  ProcessGroup g(DdsTestEnv::make_private(test_name()));
  const auto dir = std::filesystem::temp_directory_path() / ("sage-" + test_name());
  std::filesystem::create_directories(dir);
  const std::vector<std::string> cut{"--max-mission-s", "30"};
  const auto a = run_eval(g, "builtin:apartment", "sage", (dir / "a.json").string(), cut);
  const auto b = run_eval(g, "builtin:apartment", "sage", (dir / "b.json").string(), cut);
  ASSERT_EQ(a["runs"].size(), 1u) << a.dump(2);
  const auto& run = a["runs"][0];
  EXPECT_EQ(run["planner"], "sage");
  EXPECT_EQ(run["collisions"], 0) << run.dump();
  EXPECT_GT(run["path_m"].get<double>(), 5.0) << run.dump();
  EXPECT_EQ(without_wall_clock(a), without_wall_clock(b)) << a.dump(2) << "\n---\n" << b.dump(2);
  std::ifstream f(dir / "a_pictures" / "builtin_apartment_chair_sage_0_objects.md");
  ASSERT_TRUE(f.good());
  std::stringstream ss;
  ss << f.rdbuf();
  const std::string objects = ss.str();
  EXPECT_NE(objects.find("| Id | Sim. | Norm."), std::string::npos) << objects;
  EXPECT_NE(objects.find("targets found."), std::string::npos) << objects;
  // Strong instances lie on real objects (the oracle's categories related to a chair are
  // already in the first 30 s): some row names a ground-truth object with its id.
  EXPECT_NE(objects.find(" #"), std::string::npos) << objects;
  std::ifstream fb(dir / "b_pictures" / "builtin_apartment_chair_sage_0_objects.md");
  std::stringstream sb;
  sb << fb.rdbuf();
  EXPECT_EQ(objects, sb.str());
  // The goal trace: the explorer's decisions, matched to the ground truth, the same twice;
  // its explanation and the T_1st breakdown.
  auto read = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  };
  const std::string trace = read(dir / "a_pictures" / "builtin_apartment_chair_sage_0_trace.json");
  const auto tj = nlohmann::json::parse(trace);
  ASSERT_EQ(tj["traces"].size(), 1u);
  const auto& t0 = tj["traces"][0];
  EXPECT_EQ(t0["query"], "chair");
  EXPECT_EQ(t0["targets"].size(), 4u);  // the apartment's four chairs
  ASSERT_GT(t0["decisions"].size(), 5u);
  EXPECT_EQ(t0["decisions"][0]["trigger"], "first plan");
  EXPECT_EQ(trace, read(dir / "b_pictures" / "builtin_apartment_chair_sage_0_trace.json"));
  EXPECT_NE(read(dir / "a_pictures" / "builtin_apartment_chair_sage_0_trace.md").find("T_1st:"),
            std::string::npos);
  EXPECT_NE(read(dir / "a_t1st.md").find("| builtin:apartment | chair | sage | 0 |"),
            std::string::npos);
  std::filesystem::remove_all(dir);
}

// The FTU-style baseline through every process (sage-sim, sage-detector with the oracle,
// sage-explorer --planner ftu) in lockstep: it finishes the house on its own (no frontier
// left, every chair finished), covers it, and repeats to the last digit.
TEST(SimEval, FtuMissionOnABuiltinHouseFinishesAndIsDeterministic) {
  check_twice("builtin:apartment", "ftu");
}

// ftu is closed-set: a query outside its detector's classes is not flown, and says why.
TEST(SimEval, FtuRefusesAQueryOutsideItsClosedSet) {
  ProcessGroup g(DdsTestEnv::make_private(test_name()));
  const auto dir = std::filesystem::temp_directory_path() / ("sage-" + test_name());
  std::filesystem::create_directories(dir);
  auto& p = g.start("sage-eval", {"--scene", "builtin:apartment", "--query", "plant", "--planner",
                                  "ftu", "--out", (dir / "p.json").string()});
  auto r = p.wait(std::chrono::seconds(60));
  ASSERT_TRUE(r.has_value());
  EXPECT_NE(p.stderr_text().find("ftu is closed-set: 'plant' is not one of"), std::string::npos)
      << p.stderr_text();
  EXPECT_NE(p.stderr_text().find("0 missions"), std::string::npos) << p.stderr_text();
  std::filesystem::remove_all(dir);
}

// A search-mode SAGE mission stops once it has reached a matching instance (the simulator's
// ground truth confirms a bed within 1.5 m), long before the map is complete (about 62 s).
TEST(SimEval, ASearchMissionStopsEarlyAtATarget) {
  ProcessGroup g(DdsTestEnv::make_private(test_name()));
  const auto dir = std::filesystem::temp_directory_path() / ("sage-" + test_name());
  std::filesystem::create_directories(dir);
  const auto out = (dir / "s.json").string();
  auto& p = g.start("sage-eval", {"--scene", "builtin:house", "--query", "bed", "--planner", "sage",
                                  "--mode", "search", "--trials", "1", "--out", out});
  auto r = p.wait(std::chrono::minutes(5));
  ASSERT_TRUE(r.has_value());
  ASSERT_EQ(r->exit_code, 0) << p.stderr_text();
  std::ifstream f(out);
  const auto run = nlohmann::json::parse(f)["runs"][0];
  EXPECT_TRUE(run["completed"].get<bool>()) << run.dump();
  EXPECT_LT(run["duration_s"].get<double>(), 30.0) << run.dump();
  EXPECT_GE(run["reached"]["1.5"].get<int>(), 1) << run.dump();
  EXPECT_EQ(run["collisions"], 0);
  std::ifstream log(dir / "s_pictures" / "builtin_house_bed_sage_0.log");
  std::stringstream ss;
  ss << log.rdbuf();
  EXPECT_NE(ss.str().find("FINISHED: search: 1 instance matching 'bed' reached"),
            std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST(SimEval, UnknownPlannerAndSceneAreClearErrors) {
  ProcessGroup g(DdsTestEnv::make_private(test_name()));
  auto& p = g.start("sage-eval", {"--planner", "astar", "--out", "/tmp/never.json"});
  auto r = p.wait(std::chrono::seconds(20));
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->exit_code, 2);
  EXPECT_NE(p.stderr_text().find("unknown planner 'astar'"), std::string::npos) << p.stderr_text();
  auto& s = g.start("sage-sim", {"--scene", "builtin:nowhere"});
  r = s.wait(std::chrono::seconds(20));
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->exit_code, 2);
  EXPECT_NE(s.stderr_text().find("nowhere"), std::string::npos) << s.stderr_text();
}

}  // namespace
}  // namespace sage::testing
