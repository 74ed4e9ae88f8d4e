#include "components/record/recorder.h"

#include <filesystem>

#include <gtest/gtest.h>

#include "components/common/config.h"

namespace sage::record {
namespace {

namespace fs = std::filesystem;
using common::Time;

fs::path temp(const std::string& name) {
  const auto dir = fs::temp_directory_path() / "sage-recorder-test";
  fs::create_directories(dir);
  return dir / name;
}

std::vector<uint8_t> cdr(size_t n, uint8_t fill) {
  std::vector<uint8_t> v(4 + n, fill);
  v[0] = 0;
  v[1] = 1;  // CDR_LE
  v[2] = v[3] = 0;
  return v;
}

TEST(Recorder, ConfigIsValidatedAndBadOnesRefused) {
  RecorderConfig c;
  EXPECT_TRUE(common::validate(c).ok());
  c.compression = "lz5";
  EXPECT_FALSE(common::validate(c).ok());
  EXPECT_FALSE(Recorder::open(temp("x.mcap").string(), c).ok());
  EXPECT_FALSE(Recorder::open("", RecorderConfig{}).ok());
  EXPECT_FALSE(Recorder::open("/nonexistent-dir/x.mcap", RecorderConfig{}).ok());
}

TEST(Recorder, TopicNamesAndQosFollowTheRos2Profile) {
  EXPECT_EQ(ros_topic_name("rt/sage/odometry"), "/sage/odometry");
  EXPECT_EQ(ros_topic_name("rt/clock"), "/clock");
  EXPECT_EQ(ros_topic_name("other"), "other");
  EXPECT_EQ(dds_topic_name("/sage/odometry"), "rt/sage/odometry");
  EXPECT_EQ(dds_topic_name("rt/clock"), "rt/clock");
  const std::string y = offered_qos_yaml(true, true, 1);
  EXPECT_NE(y.find("- history: keep_last\n  depth: 1\n  reliability: reliable\n"
                   "  durability: transient_local\n"),
            std::string::npos)
      << y;
  EXPECT_NE(offered_qos_yaml(false, false, 2).find("best_effort"), std::string::npos);
}

// Samples in, a complete ros2-profile file out; bad samples are refused and counted; a tick
// after flush_every_s puts the open chunk on disk (what a crash would keep).
TEST(Recorder, RecordsSamplesRefusesNonCdrAndFlushesOnTime) {
  const auto path = temp("rec.mcap");
  RecorderConfig cfg;
  cfg.flush_every_s = 0.5;
  auto r = Recorder::open(path.string(), cfg);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const uint16_t odom = (*r)->add_topic({"rt/sage/odometry", "nav_msgs/msg/Odometry", "float64 x\n",
                                         offered_qos_yaml(true, false, 10)})
                            .value();
  const uint16_t depth = (*r)->add_topic({"rt/sage/camera/depth", "sensor_msgs/msg/Image",
                                          "uint32 height\n", offered_qos_yaml(true, false, 2)})
                             .value();
  const uint16_t color = (*r)->add_topic({"rt/sage/camera/color", "sensor_msgs/msg/Image",
                                          "uint32 height\n", offered_qos_yaml(true, false, 2)})
                             .value();
  const Time t0 = Time::from_seconds(100.0);
  ASSERT_TRUE((*r)->tick(t0).ok());
  for (int k = 0; k < 30; ++k) {
    const Time t = t0 + common::Duration::from_seconds(k / 30.0);
    ASSERT_TRUE((*r)->on_sample(odom, t, t - common::Duration::from_seconds(0.001),
                                cdr(300, static_cast<uint8_t>(k)))
                    .ok());
    if (k % 2 == 0) {
      ASSERT_TRUE((*r)->on_sample(depth, t, t, cdr(20000, 7)).ok());
    }
    ASSERT_TRUE((*r)->tick(t).ok());
  }
  // Before close: the chunk flushed at 0.5 s is on disk and readable.
  fs::copy_file(path, temp("rec_crash.mcap"), fs::copy_options::overwrite_existing);
  {
    auto rd = McapReader::open(temp("rec_crash.mcap").string());
    ASSERT_TRUE(rd.ok());
    size_t n = 0;
    ASSERT_TRUE((*rd)->read_messages([&](const McapMessageView&) { return ++n, true; }).ok());
    EXPECT_GE(n, 15u * 3 / 2) << "the samples of the first 0.5 s were flushed";
    EXPECT_TRUE((*rd)->truncated());
  }
  EXPECT_FALSE((*r)->on_sample(odom, t0, t0, std::vector<uint8_t>{1, 2}).ok());
  EXPECT_FALSE((*r)->on_sample(odom, t0, t0, std::vector<uint8_t>{0, 0x10, 0, 0, 1}).ok())
      << "XCDR2 / other encapsulations are not what our writers send";
  EXPECT_FALSE((*r)->on_sample(9, t0, t0, cdr(4, 0)).ok());
  EXPECT_EQ((*r)->counts()[0].rejected, 2u);
  ASSERT_TRUE((*r)->close().ok());
  EXPECT_EQ((*r)->messages(), 45u);

  auto rd = McapReader::open(path.string());
  ASSERT_TRUE(rd.ok());
  auto info = (*rd)->info();
  ASSERT_TRUE(info.ok());
  EXPECT_TRUE(info->from_summary);
  EXPECT_EQ(info->schemas.size(), 2u) << "one schema per type, shared by depth and colour";
  EXPECT_EQ(info->channels.at(odom).topic, "/sage/odometry");
  EXPECT_EQ(info->channels.at(odom).metadata.at("dds_topic"), "rt/sage/odometry");
  EXPECT_EQ(info->channels.at(color).schema_id, info->channels.at(depth).schema_id);
  EXPECT_EQ(info->statistics.channel_message_counts.at(odom), 30u);
  std::vector<uint32_t> seq;
  uint64_t publish_before_log = 0;
  ASSERT_TRUE((*rd)
                  ->read_messages([&](const McapMessageView& m) {
                    if (m.channel_id == odom) {
                      seq.push_back(m.sequence);
                      publish_before_log += m.publish_time_ns < m.log_time_ns;
                    }
                    return true;
                  })
                  .ok());
  ASSERT_EQ(seq.size(), 30u);
  for (uint32_t k = 0; k < 30; ++k) EXPECT_EQ(seq[k], k);
  EXPECT_EQ(publish_before_log, 30u);
  const std::string text = format_info(*info);
  EXPECT_NE(text.find("/sage/odometry"), std::string::npos) << text;
  EXPECT_NE(text.find("nav_msgs/msg/Odometry"), std::string::npos) << text;
  EXPECT_NE(text.find("45 messages over 0.97 s"), std::string::npos) << text;
  // 30 messages over the file's 0.967 s (the rate is over the whole recording).
  EXPECT_NE(text.find("31.03"), std::string::npos) << text;
}

}  // namespace
}  // namespace sage::record
