#include "components/common/result.h"

#include <memory>
#include <string>

#include <gtest/gtest.h>

namespace sage::common {
namespace {

Result<int> parse_positive(int v) {
  if (v <= 0) return Error{"not positive: " + std::to_string(v)};
  return v;
}

Status check_even(int v) {
  if (v % 2) return Error{"odd"};
  return ok_status();
}

TEST(Result, ValueAndError) {
  Result<int> a = parse_positive(3);
  ASSERT_TRUE(a.ok());
  EXPECT_TRUE(static_cast<bool>(a));
  EXPECT_EQ(a.value(), 3);
  EXPECT_EQ(*a, 3);
  EXPECT_EQ(a.value_or(7), 3);

  Result<int> b = parse_positive(-1);
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.error().message, "not positive: -1");
  EXPECT_EQ(b.value_or(7), 7);
}

TEST(Result, MoveOnlyAndStrings) {
  Result<std::unique_ptr<int>> p = std::make_unique<int>(5);
  ASSERT_TRUE(p.ok());
  std::unique_ptr<int> owned = std::move(p).value();
  EXPECT_EQ(*owned, 5);

  Result<std::string> s = std::string("abc");
  EXPECT_EQ(s->size(), 3u);
  Result<std::string> e = Error{"boom"};
  EXPECT_EQ(e.value_or("fallback"), "fallback");
}

TEST(Status, OkAndError) {
  EXPECT_TRUE(check_even(2).ok());
  Status s = check_even(3);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().message, "odd");
  EXPECT_TRUE(Status{}.ok());
}

#ifndef NDEBUG
TEST(ResultDeathTest, ValueOnErrorAsserts) {
  Result<int> b = Error{"x"};
  EXPECT_DEATH((void)b.value(), "value\\(\\) called on an error");
}
#endif

}  // namespace
}  // namespace sage::common
