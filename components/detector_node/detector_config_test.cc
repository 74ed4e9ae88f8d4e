#include "components/detector_node/detector_config.h"

#include <gtest/gtest.h>

#include "components/common/config.h"

namespace sage::detection {
namespace {

TEST(DetectorConfig, TheDefaultIsTheOracleOnEveryColourFrame) {
  DetectorServerConfig c;
  auto d = make_detector(c);
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_EQ((*d)->backend(), "oracle");
  EXPECT_TRUE((*d)->needs_simulated_perception());
  EXPECT_EQ(c.frames.rate_hz, 0.0);
  const auto& classes = (*d)->classes();
  EXPECT_NE(std::find(classes.begin(), classes.end(), "chair"), classes.end());
  EXPECT_EQ(std::find(classes.begin(), classes.end(), "plant"), classes.end());
}

TEST(DetectorConfig, UnknownBackendsKeysAndClassesAreErrors) {
  DetectorServerConfig c;
  c.backend = "maskrcnn";
  EXPECT_FALSE(make_detector(c).ok());
  auto bad =
      common::load_config_from_string<DetectorServerConfig>("backend: oracle\nrate: 2\n", "");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("unknown key"), std::string::npos);
  c = DetectorServerConfig{};
  c.oracle.classes = {"chair", "unicorn"};
  auto r = make_detector(c);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("unicorn"), std::string::npos);
}

}  // namespace
}  // namespace sage::detection
