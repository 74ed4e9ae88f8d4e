#include "components/common/log.h"

#include <sstream>
#include <thread>

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>

namespace sage::common {
namespace {

struct Captured {
  std::ostringstream out;
  std::shared_ptr<spdlog::logger> log;
  explicit Captured(const char* component) {
    auto sink = std::make_shared<spdlog::sinks::ostream_sink_mt>(out);
    log = make_logger(component, {sink});
    log->set_level(spdlog::level::trace);
  }
  size_t count(const std::string& needle) const {
    const std::string s = out.str();
    size_t n = 0;
    for (size_t p = s.find(needle); p != std::string::npos; p = s.find(needle, p + 1)) ++n;
    return n;
  }
};

TEST(Log, LoggerIsSharedPerComponentWithPattern) {
  auto a = logger("mapping");
  auto b = logger("mapping");
  auto c = logger("planning");
  EXPECT_EQ(a.get(), b.get());
  EXPECT_NE(a.get(), c.get());
  EXPECT_EQ(a->name(), "mapping");

  Captured cap("semantics");
  cap.log->info("hello {}", 42);
  const std::string line = cap.out.str();
  // [HH:MM:SS.mmm] [semantics] [info] hello 42
  ASSERT_GE(line.size(), 15u);
  EXPECT_EQ(line[0], '[');
  EXPECT_EQ(line[3], ':');
  EXPECT_EQ(line[9], '.');
  EXPECT_EQ(line[13], ']');
  EXPECT_NE(line.find("] [semantics] [info] hello 42"), std::string::npos) << line;
}

TEST(Log, ParseLevel) {
  EXPECT_EQ(parse_log_level("trace"), spdlog::level::trace);
  EXPECT_EQ(parse_log_level("DEBUG"), spdlog::level::debug);
  EXPECT_EQ(parse_log_level("warn"), spdlog::level::warn);
  EXPECT_EQ(parse_log_level("warning"), spdlog::level::warn);
  EXPECT_EQ(parse_log_level("error"), spdlog::level::err);
  EXPECT_EQ(parse_log_level("off"), spdlog::level::off);
  EXPECT_FALSE(parse_log_level("loud").has_value());
}

TEST(Log, LevelFromEnv) {
  bool invalid = true;
  ::setenv("SAGE_LOG_LEVEL", "debug", 1);
  EXPECT_EQ(log_level_from_env(&invalid), spdlog::level::debug);
  EXPECT_FALSE(invalid);
  ::setenv("SAGE_LOG_LEVEL", "bogus", 1);
  EXPECT_EQ(log_level_from_env(&invalid), spdlog::level::info);
  EXPECT_TRUE(invalid);
  ::unsetenv("SAGE_LOG_LEVEL");
  EXPECT_EQ(log_level_from_env(&invalid), spdlog::level::info);
  EXPECT_FALSE(invalid);
}

TEST(LogOnce, FirstOncePerKey) {
  LogOnce once;
  EXPECT_TRUE(once.first("a"));
  EXPECT_FALSE(once.first("a"));
  EXPECT_TRUE(once.first("b"));
  EXPECT_EQ(once.size(), 2u);
  once.reset();
  EXPECT_TRUE(once.first("a"));
}

TEST(LogOnce, ThreadSafe) {
  LogOnce once;
  std::atomic<int> firsts{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&] {
      for (int i = 0; i < 1000; ++i) {
        if (once.first("key" + std::to_string(i % 10))) ++firsts;
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(firsts.load(), 10);
}

TEST(RejectCounter, LogsOncePerReasonAndCounts) {
  Captured cap("transport");
  RejectCounter rejects(cap.log, "depth image");
  EXPECT_EQ(rejects.reject("bad size", "data length 3 != height*step 4"), 1u);
  EXPECT_EQ(rejects.reject("bad size", "data length 5 != height*step 4"), 2u);
  EXPECT_EQ(rejects.reject("bad size"), 3u);
  EXPECT_EQ(rejects.reject("unknown encoding", "unknown encoding 'foo'"), 1u);

  EXPECT_EQ(cap.count("rejected depth image: bad size"), 1u) << cap.out.str();
  EXPECT_EQ(cap.count("data length 3 != height*step 4"), 1u);
  EXPECT_EQ(cap.count("data length 5"), 0u);
  EXPECT_EQ(cap.count("rejected depth image: unknown encoding: unknown encoding 'foo'"), 1u);
  EXPECT_EQ(cap.count("[warning]"), 2u) << cap.out.str();

  EXPECT_EQ(rejects.count("bad size"), 3u);
  EXPECT_EQ(rejects.count("unknown encoding"), 1u);
  EXPECT_EQ(rejects.count("never"), 0u);
  EXPECT_EQ(rejects.total(), 4u);
  const auto snap = rejects.snapshot();
  ASSERT_EQ(snap.size(), 2u);
  EXPECT_EQ(snap[0], (std::pair<std::string, uint64_t>{"bad size", 3}));
  EXPECT_EQ(snap[1], (std::pair<std::string, uint64_t>{"unknown encoding", 1}));

  rejects.log_summary();
  EXPECT_NE(cap.out.str().find("rejected depth image total 4 (bad size: 3, unknown encoding: 1)"),
            std::string::npos)
      << cap.out.str();
}

TEST(RejectCounter, ThreadSafe) {
  Captured cap("explorer");
  RejectCounter rejects(cap.log, "odometry");
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      for (int i = 0; i < 500; ++i) rejects.reject(i % 2 ? "nan" : "stale", std::to_string(t));
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(rejects.total(), 2000u);
  EXPECT_EQ(rejects.count("nan"), 1000u);
  EXPECT_EQ(cap.count("[warning]"), 2u);
}

}  // namespace
}  // namespace sage::common
