#include "components/record/recorder.h"

#include <algorithm>
#include <cstdio>
#include <iomanip>
#include <sstream>

#include "components/common/config.h"

namespace sage::record {

using common::Error;
using common::Result;
using common::Status;

void declare_config(RecorderConfig& c, common::ConfigDeclarer& d) {
  d.name("RecorderConfig");
  d.field("compression", c.compression).one_of({"zstd", "none"});
  d.field("chunk_size_bytes", c.chunk_size_bytes, "B").in_range(size_t{4096}, size_t{1} << 30);
  d.field("flush_every_s", c.flush_every_s, "s").in_range(0.01, 3600.0);
}

Result<std::unique_ptr<Recorder>> Recorder::open(const std::string& path,
                                                 const RecorderConfig& config) {
  if (path.empty()) return Error{"record: no output file"};
  if (!(config.flush_every_s > 0.0)) return Error{"record: flush_every_s must be > 0"};
  auto compression = parse_compression(config.compression);
  if (!compression.ok()) return Error{"record: " + compression.error().message};
  McapWriterOptions o;
  o.compression = *compression;
  o.chunk_size_bytes = config.chunk_size_bytes;
  auto w = McapWriter::open(path, o);
  if (!w.ok()) return w.error();
  std::unique_ptr<Recorder> r(new Recorder());
  r->config_ = config;
  r->writer_ = std::move(*w);
  return r;
}

Result<uint16_t> Recorder::add_topic(const RecordedTopic& t) {
  uint16_t schema = 0;
  for (const auto& [type, id] : schemas_) {
    if (type == t.ros2_type) schema = id;
  }
  if (schema == 0) {
    auto s = writer_->add_schema(t.ros2_type, "ros2msg", t.ros2msg);
    if (!s.ok()) return s.error();
    schema = *s;
    schemas_.emplace_back(t.ros2_type, schema);
  }
  auto c = writer_->add_channel(schema, ros_topic_name(t.dds_topic), "cdr",
                                {{"offered_qos_profiles", t.qos_yaml}, {"dds_topic", t.dds_topic}});
  if (!c.ok()) return c.error();
  counts_.push_back({t.dds_topic});
  return *c;
}

Status Recorder::on_sample(uint16_t channel, common::Time received, common::Time published,
                           std::span<const uint8_t> cdr) {
  if (channel == 0 || channel > counts_.size()) {
    return Error{"record: a sample for unknown channel " + std::to_string(channel)};
  }
  TopicCounts& c = counts_[channel - 1];
  // XCDR1 plain CDR: encapsulation 00 00 (big-endian) or 00 01 (little-endian), 2 option bytes.
  if (cdr.size() < 4 || cdr[0] != 0 || cdr[1] > 1) {
    ++c.rejected;
    return Error{"record: a sample on " + c.dds_topic + " is not plain CDR (" +
                 std::to_string(cdr.size()) + " bytes)"};
  }
  if (received.nanoseconds() < 0 || published.nanoseconds() < 0) {
    ++c.rejected;
    return Error{"record: a sample on " + c.dds_topic + " with a negative time"};
  }
  const uint64_t log = static_cast<uint64_t>(received.nanoseconds());
  const uint64_t pub = published.is_zero() ? log : static_cast<uint64_t>(published.nanoseconds());
  if (auto s = writer_->write({channel, static_cast<uint32_t>(c.messages), log, pub, cdr});
      !s.ok()) {
    return s;
  }
  ++c.messages;
  c.bytes += cdr.size();
  return common::ok_status();
}

Status Recorder::tick(common::Time now) {
  if (!have_flush_time_) {
    last_flush_ = now;
    have_flush_time_ = true;
    return common::ok_status();
  }
  if ((now - last_flush_).seconds() < config_.flush_every_s) return common::ok_status();
  last_flush_ = now;
  return writer_->flush();
}

Status Recorder::close() { return writer_->close(); }

uint64_t Recorder::messages() const {
  uint64_t n = 0;
  for (const auto& c : counts_) n += c.messages;
  return n;
}

uint64_t Recorder::payload_bytes() const {
  uint64_t n = 0;
  for (const auto& c : counts_) n += c.bytes;
  return n;
}

std::string ros_topic_name(std::string_view dds_topic) {
  if (dds_topic.substr(0, 3) == "rt/") return std::string(dds_topic.substr(2));
  return std::string(dds_topic);
}

std::string dds_topic_name(std::string_view ros_topic) {
  if (ros_topic.substr(0, 3) == "rt/") return std::string(ros_topic);
  if (!ros_topic.empty() && ros_topic[0] == '/') return "rt" + std::string(ros_topic);
  return std::string(ros_topic);
}

std::string offered_qos_yaml(bool reliable, bool transient_local, uint32_t depth) {
  // The form rosbag2 writes (Humble onwards): a sequence with one entry per offering writer;
  // "infinite" durations are its 2147483647 s / 4294967295 ns.
  std::ostringstream os;
  os << "- history: keep_last\n"
     << "  depth: " << depth << "\n"
     << "  reliability: " << (reliable ? "reliable" : "best_effort") << "\n"
     << "  durability: " << (transient_local ? "transient_local" : "volatile") << "\n"
     << "  deadline:\n    sec: 2147483647\n    nsec: 4294967295\n"
     << "  lifespan:\n    sec: 2147483647\n    nsec: 4294967295\n"
     << "  liveliness: automatic\n"
     << "  liveliness_lease_duration:\n    sec: 2147483647\n    nsec: 4294967295\n"
     << "  avoid_ros_namespace_conventions: false";
  return os.str();
}

std::string format_info(const McapInfo& info) {
  const auto& st = info.statistics;
  const double duration_s =
      st.message_count > 0
          ? static_cast<double>(st.message_end_time_ns - st.message_start_time_ns) * 1e-9
          : 0.0;
  std::ostringstream os;
  os << std::fixed << std::setprecision(1);
  os << "profile '" << info.profile << "', written by '" << info.library << "'\n"
     << "size " << std::setprecision(3) << static_cast<double>(info.file_bytes) / 1e6 << " MB, "
     << st.message_count << " messages over " << std::setprecision(2) << duration_s << " s";
  if (info.from_summary) os << ", " << st.chunk_count << " chunks";
  os << "\n";
  if (st.message_count > 0) {
    os << "from " << std::setprecision(3) << static_cast<double>(st.message_start_time_ns) * 1e-9
       << " to " << static_cast<double>(st.message_end_time_ns) * 1e-9 << " s (log time)\n";
  }
  if (!info.from_summary) os << "note: " << info.note << "\n";
  size_t width = 5;
  for (const auto& [id, c] : info.channels) width = std::max(width, c.topic.size());
  os << std::left << std::setw(static_cast<int>(width) + 2) << "topic" << std::setw(34) << "type"
     << std::right << std::setw(9) << "messages" << std::setw(10) << "rate Hz"
     << "\n";
  for (const auto& [id, c] : info.channels) {
    const auto n = st.channel_message_counts.count(id) ? st.channel_message_counts.at(id) : 0;
    const auto s = info.schemas.find(c.schema_id);
    os << std::left << std::setw(static_cast<int>(width) + 2) << c.topic << std::setw(34)
       << (s == info.schemas.end() ? std::string("(no schema)") : s->second.name) << std::right
       << std::setw(9) << n << std::setw(10) << std::setprecision(2)
       << (duration_s > 0.0 ? static_cast<double>(n) / duration_s : 0.0) << "\n";
  }
  return os.str();
}

}  // namespace sage::record
