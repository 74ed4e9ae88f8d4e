// sage-detector as a process: the oracle backend (SIMULATED perception) in lockstep with the
// simulator and a scripted tour of builtin:apartment; detections on rt/sage/detections,
// every frame acknowledged (the simulator never waits forever), the same detections twice.
#include <chrono>
#include <iostream>
#include <regex>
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

struct TourResult {
  std::string summary;  // the detector's "stopped: N frames detected (M detections)" line
  int messages = 0, chairs = 0, empty = 0;
  bool valid = true;
};

TourResult tour(const std::string& name) {
  ProcessGroup g(DdsTestEnv::make_private(name));
  auto& det = g.start("sage-detector", {"--backend", "oracle", "--lockstep"});
  EXPECT_TRUE(det.wait_for_output("waiting for colour frames", std::chrono::seconds(60)))
      << det.stderr_text();
  auto& echo = g.start("sage-topic", {"echo", "rt/sage/detections", "--json", "--timeout-s", "30",
                                      "--max-array", "4"});
  auto& planner = g.start("sage-scripted-planner",
                          {"--scene", "builtin:apartment", "--seed", "0", "--lockstep"});
  auto& sim = g.start("sage-sim", {"--scene", "builtin:apartment", "--lockstep", "--require",
                                   "sage-detector", "--require", "sage-scripted-planner",
                                   "--max-mission-s", "25", "--seed", "0", "--color-every-n", "3"});
  auto r = sim.wait(std::chrono::seconds(240));
  EXPECT_TRUE(r && r->exit_code == 0) << sim.stderr_text();
  EXPECT_TRUE(det.running()) << det.stderr_text();  // the simulator left; the detector stays
  det.terminate();
  planner.terminate();
  echo.terminate();
  TourResult out;
  std::smatch m;
  const std::string err = det.stderr_text();
  if (std::regex_search(err, m,
                        std::regex("stopped: [0-9]+ frames detected \\([0-9]+ detections\\)"))) {
    out.summary = m.str();
  }
  std::istringstream lines(echo.stdout_text());
  for (std::string line; std::getline(lines, line);) {
    if (line.empty() || line[0] != '{') continue;
    const auto j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded()) {
      out.valid = false;
      continue;
    }
    ++out.messages;
    if (j["detections"].empty()) ++out.empty;
    for (const auto& d : j["detections"]) {
      if (d["label"] == "chair") ++out.chairs;
      if (!(d["confidence"].get<double>() >= 0.0 && d["confidence"].get<double>() <= 1.0)) {
        out.valid = false;
      }
    }
    if (j["detector_id"] != "oracle-detector-v1" ||
        j["header"]["frame_id"] != "sage_color_optical") {
      out.valid = false;
    }
  }
  return out;
}

TEST(DetectorProcess, OracleInLockstepDetectsTheToursChairsTheSameTwice) {
  const TourResult a = tour(test_name() + "_a");
  ASSERT_FALSE(a.summary.empty());
  std::cout << a.summary << "; echoed " << a.messages << " messages, " << a.chairs
            << " chair detections, " << a.empty << " empty\n";
  EXPECT_TRUE(a.valid);
  // 25 s at 15 Hz, colour on every 3rd frame: ~125 frames, each with a Detections_.
  EXPECT_GE(a.messages, 100) << a.summary;
  EXPECT_GT(a.chairs, 0) << a.summary;  // the tour passes the dining chairs
  EXPECT_GT(a.empty, 0) << a.summary;   // and frames that show none: still published
  const TourResult b = tour(test_name() + "_b");
  EXPECT_EQ(a.summary, b.summary);
}

}  // namespace
}  // namespace sage::testing
