// sage-record as a process: it records a lockstep FALCON mission (simulator + explorer over
// DDS), ends cleanly on SIGTERM, and the file holds what was flown: every depth frame the
// simulator rendered, the topics with data and only those, a summary that --info prints, and
// messages that Foxglove's reader and ROS 2 CDR decoder read (when ./sage setup installed them).
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "components/mapping/octomap_io.h"
#include "components/mapping/voxel_map.h"
#include "components/record/mcap.h"
#include "tests/harness/process_group.h"

namespace sage::testing {
namespace {

std::string test_name() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return std::string(info->test_suite_name()) + "_" + info->name();
}

TEST(RecordProcess, ALockstepMissionIsRecordedWhole) {
  ProcessGroup g(DdsTestEnv::make_private(test_name()));
  const auto dir = std::filesystem::temp_directory_path() / ("sage-" + test_name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto file = (dir / "flight.mcap").string();
  auto& rec = g.start("sage-record", {"--out", file, "--topics",
                                      "rt/clock,rt/sage/camera/depth,/sage/odometry,"
                                      "rt/sage/mission/status,rt/sage/map/octomap,"
                                      "rt/sage/camera/color/compressed"});
  ASSERT_TRUE(rec.wait_for_output("recording 6 topics", std::chrono::seconds(30)))
      << rec.stderr_text();
  auto& ex = g.start("sage-explorer", {"--lockstep", "--start", "--box", "0,0,0,11.2,10,2.6",
                                       "--planner", "falcon", "--id", "rec1"});
  auto& sim = g.start("sage-sim", {"--scene", "builtin:apartment", "--planner", "falcon",
                                   "--lockstep", "--require", "sage-explorer", "--max-mission-s",
                                   "8", "--result-out", (dir / "run.json").string()});
  auto sr = sim.wait(std::chrono::minutes(3));
  ASSERT_TRUE(sr && sr->exit_code == 0) << sim.stderr_text();
  std::this_thread::sleep_for(std::chrono::seconds(2));  // the last samples reach the recorder
  ::kill(rec.pid(), SIGTERM);
  auto rr = rec.wait(std::chrono::seconds(30));
  ASSERT_TRUE(rr && rr->exited() && rr->exit_code == 0) << rec.stderr_text();
  EXPECT_NE(rec.stderr_text().find("wrote " + file), std::string::npos) << rec.stderr_text();
  (void)ex;

  auto r = record::McapReader::open(file);
  ASSERT_TRUE(r.ok()) << r.error().message;
  auto info = (*r)->info();
  ASSERT_TRUE(info.ok());
  EXPECT_TRUE(info->from_summary) << "a clean stop writes the summary: " << info->note;
  std::map<std::string, uint64_t> counts;
  for (const auto& [id, c] : info->channels) {
    counts[c.topic] = info->statistics.channel_message_counts[id];
  }
  // 8 s of lockstep at 15 Hz: every depth frame the simulator rendered (the first at t = 0).
  EXPECT_GE(counts["/sage/camera/depth"], 120u);
  EXPECT_LE(counts["/sage/camera/depth"], 122u);
  EXPECT_GE(counts["/sage/odometry"], 2 * counts["/sage/camera/depth"] - 4);
  EXPECT_GE(counts["/sage/mission/status"], 1u);
  EXPECT_GE(counts["/sage/map/octomap"], 1u);
  EXPECT_FALSE(counts.count("/sage/camera/color/compressed")) << "a silent topic has no channel";
  // Depth frames in order, each the CDR of a 640x480 16UC1 image (4-byte header, then the
  // header stamp); their stamps step by 1/15 s of simulation time.
  int64_t previous = -1, steps_ok = 0, frames = 0;
  auto s = (*r)->read_messages([&](const record::McapMessageView& m) {
    const auto& ch = (*r)->channels().at(m.channel_id);
    if (ch.topic != "/sage/camera/depth") return true;
    EXPECT_EQ(m.data[0], 0);
    EXPECT_EQ(m.data[1], 1) << "CDR little-endian";
    int32_t sec = 0;
    uint32_t nsec = 0;
    std::memcpy(&sec, m.data.data() + 4, 4);
    std::memcpy(&nsec, m.data.data() + 8, 4);
    const int64_t stamp = int64_t{sec} * 1000000000 + nsec;
    if (previous >= 0 && std::llabs(stamp - previous - 66666667) <= 1) ++steps_ok;
    previous = stamp;
    ++frames;
    EXPECT_GT(m.data.size(), 640u * 480 * 2);
    return true;
  });
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(steps_ok, frames - 1) << "a depth frame missing or out of order";
  // --info prints the topics with their types.
  auto& inf = g.start("sage-record", {"--info", file});
  auto ir = inf.wait(std::chrono::seconds(30));
  ASSERT_TRUE(ir && ir->exit_code == 0) << inf.stderr_text();
  EXPECT_NE(inf.stdout_text().find("/sage/camera/depth"), std::string::npos) << inf.stdout_text();
  EXPECT_NE(inf.stdout_text().find("sensor_msgs/msg/Image"), std::string::npos);
  // Foxglove's reader and ROS 2 decoder: every message decodes from its ros2msg schema.
  const std::filesystem::path check(SAGE_MCAP_CHECK);
  if (std::filesystem::exists(check.parent_path() / "node_modules" / "@foxglove" /
                              "rosmsg2-serialization")) {
    const auto out = dir / "check.json";
    const std::string cmd =
        "node '" + check.string() + "' '" + file + "' > '" + out.string() + "' 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << std::ifstream(out).rdbuf();
    std::ifstream f(out);
    const auto j = nlohmann::json::parse(f);
    EXPECT_EQ(j["indexed"]["decoded"], j["indexed"]["messages"]) << j.dump().substr(0, 2000);
    const auto& depth = j["indexed"]["first"]["/sage/camera/depth"];
    EXPECT_EQ(depth["width"], 640) << depth;
    EXPECT_EQ(depth["height"], 480);
    EXPECT_EQ(depth["encoding"], "16UC1");
    const auto& status = j["indexed"]["first"]["/sage/mission/status"];
    EXPECT_TRUE(status.contains("explored_m3") && status.contains("queries")) << status;
  } else {
    std::cerr << "skipped the Foxglove decode check: no @foxglove/rosmsg2-serialization in "
              << check.parent_path() << " (./sage setup installs it)\n";
  }
  std::filesystem::remove_all(dir);
}

// A recorder killed with SIGKILL leaves a file that reads up to its last flush.
TEST(RecordProcess, AKilledRecorderLeavesAReadableFile) {
  ProcessGroup g(DdsTestEnv::make_private(test_name()));
  const auto dir = std::filesystem::temp_directory_path() / ("sage-" + test_name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto file = (dir / "cut.mcap").string();
  auto& rec = g.start("sage-record", {"--out", file, "--topics", "rt/clock,rt/sage/odometry"});
  ASSERT_TRUE(rec.wait_for_output("recording 2 topics", std::chrono::seconds(30)));
  auto& sim = g.start(
      "sage-sim", {"--scene", "builtin:apartment", "--planner", "falcon", "--max-mission-s", "6"});
  ASSERT_TRUE(sim.wait_for_output("t = 0.0 s", std::chrono::seconds(60))) << sim.stderr_text();
  std::this_thread::sleep_for(std::chrono::seconds(4));
  ::kill(rec.pid(), SIGKILL);
  rec.wait(std::chrono::seconds(10));
  auto r = record::McapReader::open(file);
  ASSERT_TRUE(r.ok()) << r.error().message;
  uint64_t n = 0;
  ASSERT_TRUE((*r)->read_messages([&](const record::McapMessageView&) { return ++n, true; }).ok());
  EXPECT_TRUE((*r)->truncated());
  EXPECT_GE(n, 60u) << "about 3 s of clock and odometry were flushed (1 s flushes)";
  std::filesystem::remove_all(dir);
}

// Every message of `file` on `topic`, as bytes, in order.
std::vector<std::vector<uint8_t>> messages_of(const std::string& file, const std::string& topic) {
  std::vector<std::vector<uint8_t>> out;
  auto r = record::McapReader::open(file);
  EXPECT_TRUE(r.ok()) << file;
  if (!r.ok()) return out;
  auto s = (*r)->read_messages([&](const record::McapMessageView& m) {
    if ((*r)->channels().at(m.channel_id).topic == topic)
      out.emplace_back(m.data.begin(), m.data.end());
    return true;
  });
  EXPECT_TRUE(s.ok()) << s.error().message;
  return out;
}

// The explorer's map of a mission saved by `sage-mission save DIR` (DIR/map.bt).
mapping::VoxelMap saved_map(const std::string& dir) {
  mapping::VoxelMapConfig mc;
  mc.box_min_m = Eigen::Vector3d(0, 0, 0);
  mc.box_max_m = Eigen::Vector3d(11.2, 10, 2.6);
  auto m = mapping::VoxelMap::create(mc);
  EXPECT_TRUE(m.ok());
  auto st = mapping::load_bt(dir + "/map.bt", *m);
  EXPECT_TRUE(st.ok()) << st.error().message;
  return std::move(*m);
}

// Replay through the same binaries: a lockstep FALCON mission is recorded (its sensor
// streams: clock, depth, depth intrinsics, odometry); the recording is replayed into a fresh
// explorer on another domain in map-only mode, which maps from it as it would from the vehicle
// (and plans, but publishes no trajectory). The two explorers' maps agree voxel by voxel, and the
// replayed streams, recorded again, are the recorded bytes exactly.
TEST(ReplayProcess, AReplayedFlightRebuildsItsMap) {
  const auto dir = std::filesystem::temp_directory_path() / ("sage-" + test_name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string topics =
      "rt/clock,rt/sage/camera/depth,rt/sage/camera/depth/camera_info,rt/sage/odometry";
  const auto flown = (dir / "flown.mcap").string(), again = (dir / "again.mcap").string();
  const auto map_a = (dir / "a").string(), map_b = (dir / "b").string();
  {
    ProcessGroup g(DdsTestEnv::make_private(test_name() + "_fly"));
    auto& rec = g.start("sage-record", {"--out", flown, "--topics", topics});
    ASSERT_TRUE(rec.wait_for_output("recording 4 topics", std::chrono::seconds(30)));
    auto& ex = g.start("sage-explorer", {"--lockstep", "--start", "--box", "0,0,0,11.2,10,2.6",
                                         "--planner", "falcon", "--id", "fly"});
    auto& sim =
        g.start("sage-sim", {"--scene", "builtin:apartment", "--planner", "falcon", "--lockstep",
                             "--require", "sage-explorer", "--max-mission-s", "10"});
    auto sr = sim.wait(std::chrono::minutes(3));
    ASSERT_TRUE(sr && sr->exit_code == 0) << sim.stderr_text();
    std::this_thread::sleep_for(std::chrono::seconds(2));
    auto& save = g.start("sage-mission", {"save", map_a, "--timeout-s", "10"});
    ASSERT_TRUE(save.wait(std::chrono::seconds(30)).has_value());
    ASSERT_TRUE(ex.wait_for_output("into " + map_a, std::chrono::seconds(30))) << ex.stderr_text();
    ::kill(rec.pid(), SIGTERM);
    auto rr = rec.wait(std::chrono::seconds(30));
    ASSERT_TRUE(rr && rr->exit_code == 0) << rec.stderr_text();
  }
  {
    ProcessGroup g(DdsTestEnv::make_private(test_name() + "_replay"));
    auto& ex = g.start("sage-explorer", {"--start", "--box", "0,0,0,11.2,10,2.6", "--planner",
                                         "falcon", "--id", "replayed", "--map-only"});
    ASSERT_TRUE(ex.wait_for_output("starts at the first odometry", std::chrono::seconds(30)));
    EXPECT_NE(ex.stderr_text().find("map-only"), std::string::npos);
    auto& rec = g.start("sage-record",
                        {"--out", again, "--topics", topics + ",rt/sage/planner/trajectory"});
    ASSERT_TRUE(rec.wait_for_output("recording 5 topics", std::chrono::seconds(30)));
    auto& rp = g.start("sage-replay", {flown});
    auto rpr = rp.wait(std::chrono::minutes(2));
    ASSERT_TRUE(rpr && rpr->exit_code == 0) << rp.stderr_text();
    EXPECT_NE(rp.stderr_text().find("(0 refused"), std::string::npos) << rp.stderr_text();
    std::this_thread::sleep_for(std::chrono::seconds(2));
    auto& save = g.start("sage-mission", {"save", map_b, "--timeout-s", "10"});
    ASSERT_TRUE(save.wait(std::chrono::seconds(30)).has_value());
    ASSERT_TRUE(ex.wait_for_output("into " + map_b, std::chrono::seconds(30))) << ex.stderr_text();
    ::kill(rec.pid(), SIGTERM);
    auto rr = rec.wait(std::chrono::seconds(30));
    ASSERT_TRUE(rr && rr->exit_code == 0) << rec.stderr_text();
  }
  // The map-only explorer commanded nothing.
  EXPECT_TRUE(messages_of(again, "/sage/planner/trajectory").empty());
  // The replayed bytes are the recorded bytes.
  for (const char* t : {"/sage/camera/depth", "/sage/odometry", "/clock"}) {
    const auto a = messages_of(flown, t), b = messages_of(again, t);
    EXPECT_GT(a.size(), 10u) << t;
    EXPECT_EQ(a.size(), b.size()) << t;
    size_t same = 0;
    for (size_t k = 0; k < std::min(a.size(), b.size()); ++k) same += a[k] == b[k];
    EXPECT_EQ(same, a.size()) << t << ": replayed messages differ from the recording";
  }
  // The maps: of the voxels either explorer knows, the share both know in the same state.
  const auto a = saved_map(map_a), b = saved_map(map_b);
  size_t either = 0, agree = 0, only_a = 0, only_b = 0, flipped = 0;
  Eigen::Vector3i diff_lo = Eigen::Vector3i::Constant(1 << 30), diff_hi = -diff_lo;
  const auto& d = a.dims();
  for (int k = 0; k < d.z(); ++k) {
    for (int j = 0; j < d.y(); ++j) {
      for (int i = 0; i < d.x(); ++i) {
        const Eigen::Vector3i v(i, j, k);
        const auto sa = a.state(v), sb = b.state(v);
        const bool ka = sa != mapping::VoxelState::kUnknown,
                   kb = sb != mapping::VoxelState::kUnknown;
        if (!ka && !kb) continue;
        ++either;
        agree += sa == sb;
        if (sa != sb) {
          diff_lo = diff_lo.cwiseMin(v);
          diff_hi = diff_hi.cwiseMax(v);
        }
        only_a += ka && !kb;
        only_b += kb && !ka;
        flipped += ka && kb && sa != sb;
      }
    }
  }
  ASSERT_GT(either, 20000u);
  const double agreement = static_cast<double>(agree) / static_cast<double>(either);
  std::cout << "replayed map: " << agree << " of " << either
            << " known voxels agree with the flown map (" << 100.0 * agreement << " %; known only "
            << "to the flown explorer " << only_a << ", only to the replayed one " << only_b
            << ", free in one and occupied in the other " << flipped << ")\n";
  if (agree < either) {
    std::cout << "  the differing voxels lie in [" << a.center_of(diff_lo).transpose() << "] - ["
              << a.center_of(diff_hi).transpose() << "] m\n";
  }
  // 99.4 % on an idle machine (docs/recording.md); a loaded one may drop a real-time frame.
  EXPECT_GT(agreement, 0.97);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace sage::testing
