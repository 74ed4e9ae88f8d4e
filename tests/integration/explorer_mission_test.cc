// sage-explorer as a process: driven by sage-mission over DDS, alone (commands, refusals,
// stop), with sage-clip-server (SAGE query and SET_QUERY) and against the lockstep simulator (a
// whole FALCON mission started from the CLI, the map written as an OctoMap .bt that loads back).
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "components/mapping/octomap_io.h"
#include "sim/scene/scene.h"
#include "tests/harness/process_group.h"

namespace sage::testing {
namespace {

std::string test_name() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return std::string(info->test_suite_name()) + "_" + info->name();
}

// Latest status as JSON (sage-mission status --json prints one object per line).
nlohmann::json status(ProcessGroup& g) {
  auto& p = g.start("sage-mission", {"status", "--json", "--timeout-s", "10"});
  auto r = p.wait(std::chrono::seconds(30));
  EXPECT_TRUE(r && r->exit_code == 0) << p.stderr_text();
  std::istringstream lines(p.stdout_text());
  std::string line, last;
  while (std::getline(lines, line)) {
    if (!line.empty()) last = line;
  }
  return last.empty() ? nlohmann::json{} : nlohmann::json::parse(last);
}

int run(ProcessGroup& g, const std::vector<std::string>& args, std::string* err = nullptr,
        std::chrono::seconds timeout = std::chrono::seconds(60)) {
  auto& p = g.start("sage-mission", args);
  auto r = p.wait(timeout);
  if (err) *err = p.stderr_text() + p.stdout_text();
  return r ? r->exit_code : -1;
}

TEST(ExplorerProcess, CommandsRefusalsAndStop) {
  ProcessGroup g(DdsTestEnv::make_private(test_name()));
  auto& ex = g.start("sage-explorer", {});
  ASSERT_TRUE(ex.wait_for_output("waiting for a START command", std::chrono::seconds(20)))
      << ex.stderr_text();
  // A valid mission without sensors waits in INIT; STOP ends it.
  EXPECT_EQ(run(g, {"start", "--query", "chair", "--planner", "falcon", "--id", "m1", "--box",
                    "0,0,0,6,6,3", "--timeout-s", "10"}),
            0);
  ASSERT_TRUE(ex.wait_for_output("mission 'm1' started", std::chrono::seconds(20)));
  // A second START while m1 runs: refused, logged once, m1 goes on.
  EXPECT_EQ(run(g, {"start", "--query", "chair", "--planner", "sage", "--id", "m2", "--box",
                    "0,0,0,6,6,3", "--timeout-s", "10"}),
            0);
  ASSERT_TRUE(ex.wait_for_output("START refused", std::chrono::seconds(20))) << ex.stderr_text();
  auto s = status(g);
  EXPECT_EQ(s["mission_id"], "m1");
  EXPECT_EQ(s["planner"], "falcon");
  EXPECT_EQ(s["state"], 1) << s.dump();  // INIT
  EXPECT_EQ(run(g, {"stop", "--id", "m1", "--timeout-s", "10"}), 0);
  ASSERT_TRUE(ex.wait_for_output("STOPPED", std::chrono::seconds(20))) << ex.stderr_text();
  EXPECT_EQ(status(g)["state"], 6);                                   // STOPPED
  EXPECT_FALSE(ex.wait(std::chrono::milliseconds(100)).has_value());  // still running
}

// Keep-out zones travel with START over DDS and become map obstacles; a malformed one is
// refused by the CLI before anything is sent.
TEST(ExplorerProcess, KeepOutZonesArriveWithStart) {
  ProcessGroup g(DdsTestEnv::make_private(test_name()));
  auto& ex = g.start("sage-explorer", {});
  ASSERT_TRUE(ex.wait_for_output("waiting for a START command", std::chrono::seconds(20)))
      << ex.stderr_text();
  std::string err;
  EXPECT_EQ(run(g,
                {"start", "--planner", "falcon", "--box", "0,0,0,6,6,3", "--keep-out",
                 "1,1,0,2,1,3", "--timeout-s", "10"},
                &err),
            2);
  EXPECT_NE(err.find("--keep-out: "), std::string::npos) << err;
  EXPECT_EQ(
      run(g, {"start", "--planner", "falcon", "--id", "k1", "--box", "0,0,0,6,6,3", "--keep-out",
              "1,1,0,2,2,3", "--keep-out", "4,4,0,5,5,1.5", "--timeout-s", "10"}),
      0);
  ASSERT_TRUE(ex.wait_for_output("keep-out box 2: [4.00, 4.00, 0.00] - [5.00, 5.00, 1.50] m",
                                 std::chrono::seconds(20)))
      << ex.stderr_text();
  // 10 x 10 x 30 + 10 x 10 x 15 voxels of 0.1 m.
  ASSERT_TRUE(ex.wait_for_output("keep-out: 2 zones, 4500 map voxels held as obstacles",
                                 std::chrono::seconds(5)))
      << ex.stderr_text();
  EXPECT_EQ(run(g, {"stop", "--id", "k1", "--timeout-s", "10"}), 0);
}

// A lockstep FALCON mission on the apartment with a keep-out zone in a corner and a 25 s
// time budget (the whole map takes about 54 s): the vehicle turns back in time and the
// mission FINISHES at the start within the budget, without a collision.
TEST(ExplorerProcess, ABudgetedMissionWithAKeepOutZoneEndsAtTheStartInTime) {
  ProcessGroup g(DdsTestEnv::make_private(test_name()));
  const auto dir = std::filesystem::temp_directory_path() / ("sage-" + test_name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto result = dir / "run.json";
  auto& simp = g.start(
      "sage-sim", {"--scene", "builtin:apartment", "--planner", "falcon", "--lockstep", "--require",
                   "sage-explorer", "--max-mission-s", "60", "--result-out", result.string()});
  auto& ex = g.start("sage-explorer",
                     {"--lockstep", "--exit-when-done", "--start", "--box", "0,0,0,11.2,10,2.6",
                      "--planner", "falcon", "--keep-out", "0,0,0,2,2,2.6", "--budget-s", "25"});
  auto sr = simp.wait(std::chrono::minutes(5));
  ASSERT_TRUE(sr.has_value()) << simp.stderr_text();
  auto er = ex.wait(std::chrono::seconds(30));
  ASSERT_TRUE(er.has_value()) << "explorer did not exit after the mission";
  const std::string log = ex.stderr_text() + ex.stdout_text();
  EXPECT_NE(log.find("keep-out: 1 zones"), std::string::npos) << log;
  EXPECT_NE(log.find("FINISHED: returned to the start for the time budget"), std::string::npos)
      << log;
  std::ifstream f(result);
  ASSERT_TRUE(f.good());
  const auto run_json = nlohmann::json::parse(f)["runs"][0];
  EXPECT_TRUE(run_json["completed"].get<bool>()) << run_json.dump();
  EXPECT_LE(run_json["duration_s"].get<double>(), 25.0) << run_json.dump();
  EXPECT_EQ(run_json["collisions"], 0);
  std::filesystem::remove_all(dir);
}

TEST(ExplorerProcess, CliStartsAFalconMissionAgainstTheSimulator) {
  ProcessGroup g(DdsTestEnv::make_private(test_name()));
  const auto dir = std::filesystem::temp_directory_path() / ("sage-" + test_name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string scene = "builtin:apartment";
  auto loaded = sim::load_scene(scene);
  ASSERT_TRUE(loaded.ok());
  const auto& b = loaded->task_box;
  std::ostringstream box;
  box << b.min.x() << "," << b.min.y() << "," << b.min.z() << "," << b.max.x() << "," << b.max.y()
      << "," << b.max.z();
  const auto result = dir / "run.json";
  const auto map = dir / "map.bt";
  auto& simp = g.start(
      "sage-sim", {"--scene", scene, "--planner", "falcon", "--lockstep", "--require",
                   "sage-explorer", "--max-mission-s", "400", "--result-out", result.string()});
  auto& ex =
      g.start("sage-explorer", {"--lockstep", "--exit-when-done", "--map-out", map.string()});
  ASSERT_TRUE(ex.wait_for_output("waiting for a START command", std::chrono::seconds(30)));
  std::string out;
  const int rc = run(g,
                     {"start", "--query", "chair", "--planner", "falcon", "--id", "cli", "--box",
                      box.str(), "--wait", "--timeout-s", "30"},
                     &out, std::chrono::minutes(5));  // ~30 s alone; a loaded CI machine is slower
  EXPECT_EQ(rc, 0) << out;                            // 0 = FINISHED
  auto sr = simp.wait(std::chrono::minutes(5));
  ASSERT_TRUE(sr.has_value());
  EXPECT_EQ(sr->exit_code, 0) << simp.stderr_text();
  auto er = ex.wait(std::chrono::seconds(30));
  ASSERT_TRUE(er.has_value()) << "explorer did not exit after the mission";
  EXPECT_EQ(er->exit_code, 0) << ex.stderr_text();
  std::ifstream f(result);
  ASSERT_TRUE(f.good());
  const auto run_json = nlohmann::json::parse(f)["runs"][0];
  EXPECT_TRUE(run_json["completed"].get<bool>()) << run_json.dump();
  EXPECT_EQ(run_json["collisions"], 0);
  EXPECT_GE(run_json["reachable_covered"].get<double>(), 0.95) << run_json.dump();
  // The map at mission end loads back with OctoMap's format.
  mapping::VoxelMapConfig mc;
  mc.box_min_m = b.min;
  mc.box_max_m = b.max;
  auto loaded_map = mapping::VoxelMap::create(mc);
  ASSERT_TRUE(loaded_map.ok());
  auto st = mapping::load_bt(map.string(), *loaded_map);
  ASSERT_TRUE(st.ok()) << st.error().message;
  EXPECT_GT(loaded_map->known_voxel_count(), 10000);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace sage::testing

namespace sage::testing {
namespace {

// Real time (no lockstep): the explorer flies the simulator on the wall clock. Timing varies
// between runs, so only the behaviour is checked: it plans, moves, does not collide.
// A SAGE mission asks sage-clip-server (oracle, real time) for the query's embedding; SET_QUERY
// (sage-mission query) asks again and the explorer takes the new one.
TEST(ExplorerProcess, SageMissionAsksTheClipServerAndChangesQuery) {
  ProcessGroup g(DdsTestEnv::make_private(test_name()));
  auto& clip = g.start("sage-clip-server", {"--backend", "oracle"});
  auto& ex = g.start("sage-explorer", {});
  ASSERT_TRUE(ex.wait_for_output("waiting for a START command", std::chrono::seconds(20)))
      << ex.stderr_text();
  EXPECT_EQ(run(g, {"start", "--query", "chair", "--planner", "sage", "--id", "s1", "--box",
                    "0,0,0,6,6,3", "--timeout-s", "10"}),
            0);
  ASSERT_TRUE(ex.wait_for_output("query embedding for 'chair'", std::chrono::seconds(30)))
      << ex.stderr_text() << clip.stderr_text();
  auto s = status(g);
  EXPECT_EQ(s["planner"], "sage");
  EXPECT_EQ(s["state"], 1) << s.dump();  // INIT: no sensors yet
  EXPECT_EQ(run(g, {"query", "television", "--timeout-s", "10"}), 0);
  ASSERT_TRUE(ex.wait_for_output("query embedding for 'television'", std::chrono::seconds(30)))
      << ex.stderr_text() << clip.stderr_text();
  EXPECT_EQ(status(g)["query"], "television");
  EXPECT_EQ(run(g, {"stop", "--id", "s1", "--timeout-s", "10"}), 0);
  ASSERT_TRUE(ex.wait_for_output("STOPPED", std::chrono::seconds(20))) << ex.stderr_text();
}

// Several queries, changed while the vehicle flies (real time: simulator, CLIP oracle and
// explorer on the wall clock, as on the vehicle; and in lockstep): a SAGE mission starts with bed
// and sofa:2, `sage-mission add door:3` joins a third query mid-flight (its own running max, the
// others keep theirs), `remove bed` drops one, removing the last ones is refused, and the status
// and the object instances carry every query.
void queries_added_and_removed_while_it_flies(bool lockstep) {
  ProcessGroup g(DdsTestEnv::make_private(test_name()));
  const auto dir = std::filesystem::temp_directory_path() / ("sage-" + test_name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  auto loaded = sim::load_scene("builtin:apartment");
  ASSERT_TRUE(loaded.ok());
  const auto& b = loaded->task_box;
  std::ostringstream box;
  box << b.min.x() << "," << b.min.y() << "," << b.min.z() << "," << b.max.x() << "," << b.max.y()
      << "," << b.max.z();
  std::vector<std::string> clip_args{"--backend", "oracle"};
  std::vector<std::string> ex_args{"--start", "--box",   box.str(), "--planner", "sage", "--query",
                                   "bed",     "--query", "sofa:2",  "--id",      "mq"};
  const auto result = dir / "run.json";
  std::vector<std::string> sim_args{"--scene",      "builtin:apartment", "--planner",
                                    "sage",         "--max-mission-s",   "60",
                                    "--result-out", result.string()};
  if (lockstep) {  // the simulator waits for both at every tick
    clip_args.push_back("--lockstep");
    ex_args.push_back("--lockstep");
    sim_args.insert(sim_args.end(),
                    {"--lockstep", "--require", "sage-explorer", "--require", "sage-clip-server"});
  }
  auto& clip = g.start("sage-clip-server", clip_args);
  auto& ex = g.start("sage-explorer", ex_args);
  ASSERT_TRUE(ex.wait_for_output("starts at the first odometry", std::chrono::seconds(30)));
  auto& simp = g.start("sage-sim", sim_args);
  ASSERT_TRUE(ex.wait_for_output("query embedding for 'sofa'", std::chrono::seconds(60)))
      << ex.stderr_text() << clip.stderr_text();
  nlohmann::json s;
  for (int k = 0; k < 30; ++k) {  // flying: PLAN_TRAJ or EXEC_TRAJ
    s = status(g);
    if (s["state"] == 3 || s["state"] == 4) break;
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
  ASSERT_TRUE(s["state"] == 3 || s["state"] == 4) << s.dump() << "\n"
                                                  << ex.stderr_text() << "\n"
                                                  << clip.stderr_text();
  EXPECT_EQ(s["query"], "bed, sofa:2");
  ASSERT_EQ(s["queries"].size(), 2u) << s.dump();
  EXPECT_EQ(s["queries"][1]["weight"], 2.0);
  EXPECT_TRUE(s["queries"][1]["embedded"].get<bool>());

  EXPECT_EQ(run(g, {"add", "door:3", "--timeout-s", "10"}), 0);
  ASSERT_TRUE(ex.wait_for_output("query embedding for 'door'", std::chrono::seconds(30)))
      << ex.stderr_text();
  for (int k = 0; k < 40; ++k) {  // the door embedded, a patch fused since the bed's
    s = status(g);
    if (s["queries"].size() == 3 && s["queries"][2]["embedded"].get<bool>() &&
        s["queries"][0]["running_max_similarity"].get<double>() > 0.0) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  EXPECT_EQ(s["query"], "bed, sofa:2, door:3") << s.dump();
  ASSERT_EQ(s["queries"].size(), 3u) << s.dump();
  EXPECT_TRUE(s["queries"][2]["embedded"].get<bool>()) << s.dump();
  EXPECT_GT(s["queries"][0]["running_max_similarity"].get<double>(), 0.0)
      << s.dump() << "\n"
      << ex.stderr_text().substr(0, 4000);
  EXPECT_NE(s["state"], 1) << "a query added mid-flight does not hold the mission";
  {
    auto& o = g.start("sage-mission", {"objects", "--json", "--timeout-s", "10"});
    auto r = o.wait(std::chrono::seconds(30));
    ASSERT_TRUE(r && r->exit_code == 0) << o.stderr_text();
    std::istringstream lines(o.stdout_text());
    std::string line;
    std::getline(lines, line);
    const auto objs = nlohmann::json::parse(line);
    EXPECT_EQ(objs["queries"].size(), 3u) << line.substr(0, 400);
    for (const auto& i : objs["instances"]) {
      EXPECT_EQ(i["query_similarities"].size(), 3u);
      EXPECT_EQ(i["query_similarities_normalized"].size(), 3u);
    }
  }
  EXPECT_EQ(run(g, {"remove", "bed", "--timeout-s", "10"}), 0);
  ASSERT_TRUE(ex.wait_for_output("the mission's queries are now 'sofa:2, door:3'",
                                 std::chrono::seconds(20)))
      << ex.stderr_text();
  EXPECT_EQ(run(g, {"remove", "sofa", "door", "--timeout-s", "10"}), 0);
  ASSERT_TRUE(ex.wait_for_output("needs at least one query", std::chrono::seconds(20)))
      << ex.stderr_text();
  EXPECT_EQ(status(g)["query"], "sofa:2, door:3");
  std::string err;
  EXPECT_EQ(run(g, {"add", "door:0", "--timeout-s", "10"}, &err), 2);
  EXPECT_NE(err.find("weight"), std::string::npos) << err;
  EXPECT_EQ(run(g, {"stop", "--id", "mq", "--timeout-s", "10"}), 0);
  auto sr = simp.wait(std::chrono::seconds(60));
  ASSERT_TRUE(sr.has_value()) << simp.stderr_text();
  std::ifstream f(result);
  ASSERT_TRUE(f.good());
  const auto run_json = nlohmann::json::parse(f)["runs"][0];
  EXPECT_EQ(run_json["collisions"], 0) << run_json.dump();
  std::filesystem::remove_all(dir);
}

TEST(ExplorerProcess, QueriesAreAddedAndRemovedWhileItFlies) {
  queries_added_and_removed_while_it_flies(false);
}

// The same in lockstep: the simulator holds while the added query's embedding is awaited.
TEST(ExplorerProcess, QueriesAreAddedAndRemovedWhileItFliesInLockstep) {
  queries_added_and_removed_while_it_flies(true);
}

// Found-object reports from a lockstep SAGE search for a bed on the builtin house (simulator,
// CLIP oracle and explorer in lockstep): the explorer publishes the sighting and the reaches
// with a JPEG crop of the colour frame, `sage-mission found` prints them, and
// `sage-mission objects --report DIR` writes the page, the JSON and the pictures; the map it
// saved at the end is then asked offline (`sage-mission objects --map DIR --query ...`).
TEST(ExplorerProcess, FoundObjectsAreReportedWithTheirPictures) {
  ProcessGroup g(DdsTestEnv::make_private(test_name()));
  const auto dir = std::filesystem::temp_directory_path() / ("sage-" + test_name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  auto loaded = sim::load_scene("builtin:house");
  ASSERT_TRUE(loaded.ok());
  const auto& b = loaded->task_box;
  std::ostringstream box;
  box << b.min.x() << "," << b.min.y() << "," << b.min.z() << "," << b.max.x() << "," << b.max.y()
      << "," << b.max.z();
  auto& simp = g.start(
      "sage-sim", {"--scene", "builtin:house", "--planner", "sage", "--query", "bed", "--lockstep",
                   "--require", "sage-explorer", "--require", "sage-clip-server", "--max-mission-s",
                   "60", "--color-every-n", "3", "--result-out", (dir / "run.json").string()});
  auto& clip = g.start("sage-clip-server", {"--backend", "oracle", "--lockstep"});
  const auto snap = (dir / "snap").string();
  auto& ex = g.start("sage-explorer",
                     {"--lockstep", "--start", "--box", box.str(), "--planner", "sage", "--query",
                      "bed", "--mode", "search", "--id", "f1", "--save-dir", snap});
  auto sr = simp.wait(std::chrono::minutes(4));
  ASSERT_TRUE(sr.has_value()) << simp.stderr_text();
  ASSERT_TRUE(ex.wait_for_output("FINISHED", std::chrono::seconds(30))) << ex.stderr_text();
  const std::string log = ex.stderr_text();
  EXPECT_NE(log.find("found: 'bed' instance"), std::string::npos) << log;
  EXPECT_NE(log.find("reached 1.5 m"), std::string::npos) << log;
  auto& f = g.start("sage-mission", {"found", "--timeout-s", "10"});
  auto fr = f.wait(std::chrono::seconds(30));
  ASSERT_TRUE(fr && fr->exit_code == 0) << f.stderr_text();
  const std::string lines = f.stdout_text();
  EXPECT_NE(lines.find("'bed'"), std::string::npos) << lines;
  EXPECT_NE(lines.find("sighted"), std::string::npos) << lines;
  EXPECT_NE(lines.find("crop "), std::string::npos)
      << "no event has a picture:\n"
      << lines << log.substr(log.find("found: "), 600);
  const auto report = dir / "report";
  auto& rp = g.start("sage-mission", {"objects", "--report", report.string(), "--timeout-s", "10"});
  auto rr = rp.wait(std::chrono::seconds(30));
  ASSERT_TRUE(rr && rr->exit_code == 0) << rp.stderr_text();
  std::ifstream md(report / "report.md");
  std::stringstream page;
  page << md.rdbuf();
  EXPECT_NE(page.str().find("## 'bed'"), std::string::npos) << page.str();
  EXPECT_NE(page.str().find("](crops/bed_"), std::string::npos) << page.str();
  int jpegs = 0;
  for (const auto& e : std::filesystem::directory_iterator(report / "crops")) {
    std::ifstream jf(e.path(), std::ios::binary);
    unsigned char magic[2] = {0, 0};
    jf.read(reinterpret_cast<char*>(magic), 2);
    EXPECT_TRUE(magic[0] == 0xff && magic[1] == 0xd8) << e.path() << " is not a JPEG";
    ++jpegs;
  }
  EXPECT_GE(jpegs, 1);
  {
    std::ifstream pf(report / "topdown.png", std::ios::binary);
    char magic[4] = {0, 0, 0, 0};
    pf.read(magic, 4);
    EXPECT_EQ(std::string(magic + 1, 3), "PNG") << "no top-down picture of the map";
    EXPECT_NE(page.str().find("![the explorer's map from above](topdown.png)"), std::string::npos);
  }
  std::ifstream jf(report / "found.json");
  const auto doc = nlohmann::json::parse(jf);
  EXPECT_EQ(doc["mission_id"], "f1");
  EXPECT_GE(doc["events"].size(), 2u);

  // The saved map asked offline (docs/missions.md "Asking a saved map"), the text embeddings
  // from the running CLIP server: the flown query ranks an instance on a bed first, normalised
  // by the mission's running max; a new query is normalised by its best instance.
  ASSERT_TRUE(ex.wait_for_output("final save", std::chrono::seconds(30))) << ex.stderr_text();
  auto& rq = g.start("sage-mission", {"objects", "--map", snap, "--query", "bed", "--query",
                                      "toilet", "--json", "--top", "0", "--timeout-s", "20"});
  auto rqr = rq.wait(std::chrono::seconds(60));
  ASSERT_TRUE(rqr && rqr->exit_code == 0) << rq.stderr_text();
  std::istringstream rq_lines(rq.stdout_text());
  std::vector<nlohmann::json> asked;
  for (std::string line; std::getline(rq_lines, line);)
    asked.push_back(nlohmann::json::parse(line));
  ASSERT_EQ(asked.size(), 2u) << rq.stdout_text();
  const auto& bed = asked[0];
  EXPECT_EQ(bed["query"], "bed");
  EXPECT_EQ(bed["mission_id"], "f1");
  EXPECT_EQ(bed["model_id"], "oracle-v1");
  EXPECT_EQ(bed["normalization"], "mission_running_max");
  ASSERT_GE(bed["instances"].size(), 1u);
  EXPECT_EQ(bed["instances"].size(), bed["instances_total"]) << "--top 0 shows every instance";
  double previous = 2.0;
  for (const auto& i : bed["instances"]) {
    EXPECT_LE(i["similarity"].get<double>(), previous) << "not ranked";
    previous = i["similarity"].get<double>();
  }
  const auto& c = bed["instances"][0]["centroid_m"];
  const Eigen::Vector3d best(c[0].get<double>(), c[1].get<double>(), c[2].get<double>());
  double to_bed = 1e9;
  for (const auto& o : loaded->objects) {
    if (o.category != "Bed") continue;
    const Eigen::Vector3d local = o.bounds.R_world_box.transpose() * (best - o.bounds.center);
    to_bed = std::min(
        to_bed,
        (local - local.cwiseMax(-o.bounds.half_extents).cwiseMin(o.bounds.half_extents)).norm());
  }
  EXPECT_LT(to_bed, 0.3) << "the best 'bed' instance is not on a bed: " << bed["instances"][0];
  EXPECT_EQ(asked[1]["query"], "toilet");
  EXPECT_EQ(asked[1]["normalization"], "best_instance");
  EXPECT_FLOAT_EQ(asked[1]["instances"][0]["similarity_normalized"].get<float>(), 1.0f);
  // A map that is not there: exit 1, saying so.
  auto& bad = g.start("sage-mission", {"objects", "--map", (dir / "nothing").string(), "--query",
                                       "bed", "--timeout-s", "5"});
  auto br = bad.wait(std::chrono::seconds(30));
  ASSERT_TRUE(br.has_value());
  EXPECT_EQ(br->exit_code, 1);
  EXPECT_NE(bad.stderr_text().find("no such directory"), std::string::npos) << bad.stderr_text();
  (void)clip;
  std::filesystem::remove_all(dir);
}

// Save and resume in real time: the explorer saves its mission every 2 s, is killed (SIGKILL)
// mid-mission, and a new explorer started with --resume continues it; the mission finishes
// with the apartment mapped and no collision, its mission time going on from the save.
TEST(ExplorerProcess, AKilledExplorerIsResumedAndTheMissionFinishes) {
  ProcessGroup g(DdsTestEnv::make_private(test_name()));
  const auto dir = std::filesystem::temp_directory_path() / ("sage-" + test_name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto snap = (dir / "snapshot").string();
  auto& first =
      g.start("sage-explorer", {"--start", "--box", "0,0,0,11.2,10,2.6", "--planner", "falcon",
                                "--id", "r1", "--save-dir", snap, "--save-every-s", "2"});
  ASSERT_TRUE(first.wait_for_output("starts at the first odometry", std::chrono::seconds(30)));
  const auto result = dir / "run.json";
  auto& simp = g.start("sage-sim", {"--scene", "builtin:apartment", "--planner", "falcon",
                                    "--max-mission-s", "150", "--result-out", result.string()});
  ASSERT_TRUE(
      first.wait_for_output("periodic save: mission 'r1' at t = 1", std::chrono::seconds(60)))
      << first.stderr_text();
  ::kill(first.pid(), SIGKILL);  // no clean shutdown, no final save
  first.wait(std::chrono::seconds(10));
  auto& second = g.start("sage-explorer", {"--resume", snap, "--save-dir", snap});
  ASSERT_TRUE(second.wait_for_output("resumed from " + snap, std::chrono::seconds(60)))
      << second.stderr_text();
  {
    // It goes on with the map it had, not from scratch.
    const std::string l = second.stderr_text();
    const size_t w = l.find(" s with ", l.find("resumed from"));
    ASSERT_NE(w, std::string::npos) << l;
    EXPECT_GT(std::stod(l.substr(w + 8)), 30.0) << l.substr(w, 80);
  }
  auto sr = simp.wait(std::chrono::seconds(240));
  ASSERT_TRUE(sr.has_value()) << simp.stderr_text();
  EXPECT_EQ(sr->exit_code, 0) << simp.stderr_text();
  // The explorer logs the end after publishing the status the simulator stops on.
  EXPECT_TRUE(second.wait_for_output("mission 'r1' FINISHED", std::chrono::seconds(30)))
      << second.stderr_text();
  const std::string log = second.stderr_text();
  std::ifstream f(result);
  ASSERT_TRUE(f.good());
  const auto run_json = nlohmann::json::parse(f)["runs"][0];
  EXPECT_TRUE(run_json["completed"].get<bool>()) << run_json.dump();
  EXPECT_EQ(run_json["collisions"], 0) << run_json.dump();
  EXPECT_GT(run_json["reachable_covered"].get<double>(), 0.9) << run_json.dump();
  const std::string first_log = first.stderr_text();
  const size_t save = first_log.rfind("periodic save:");
  const size_t resumed = log.find("resumed from");
  std::printf("%s\n%s\nmission: %.1f s, %.1f m, reachable covered %.3f, collisions %d\n",
              first_log.substr(save, first_log.find('\n', save) - save).c_str(),
              log.substr(resumed, log.find('\n', resumed) - resumed).c_str(),
              run_json["duration_s"].get<double>(), run_json["path_m"].get<double>(),
              run_json["reachable_covered"].get<double>(), run_json["collisions"].get<int>());
  std::filesystem::remove_all(dir);
}

TEST(ExplorerProcess, RealTimeModeFlies) {
  ProcessGroup g(DdsTestEnv::make_private(test_name()));
  const auto dir = std::filesystem::temp_directory_path() / ("sage-" + test_name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  auto loaded = sim::load_scene("builtin:apartment");
  ASSERT_TRUE(loaded.ok());
  const auto& b = loaded->task_box;
  std::ostringstream box;
  box << b.min.x() << "," << b.min.y() << "," << b.min.z() << "," << b.max.x() << "," << b.max.y()
      << "," << b.max.z();
  auto& ex = g.start("sage-explorer", {"--start", "--box", box.str(), "--planner", "falcon",
                                       "--setpoint-rate-hz", "10"});
  ASSERT_TRUE(ex.wait_for_output("starts at the first odometry", std::chrono::seconds(30)));
  // Sampled setpoints of the flown trajectory come out too.
  auto& echo = g.start("sage-topic", {"echo", "rt/sage/planner/setpoint", "--count", "3", "--json",
                                      "--timeout-s", "60"});
  const auto result = dir / "run.json";
  auto& simp = g.start("sage-sim", {"--scene", "builtin:apartment", "--planner", "falcon",
                                    "--max-mission-s", "20", "--result-out", result.string()});
  auto sr = simp.wait(std::chrono::seconds(120));
  ASSERT_TRUE(sr.has_value());
  EXPECT_EQ(sr->exit_code, 0) << simp.stderr_text();
  std::ifstream f(result);
  ASSERT_TRUE(f.good());
  const auto run_json = nlohmann::json::parse(f)["runs"][0];
  EXPECT_EQ(run_json["collisions"], 0) << run_json.dump();
  EXPECT_GT(run_json["path_m"].get<double>(), 5.0) << run_json.dump();
  EXPECT_GT(run_json["explored_m3"].get<double>(), 20.0) << run_json.dump();
  EXPECT_FALSE(ex.wait(std::chrono::milliseconds(100)).has_value());  // still running
  auto er = echo.wait(std::chrono::seconds(30));
  ASSERT_TRUE(er.has_value());
  EXPECT_EQ(er->exit_code, 0) << echo.stderr_text();
  std::istringstream lines(echo.stdout_text());
  std::string line;
  int setpoints = 0;
  while (std::getline(lines, line)) {
    if (line.empty()) continue;
    const auto j = nlohmann::json::parse(line);
    EXPECT_GT(j["trajectory_id"].get<int>(), 0) << line;
    ++setpoints;
  }
  EXPECT_EQ(setpoints, 3);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace sage::testing
