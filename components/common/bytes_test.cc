#include "components/common/bytes.h"

#include <gtest/gtest.h>

namespace sage::common {
namespace {

TEST(Bytes, ValuesRoundTripAndShortReadsAreErrors) {
  ByteWriter w;
  w.u8(7);
  w.u32(123456);
  w.i64(-5);
  w.f64(0.125);
  w.str("fire extinguisher");
  w.array(std::vector<float>{1.5f, -2.0f});
  ByteReader r(w.data());
  EXPECT_EQ(r.u8(), 7);
  EXPECT_EQ(r.u32(), 123456u);
  EXPECT_EQ(r.i64(), -5);
  EXPECT_EQ(r.f64(), 0.125);
  EXPECT_EQ(r.str(), "fire extinguisher");
  EXPECT_EQ(r.array<float>(), (std::vector<float>{1.5f, -2.0f}));
  EXPECT_TRUE(r.ok() && r.at_end());
  ByteReader short_read(std::string_view(w.data()).substr(0, 20));
  (void)short_read.u8();
  (void)short_read.u32();
  (void)short_read.i64();
  (void)short_read.f64();
  EXPECT_EQ(short_read.str(), "");
  EXPECT_FALSE(short_read.status().ok());
  // A length that claims more than there is (a corrupt count) is an error, not an allocation.
  ByteWriter huge;
  huge.u64(uint64_t{1} << 60);
  ByteReader hr(huge.data());
  EXPECT_TRUE(hr.array<double>().empty());
  EXPECT_FALSE(hr.ok());
}

TEST(Bytes, FramedFilesRefuseForeignTruncatedCorruptAndOtherVersions) {
  const std::string payload = "the map";
  const std::string f = frame_file("SAGEMAP", 1, payload);
  EXPECT_EQ(unframe_file(f, "SAGEMAP", 1).value(), payload);
  EXPECT_NE(unframe_file(f, "SAGEMEM", 1).error().message.find("not a SAGEMEM file"),
            std::string::npos);
  EXPECT_NE(unframe_file(f, "SAGEMAP", 2).error().message.find("version 1"), std::string::npos);
  for (size_t n = 0; n < f.size(); ++n) {
    EXPECT_FALSE(unframe_file(f.substr(0, n), "SAGEMAP", 1).ok()) << n << " bytes";
  }
  std::string bad = f;
  bad.back() ^= 1;
  EXPECT_NE(unframe_file(bad, "SAGEMAP", 1).error().message.find("checksum"), std::string::npos);
  EXPECT_FALSE(unframe_file("{\"json\": 1}", "SAGEMAP", 1).ok());
}

}  // namespace
}  // namespace sage::common
