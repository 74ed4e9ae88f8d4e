#include "components/record_node/record_node.h"

#include <algorithm>
#include <sstream>

#include <dds/ddsi/ddsi_serdata.h>

namespace sage::record {

using common::Error;

common::Result<std::vector<const transport::TopicInfo*>> select_topics(const std::string& spec) {
  std::vector<const transport::TopicInfo*> out;
  if (spec.empty()) {
    for (const auto& t : transport::all_topics()) out.push_back(&t);
    return out;
  }
  std::stringstream ss(spec);
  for (std::string name; std::getline(ss, name, ',');) {
    if (name.empty()) continue;
    const auto* t = transport::find_topic(dds_topic_name(name));
    if (t == nullptr) {
      return Error{"unknown topic '" + name + "' (sage-topic list shows the topic table)"};
    }
    if (std::find(out.begin(), out.end(), t) == out.end()) out.push_back(t);
  }
  if (out.empty()) return Error{"--topics names no topic"};
  return out;
}

namespace {

constexpr int32_t kReaderDepth = 256;

std::string qos_yaml(transport::QosProfile profile) {
  const transport::Qos q = transport::make_qos(profile);
  dds_reliability_kind_t rel = DDS_RELIABILITY_RELIABLE;
  dds_duration_t blocking = 0;
  dds_durability_kind_t dur = DDS_DURABILITY_VOLATILE;
  dds_history_kind_t hist = DDS_HISTORY_KEEP_LAST;
  int32_t depth = 1;
  dds_qget_reliability(q.get(), &rel, &blocking);
  dds_qget_durability(q.get(), &dur);
  dds_qget_history(q.get(), &hist, &depth);
  return offered_qos_yaml(rel == DDS_RELIABILITY_RELIABLE, dur == DDS_DURABILITY_TRANSIENT_LOCAL,
                          static_cast<uint32_t>(std::max(depth, 1)));
}

}  // namespace

RecordNode::RecordNode(const transport::Participant& p, Recorder& recorder,
                       const std::vector<const transport::TopicInfo*>& topics,
                       const common::Clock& clock, std::shared_ptr<spdlog::logger> log)
    : recorder_(recorder), clock_(clock), log_(std::move(log)) {
  waitset_ = transport::Entity(transport::check(dds_create_waitset(p.get()), "dds_create_waitset"));
  topics_.reserve(topics.size());
  for (const auto* info : topics) {
    const msgs::TypeInfo* type = msgs::find_type(info->type_name);
    if (type == nullptr)
      throw std::runtime_error("no reflection for " + std::string(info->type_name));
    Topic t;
    t.info = info;
    t.type = type;
    // A deep reader history: a busy recorder must not lose what DDS already delivered.
    t.reader = std::make_unique<transport::RawReader>(p, type->descriptor, info->name, info->qos,
                                                      kReaderDepth);
    const dds_entity_t cond = transport::check(
        dds_create_readcondition(t.reader->get(), DDS_ANY_STATE), "dds_create_readcondition");
    transport::check(
        dds_waitset_attach(waitset_.get(), cond, static_cast<dds_attach_t>(topics_.size())),
        "dds_waitset_attach");
    topics_.push_back(std::move(t));
  }
}

void take_serialized(dds_entity_t reader,
                     const std::function<void(std::span<const uint8_t>, int64_t)>& f) {
  constexpr uint32_t kBatch = 32;
  struct ddsi_serdata* samples[kBatch];
  dds_sample_info_t infos[kBatch];
  std::vector<uint8_t> bytes;
  while (true) {
    const dds_return_t n = dds_takecdr(reader, samples, kBatch, infos, DDS_ANY_STATE);
    if (n <= 0) break;
    for (dds_return_t k = 0; k < n; ++k) {
      if (infos[k].valid_data) {
        const uint32_t size = ddsi_serdata_size(samples[k]);
        bytes.resize(size);
        ddsi_serdata_to_ser(samples[k], 0, size, bytes.data());
        f(bytes, infos[k].source_timestamp);
      }
      ddsi_serdata_unref(samples[k]);
    }
    if (n < static_cast<dds_return_t>(kBatch)) break;
  }
}

void RecordNode::on_data(Topic& t) {
  take_serialized(t.reader->get(), [&](std::span<const uint8_t> cdr, int64_t source_ns) {
    pending_.push_back({&t, common::Time::from_nanoseconds(source_ns),
                        std::vector<uint8_t>(cdr.begin(), cdr.end())});
  });
}

size_t RecordNode::spin_once(std::chrono::milliseconds timeout) {
  dds_attach_t triggered[64];
  const dds_return_t n =
      dds_waitset_wait(waitset_.get(), triggered, 64, DDS_MSECS(timeout.count()));
  transport::check(n, "dds_waitset_wait");
  // Every topic, not only the triggered ones (more than 64 may be ready): a take on an
  // empty reader costs little.
  pending_.clear();
  for (auto& t : topics_) on_data(t);
  std::stable_sort(pending_.begin(), pending_.end(),
                   [](const Pending& a, const Pending& b) { return a.published < b.published; });
  const common::Time received = clock_.now();
  size_t recorded = 0;
  for (auto& p : pending_) {
    Topic& t = *p.topic;
    if (t.channel == 0 && !write_failed_) {
      auto ch = recorder_.add_topic({std::string(t.info->name), std::string(t.type->ros2_name),
                                     std::string(t.type->ros2msg), qos_yaml(t.info->qos)});
      if (ch.ok()) {
        t.channel = *ch;
      } else {
        log_->error("{}", ch.error().message);
        write_failed_ = true;
      }
    }
    if (t.channel == 0) continue;
    if (auto s = recorder_.on_sample(t.channel, received, p.published, p.cdr); s.ok()) {
      ++recorded;
    } else if (!t.warned) {
      log_->warn("{} (further problems on this topic are counted, not logged)", s.error().message);
      t.warned = true;
    }
  }
  if (auto s = recorder_.tick(clock_.now()); !s.ok() && !write_failed_) {
    log_->error("{}", s.error().message);
    write_failed_ = true;
  }
  return recorded;
}

}  // namespace sage::record
