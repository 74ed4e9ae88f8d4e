// common::tool_main: the one main scaffold (help, the flag loop, exit codes).
#include "components/common/tool_main.h"

#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace sage::common {
namespace {

// Runs tool_main over `args` with a parser that accepts --flag, --value V and words.
struct Harness {
  std::vector<std::string> words;
  bool flag = false;
  std::string value;
  bool ran = false;
  std::function<int()> body = [] { return 0; };

  int operator()(std::vector<std::string> args, MainSpec spec = {"test-tool", "HELP\n"}) {
    ran = false;
    return tool_main(
        std::move(args), spec, {},
        [&](ArgCursor& a) {
          if (a.is("--flag")) return flag = true;
          if (a.is("--value")) return value = a.value(), true;
          if (a.current().rfind("-", 0) == 0) return false;
          words.push_back(a.current());
          return true;
        },
        [&] {
          ran = true;
          return body();
        });
  }
};

TEST(ToolMain, HandsEveryArgumentToTheParserThenRuns) {
  Harness h;
  EXPECT_EQ(h({"start", "--flag", "--value", "v1", "now"}), kExitOk);
  EXPECT_TRUE(h.ran);
  EXPECT_TRUE(h.flag);
  EXPECT_EQ(h.value, "v1");
  EXPECT_EQ(h.words, (std::vector<std::string>{"start", "now"}));
}

TEST(ToolMain, HelpPrintsTheTextAndDoesNotRun) {
  Harness h;
  testing::internal::CaptureStdout();
  EXPECT_EQ(h({"start", "--help"}), kExitOk);
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "HELP\n");
  EXPECT_FALSE(h.ran);
}

TEST(ToolMain, BadArgumentsExitWithTheUsageCode) {
  Harness h;
  EXPECT_EQ(h({"--bogus"}), kExitUsage);  // unknown option
  EXPECT_FALSE(h.ran);
  EXPECT_EQ(h({"--value"}), kExitUsage);  // a flag without its value
  EXPECT_FALSE(h.ran);
  EXPECT_EQ(h({"--bogus"}, {"test-tool", "", /*usage_exit=*/1}), 1);
  h.body = []() -> int { throw std::invalid_argument("bad query"); };
  EXPECT_EQ(h({}), kExitUsage);
}

TEST(ToolMain, OtherFailuresExitWithTheFailureCode) {
  Harness h;
  h.body = []() -> int { throw std::runtime_error("no explorer listening"); };
  EXPECT_EQ(h({}), kExitUsage);  // a node that cannot start: a usage error by default
  EXPECT_EQ(h({}, {"test-tool", "", kExitUsage, kExitFailure}), kExitFailure);
  h.body = [] { return 3; };  // run's own code is the exit code
  EXPECT_EQ(h({}), 3);
}

TEST(ToolMain, TakeRemovesItsFlagsBeforeTheParserSeesThem) {
  std::vector<std::string> seen;
  const int rc = tool_main(
      {"--layer", "x", "word"}, {"test-tool", ""},
      [](std::vector<std::string>& args) { args.erase(args.begin(), args.begin() + 2); },
      [&](ArgCursor& a) {
        seen.push_back(a.current());
        return true;
      },
      [] { return kExitOk; });
  EXPECT_EQ(rc, kExitOk);
  EXPECT_EQ(seen, (std::vector<std::string>{"word"}));
}

}  // namespace
}  // namespace sage::common
