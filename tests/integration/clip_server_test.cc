// sage-clip-server as a process: start-up errors, the LibTorch backend on a generated
// (random-weight) model with raw and JPEG frames and a text query, and the simulation
// oracle in lockstep with the simulator (the same embeddings twice).
#include <algorithm>
#include <cstdlib>
#include <optional>
#include <filesystem>
#include <fstream>
#include <set>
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

struct TestModel {
  std::string module_path;
  std::string model_id;
  int embed_dim = 0;
};

// The tiny random-weight model of the clip unit tests (tools/clip/make_test_model.py,
// same arguments, so both reuse one generated copy; the script locks its output).
std::optional<TestModel> ensure_tiny_model(std::string* why) {
  const std::string dir = std::string(SAGE_CLIP_MODEL_DIR);
  const std::string cmd = std::string("'") + SAGE_TORCH_PYTHON + "' -B '" + SAGE_CLIP_TOOLS_DIR +
                          "/make_test_model.py' --preset tiny --seed 1 --checkpoints both --out '" +
                          dir + "' >/dev/null";
  if (std::system(cmd.c_str()) != 0) {
    *why = "make_test_model.py failed: " + cmd;
    return std::nullopt;
  }
  std::ifstream f(dir + "/tiny-seed1/index.json");
  if (!f) {
    *why = "no index.json in " + dir + "/tiny-seed1";
    return std::nullopt;
  }
  const auto j = nlohmann::json::parse(f);
  return TestModel{dir + "/tiny-seed1/" + j["model"].get<std::string>(),
                   j["model_id"].get<std::string>(), j["embed_dim"].get<int>()};
}

const std::string kVocab = std::string(SAGE_SHARED_DATA_DIR) + "/clip/bpe_simple_vocab_16e6.txt.gz";

nlohmann::json probe_output(Process& p, std::chrono::seconds timeout) {
  auto r = p.wait(timeout);
  EXPECT_TRUE(r && r->exit_code == 0) << p.stderr_text();
  // The probe prints one JSON object on its last line.
  std::istringstream lines(p.stdout_text());
  std::string line, last;
  while (std::getline(lines, line)) {
    if (!line.empty()) last = line;
  }
  if (last.empty()) return {};
  return nlohmann::json::parse(last);
}

TEST(ClipServerProcess, MissingOrCorruptModelIsAClearStartupError) {
  ProcessGroup g(DdsTestEnv::make_private(test_name()));
  // A file that is not a TorchScript archive.
  const auto junk = std::filesystem::temp_directory_path() / (test_name() + ".pt");
  { std::ofstream(junk) << "not a model"; }
  // No vocabulary for the real encoder (needs no data).
  {
    auto& c = g.start("sage-clip-server", {"--model", junk.string()});
    auto r = c.wait(std::chrono::seconds(60));
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->exit_code, 2);
    EXPECT_NE(c.stderr_text().find("vocab"), std::string::npos) << c.stderr_text();
  }
  // The model errors come after the tokenizer has loaded its vocabulary (../shared/data).
  if (!std::filesystem::exists(kVocab)) GTEST_SKIP() << "no CLIP vocabulary at " << kVocab;
  auto& a = g.start("sage-clip-server", {"--backend", "libtorch", "--model",
                                         "/nonexistent/model.pt", "--vocab", kVocab});
  auto r = a.wait(std::chrono::seconds(60));
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->exit_code, 2);
  EXPECT_NE(a.stderr_text().find("/nonexistent/model.pt"), std::string::npos) << a.stderr_text();
  auto& b = g.start("sage-clip-server", {"--model", junk.string(), "--vocab", kVocab});
  r = b.wait(std::chrono::seconds(60));
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->exit_code, 2);
  EXPECT_NE(b.stderr_text().find("libtorch encoder"), std::string::npos) << b.stderr_text();
}

TEST(ClipServerProcess, LibTorchEmbedsRawAndJpegFramesAndAnswersQueries) {
  if (!std::filesystem::exists(kVocab)) GTEST_SKIP() << "no CLIP vocabulary at " << kVocab;
  std::string why;
  auto model = ensure_tiny_model(&why);
  ASSERT_TRUE(model.has_value()) << why;
  ProcessGroup g(DdsTestEnv::make_private(test_name()));
  {
    // Raw frames, every frame a candidate (rate 0), plus malformed input first.
    auto& srv = g.start("sage-clip-server", {"--model", model->module_path, "--vocab", kVocab,
                                             "--rate-hz", "0"});
    ASSERT_TRUE(srv.wait_for_output("waiting for colour frames", std::chrono::seconds(60)))
        << srv.stderr_text();
    auto& probe = g.start("sage-test-clip-probe", {"--images", "8", "--rate-hz", "4",
                                                   "--malformed", "--query", "a photo of a chair",
                                                   "--listen-s", "15", "--until-patches", "8"});
    const auto j = probe_output(probe, std::chrono::seconds(60));
    ASSERT_TRUE(j.contains("patches")) << probe.stderr_text();
    const std::set<int64_t> sent(j["sent"].begin(), j["sent"].end());
    EXPECT_GE(j["patches"].size(), 6u) << j.dump();  // real time: a frame may be dropped
    for (const auto& p : j["patches"]) {
      EXPECT_TRUE(sent.count(p["stamp_ns"].get<int64_t>())) << p.dump();
      EXPECT_EQ(p["frame_id"], "probe_color_optical");
      EXPECT_EQ(p["rows"], 7);
      EXPECT_EQ(p["cols"], 7);
      EXPECT_EQ(p["feature_type"], "maskclip_dense");
      EXPECT_EQ(p["model_id"], model->model_id);
      EXPECT_EQ(p["crop"][0], 80.0);  // centre crop of 640x480
      EXPECT_EQ(p["crop"][2], 480.0);
    }
    EXPECT_EQ(j["rejected_patches"], 0);
    ASSERT_TRUE(j.contains("query")) << j.dump();
    EXPECT_EQ(j["query"]["query_id"], 7);
    EXPECT_EQ(j["query"]["text"], "a photo of a chair");
    EXPECT_EQ(j["query"]["dim"], model->embed_dim);
    EXPECT_NEAR(j["query"]["norm"].get<double>(), 1.0, 1e-4);
    // The malformed frames were logged and survived.
    EXPECT_TRUE(srv.wait_for_output("colour image", std::chrono::seconds(5))) << srv.stderr_text();
    EXPECT_TRUE(srv.running());
    srv.terminate();
  }
  {
    // JPEG frames at 10 Hz, encoded at 2 Hz from their stamps: every 5th frame.
    auto& srv = g.start("sage-clip-server", {"--model", model->module_path, "--vocab", kVocab,
                                             "--input", "compressed", "--rate-hz", "2"});
    ASSERT_TRUE(srv.wait_for_output("waiting for colour frames", std::chrono::seconds(60)))
        << srv.stderr_text();
    auto& probe = g.start("sage-test-clip-probe", {"--images", "20", "--rate-hz", "10", "--jpeg",
                                                   "--listen-s", "10", "--until-patches", "4"});
    const auto j = probe_output(probe, std::chrono::seconds(60));
    ASSERT_TRUE(j.contains("patches")) << probe.stderr_text();
    const std::vector<int64_t> sent(j["sent"].begin(), j["sent"].end());
    ASSERT_EQ(sent.size(), 20u);
    EXPECT_EQ(j["patches"].size(), 4u) << j.dump();
    for (const auto& p : j["patches"]) {
      const auto it = std::find(sent.begin(), sent.end(), p["stamp_ns"].get<int64_t>());
      ASSERT_NE(it, sent.end());
      EXPECT_EQ((it - sent.begin()) % 5, 0) << "frame " << (it - sent.begin());
    }
    ASSERT_TRUE(j.contains("health")) << j.dump();
    EXPECT_EQ(j["health"]["backend"], "libtorch-cpu");
  }
}

// The oracle in lockstep with the simulator: patches only for camera frames, at 2 Hz of
// their stamps, the query answered, and the same numbers in a second run.
nlohmann::json oracle_run(const std::string& name) {
  ProcessGroup g(DdsTestEnv::make_private(name));
  auto& srv = g.start("sage-clip-server", {"--backend", "oracle", "--lockstep"});
  EXPECT_TRUE(srv.wait_for_output("waiting for colour frames", std::chrono::seconds(60)))
      << srv.stderr_text();
  auto& probe = g.start("sage-test-clip-probe", {"--query", "chairs", "--listen-s", "90",
                                                 "--quiet-s", "4"});
  auto& sim = g.start("sage-sim", {"--scene", "builtin:apartment", "--lockstep", "--require",
                                   "sage-clip-server", "--max-mission-s", "3", "--seed", "2"});
  auto r = sim.wait(std::chrono::seconds(90));
  EXPECT_TRUE(r && r->exit_code == 0) << sim.stderr_text();
  auto j = probe_output(probe, std::chrono::seconds(60));
  EXPECT_TRUE(srv.running()) << srv.stderr_text();  // the simulator left; the server stays
  return j;
}

TEST(ClipServerProcess, OracleInLockstepIsDeterministic) {
  const auto a = oracle_run(test_name() + "_a");
  ASSERT_TRUE(a.contains("patches"));
  // 3 s at 2 Hz from stamp 0: 0, 0.5, ..., 3.0 s (within the camera's frame period).
  ASSERT_GE(a["patches"].size(), 6u) << a.dump();
  ASSERT_LE(a["patches"].size(), 7u) << a.dump();
  int64_t prev = -1;
  for (const auto& p : a["patches"]) {
    EXPECT_EQ(p["feature_type"], "oracle");
    EXPECT_EQ(p["frame_id"], "sage_color_optical");
    const int64_t ns = p["stamp_ns"];
    if (prev >= 0) {
      EXPECT_NEAR(static_cast<double>(ns - prev) * 1e-9, 0.5, 0.1);
    }
    prev = ns;
  }
  ASSERT_TRUE(a.contains("query"));
  EXPECT_EQ(a["query"]["text"], "chairs");
  const auto b = oracle_run(test_name() + "_b");
  EXPECT_EQ(a["patches"], b["patches"]);
}

}  // namespace
}  // namespace sage::testing
