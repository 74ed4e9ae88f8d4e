#include "components/common/stop_signal.h"

#include <csignal>

#include <gtest/gtest.h>

namespace sage::common {
namespace {

TEST(StopSignal, SigtermSetsTheFlagInsteadOfKillingTheProcess) {
  install_stop_handlers();
  install_stop_handlers();  // idempotent
  EXPECT_FALSE(stop_requested());
  ASSERT_EQ(std::raise(SIGTERM), 0);  // the process survives: the handler only sets the flag
  EXPECT_TRUE(stop_requested());
  request_stop();
  EXPECT_TRUE(stop_requested());
}

}  // namespace
}  // namespace sage::common
