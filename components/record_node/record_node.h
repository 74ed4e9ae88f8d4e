// sage-record's DDS adapter (docs/recording.md): one reader per recorded topic of the topic
// table, with the topic's own QoS (latched topics give their last value to the recorder when
// it joins late), samples taken as the serialised CDR that arrived (dds_takecdr: the bytes
// on the wire, never decoded and re-encoded) and handed to record::Recorder; a topic's
// channel is added at its first sample, so the file lists only topics that had data. Core
// logic (names, QoS text, validation, the file) lives in components/record.
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "sage_msgs/reflection.h"

#include "components/common/clock.h"
#include "components/record/recorder.h"
#include "components/transport/endpoint.h"
#include "components/transport/participant.h"
#include "components/transport/topics.h"

namespace sage::record {

// Takes every sample waiting in `reader` as the CDR that arrived (dds_takecdr; dispose and
// unregister notifications skipped): f(bytes, the writer's source timestamp in ns) for each.
// The bytes are valid during the call.
void take_serialized(dds_entity_t reader,
                     const std::function<void(std::span<const uint8_t>, int64_t)>& f);

// The topics `spec` names: empty = every topic of the table; else a comma-separated list of
// DDS ("rt/sage/odometry") or ROS ("/sage/odometry") names. Errors name an unknown topic.
common::Result<std::vector<const transport::TopicInfo*>> select_topics(const std::string& spec);

class RecordNode {
 public:
  RecordNode(const transport::Participant& p, Recorder& recorder,
             const std::vector<const transport::TopicInfo*>& topics, const common::Clock& clock,
             std::shared_ptr<spdlog::logger> log);
  // Waits up to `timeout` for data, then takes every sample that is there (all topics),
  // writes them in the order of their source timestamps (so that a replay publishes, say, the
  // odometry a depth frame needs before the frame, as the vehicle did) with the time of the
  // pass as their log time, and lets the recorder flush when its time has come. Returns the
  // samples recorded.
  size_t spin_once(std::chrono::milliseconds timeout);

 private:
  struct Topic {
    const transport::TopicInfo* info = nullptr;
    const msgs::TypeInfo* type = nullptr;
    std::unique_ptr<transport::RawReader> reader;
    uint16_t channel = 0;  // 0 until the first sample: a silent topic gets no channel
    bool warned = false;
  };
  struct Pending {
    Topic* topic;
    common::Time published;
    std::vector<uint8_t> cdr;
  };
  void on_data(Topic& t);  // the one input: samples of a topic (into pending_)

  Recorder& recorder_;
  const common::Clock& clock_;
  std::shared_ptr<spdlog::logger> log_;
  std::vector<Topic> topics_;
  transport::Entity waitset_;
  std::vector<Pending> pending_;  // one pass over the readers, written in source-time order
  bool write_failed_ = false;
};

}  // namespace sage::record
