// The recorder's core (docs/recording.md): DDS samples, as the CDR bytes that crossed the
// wire, into an MCAP file of the ros2 profile, and what `sage-record --info` prints. Core, no
// DDS: the adapter (components/record_node) hands it each sample's bytes and times.
//
//   auto rec = Recorder::open("flight.mcap", RecorderConfig{});
//   uint16_t ch = *rec->add_topic({"rt/sage/odometry", "nav_msgs/msg/Odometry", msg_text,
//                                  offered_qos_yaml(true, false, 10)});
//   rec->on_sample(ch, received, published, cdr);   // every sample
//   rec->tick(now);                                  // flushes a chunk every flush_every_s
//   rec->close();                                    // summary and index: a complete file
//
// Channels carry the ROS 2 topic name ("/sage/odometry" for the DDS topic
// "rt/sage/odometry"), so rosbag2 and Foxglove show the names ROS 2 tools use, plus the
// metadata "offered_qos_profiles" (the ros2 profile's YAML) and "dds_topic". Messages: log
// time = when the recorder received the sample, publish time = the writer's source
// timestamp, sequence = the channel's count.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "components/common/clock.h"
#include "components/common/config_fwd.h"
#include "components/common/result.h"
#include "components/record/mcap.h"

namespace sage::record {

struct RecorderConfig {
  std::string compression = "zstd";    // "zstd" | "none"
  size_t chunk_size_bytes = 4u << 20;  // uncompressed records per chunk
  double flush_every_s = 1.0;          // a crash loses at most this much of the recording
};
void declare_config(RecorderConfig& c, common::ConfigDeclarer& d);

struct RecordedTopic {
  std::string dds_topic;  // "rt/sage/odometry"
  std::string ros2_type;  // "nav_msgs/msg/Odometry"
  std::string ros2msg;    // the schema text (TypeInfo::ros2msg)
  std::string qos_yaml;   // offered_qos_profiles
};

struct TopicCounts {
  std::string dds_topic;
  uint64_t messages = 0, bytes = 0, rejected = 0;
};

class Recorder {
 public:
  static common::Result<std::unique_ptr<Recorder>> open(const std::string& path,
                                                        const RecorderConfig& config);
  // One channel per topic (a schema per type, shared). Errors: the writer's.
  common::Result<uint16_t> add_topic(const RecordedTopic& t);
  // Errors (the sample is not written, the topic's rejected count goes up): an unknown
  // channel, fewer than 4 bytes, an encapsulation header other than plain CDR (XCDR1,
  // either byte order: 00 00 or 00 01), a non-finite / negative time; a write failure.
  common::Status on_sample(uint16_t channel, common::Time received, common::Time published,
                           std::span<const uint8_t> cdr);
  // Flushes the open chunk when flush_every_s has passed since the last flush.
  common::Status tick(common::Time now);
  common::Status close();

  const std::vector<TopicCounts>& counts() const { return counts_; }
  uint64_t messages() const;
  uint64_t bytes_written() const { return writer_->bytes_written(); }
  uint64_t payload_bytes() const;

 private:
  Recorder() = default;
  RecorderConfig config_;
  std::unique_ptr<McapWriter> writer_;
  std::vector<std::pair<std::string, uint16_t>> schemas_;  // ros2 type -> schema id
  std::vector<TopicCounts> counts_;                        // index = channel - 1
  common::Time last_flush_;
  bool have_flush_time_ = false;
};

// "rt/sage/odometry" -> "/sage/odometry"; a name without the "rt/" prefix is returned as is.
std::string ros_topic_name(std::string_view dds_topic);
// "/sage/odometry" -> "rt/sage/odometry"; "rt/..." is returned as is.
std::string dds_topic_name(std::string_view ros_topic);
// The ros2 profile's offered_qos_profiles YAML for one writer of these policies.
std::string offered_qos_yaml(bool reliable, bool transient_local, uint32_t depth);
// `sage-record --info`: profile, duration, size, chunks, and per topic its type, count and rate.
std::string format_info(const McapInfo& info);

}  // namespace sage::record
