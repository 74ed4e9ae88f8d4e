#include "components/record_node/replay_node.h"

#include <chrono>
#include <cstring>
#include <thread>
#include <vector>

#include <dds/ddsi/ddsi_cdrstream.h>

#include "sage_msgs/reflection.h"

#include "components/record/recorder.h"
#include "components/record_node/record_node.h"

namespace sage::record {

using common::Error;

bool decode_cdr(const dds_topic_descriptor_t* descriptor, std::span<const uint8_t> cdr,
                void* sample) {
  if (cdr.size() < 4 || cdr[0] != 0 || cdr[1] > 1) return false;  // plain CDR, BE or LE
  const bool big_endian = cdr[1] == 0;
  const bool bswap = big_endian == (std::endian::native == std::endian::little);
  std::vector<char> body(cdr.begin() + 4, cdr.end());
  if (body.size() > UINT32_MAX) return false;
  const auto size = static_cast<uint32_t>(body.size());
  uint32_t off = 0;
  if (dds_stream_normalize_data(body.data(), &off, size, bswap, CDR_ENC_VERSION_1,
                                descriptor->m_ops) == nullptr) {
    return false;
  }
  dds_istream_t is;
  dds_istream_init(&is, size, body.data(), CDR_ENC_VERSION_1);
  dds_stream_read(&is, static_cast<char*>(sample), descriptor->m_ops);
  dds_istream_fini(&is);
  return true;
}

ReplayNode::ReplayNode(const transport::Participant& p, const std::string& file,
                       const ReplayOptions& o, std::shared_ptr<spdlog::logger> log)
    : p_(p), file_(file), options_(o), log_(std::move(log)) {
  if (auto s = validate(o); !s.ok()) throw std::invalid_argument(s.error().message);
  if (!o.topics.empty()) {
    auto t = select_topics(o.topics);
    if (!t.ok()) throw std::invalid_argument(t.error().message);
    wanted_ = *t;
  }
}

ReplayNode::Channel& ReplayNode::channel(const McapChannel& c) {
  auto [it, added] = channels_.try_emplace(c.id);
  Channel& ch = it->second;
  if (!added) return ch;
  const auto dds =
      c.metadata.count("dds_topic") ? c.metadata.at("dds_topic") : dds_topic_name(c.topic);
  const auto* info = transport::find_topic(dds);
  if (info == nullptr) {
    log_->warn("'{}' is not a SAGE topic: not replayed", c.topic);
    return ch;
  }
  if (!wanted_.empty() && std::find(wanted_.begin(), wanted_.end(), info) == wanted_.end()) {
    return ch;
  }
  const auto* type = msgs::find_type(info->type_name);
  if (type == nullptr || c.message_encoding != "cdr") {
    log_->warn("'{}' ({} messages) cannot be replayed", c.topic, c.message_encoding);
    return ch;
  }
  ch.play = true;
  ch.descriptor = type->descriptor;
  ch.writer = std::make_unique<transport::RawWriter>(p_, type->descriptor, info->name, info->qos);
  log_->info("replaying {} as {} ({})", c.topic, info->name, info->type_name);
  return ch;
}

void ReplayNode::on_message(Channel& ch, const McapChannel& c, std::span<const uint8_t> cdr) {
  std::vector<char> sample(ch.descriptor->m_size, 0);
  const bool ok = decode_cdr(ch.descriptor, cdr, sample.data());
  if (ok) {
    if (ch.writer->write(sample.data()) == transport::WriteResult::kOk) {
      ++stats_.published;
    } else {
      ++stats_.dropped;
    }
  } else {
    ++stats_.refused;
    if (!ch.warned) {
      log_->warn("a message on {} does not decode as {} (skipped; further ones are counted)",
                 c.topic, ch.descriptor->m_typename);
      ch.warned = true;
    }
  }
  dds_stream_free_sample(sample.data(), ch.descriptor->m_ops);
}

common::Status ReplayNode::run(const std::atomic<bool>& stop) {
  auto reader = McapReader::open(file_);
  if (!reader.ok()) return reader.error();
  auto info = (*reader)->info();
  if (!info.ok()) return info.error();
  if (info->statistics.message_count == 0) return Error{"replay: " + file_ + " has no messages"};
  const ReplayTimeline timeline(options_, info->statistics.message_start_time_ns,
                                info->statistics.message_end_time_ns);
  // Wall time on the steady clock (pacing only; the messages carry their own stamps).
  const auto steady_start = std::chrono::steady_clock::now();
  const common::Time start;  // zero: due times are offsets from steady_start
  for (uint64_t pass = 0; !stop.load(); ++pass) {
    auto s = (*reader)->read_messages([&](const McapMessageView& m) {
      if (stop.load()) return false;
      if (!timeline.plays(m.log_time_ns)) return true;
      const McapChannel& c = (*reader)->channels().at(m.channel_id);
      Channel& ch = channel(c);
      if (!ch.play) {
        ++stats_.skipped_topic;
        return true;
      }
      const auto due = timeline.due(m.log_time_ns, start, pass);
      std::this_thread::sleep_until(steady_start + std::chrono::nanoseconds(due.nanoseconds()));
      on_message(ch, c, m.data);
      return true;
    });
    if (!s.ok()) return s;
    ++stats_.passes;
    if ((*reader)->truncated() && pass == 0) {
      log_->warn("{} is cut: replayed up to its last complete record", file_);
    }
    if (!options_.loop) break;
  }
  return common::ok_status();
}

}  // namespace sage::record
