#include "components/common/args.h"

#include <gtest/gtest.h>

namespace sage::common {
namespace {

TEST(ArgCursor, WalksFlagsAndValues) {
  const std::vector<std::string> args{"--scene", "gen:3", "--lockstep", "-h"};
  std::string scene;
  bool lockstep = false, help = false;
  for (ArgCursor a(args); a.next();) {
    if (a.is("--scene")) {
      scene = a.value();
    } else if (a.is("--lockstep")) {
      lockstep = true;
    } else if (a.is_help()) {
      help = true;
    } else {
      a.unknown();
    }
  }
  EXPECT_EQ(scene, "gen:3");
  EXPECT_TRUE(lockstep);
  EXPECT_TRUE(help);
}

TEST(ArgCursor, MissingValueAndUnknownFlagAreClearErrors) {
  const std::vector<std::string> missing{"--seed"};
  ArgCursor a(missing);
  ASSERT_TRUE(a.next());
  try {
    a.value();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "--seed needs a value");
  }
  const std::vector<std::string> bogus{"--bogus"};
  ArgCursor b(bogus);
  ASSERT_TRUE(b.next());
  try {
    b.unknown();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown option '--bogus' (see --help)");
  }
  const std::vector<std::string> none;
  EXPECT_FALSE(ArgCursor(none).next());
}

}  // namespace
}  // namespace sage::common
