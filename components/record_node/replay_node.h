// sage-replay's DDS adapter (docs/recording.md, "Replay"): republishes a recording's messages
// on their DDS topics, with the topic table's QoS, at the times record::ReplayTimeline gives.
// The recorded CDR is validated against the topic's type (dds_stream_normalize_data: lengths,
// bounds, byte order) before it is decoded and written; a message that fails is counted and
// skipped, never sent. Processes that read the topics cannot tell replay from the vehicle.
#pragma once

#include <atomic>
#include <map>
#include <memory>
#include <span>
#include <string>

#include <spdlog/spdlog.h>

#include "components/record/mcap.h"
#include "components/record/replay.h"
#include "components/transport/endpoint.h"
#include "components/transport/participant.h"

namespace sage::record {

struct ReplayStats {
  uint64_t published = 0, skipped_topic = 0, refused = 0, dropped = 0;
  uint64_t passes = 0;
};

class ReplayNode {
 public:
  ReplayNode(const transport::Participant& p, const std::string& file, const ReplayOptions& o,
             std::shared_ptr<spdlog::logger> log);
  // Plays the file (every pass with loop) until done or `stop` turns true. Errors: the file
  // (unreadable, corrupt); a cut file plays up to its last complete record.
  common::Status run(const std::atomic<bool>& stop);
  const ReplayStats& stats() const { return stats_; }

 private:
  struct Channel {
    bool play = false;
    const dds_topic_descriptor_t* descriptor = nullptr;
    std::unique_ptr<transport::RawWriter> writer;
    bool warned = false;
  };
  Channel& channel(const McapChannel& c);
  void on_message(Channel& ch, const McapChannel& c, std::span<const uint8_t> cdr);

  const transport::Participant& p_;
  std::string file_;
  ReplayOptions options_;
  std::shared_ptr<spdlog::logger> log_;
  std::vector<const transport::TopicInfo*> wanted_;  // empty = every SAGE topic
  std::map<uint16_t, Channel> channels_;
  ReplayStats stats_;
};

// Decodes recorded CDR (4-byte encapsulation header + XCDR1 body) into a zeroed sample of
// the descriptor's type; false (sample untouched but for what dds_stream_read allocated,
// which the caller frees with dds_stream_free_sample) when the bytes do not fit the type.
bool decode_cdr(const dds_topic_descriptor_t* descriptor, std::span<const uint8_t> cdr,
                void* sample);

}  // namespace sage::record
