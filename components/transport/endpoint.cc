#include "components/transport/endpoint.h"

#include <algorithm>

namespace sage::transport {

dds_entity_t make_topic(const Participant& p, const dds_topic_descriptor_t* desc,
                        std::string_view name, QosProfile qos) {
  Qos q = make_qos(qos);
  const std::string n(name);
  // dds_create_topic returns the existing topic when called again with the same
  // name and type; the participant owns (and deletes) it.
  return check(dds_create_topic(p.get(), desc, n.c_str(), q.get(), nullptr),
               "dds_create_topic(" + n + ")");
}

RawWriter::RawWriter(const Participant& p, const dds_topic_descriptor_t* desc,
                     std::string_view name, QosProfile qos)
    : name_(name) {
  dds_entity_t topic = make_topic(p, desc, name, qos);
  Qos q = make_qos(qos);
  writer_ = Entity(check(dds_create_writer(p.get(), topic, q.get(), nullptr),
                         "dds_create_writer(" + name_ + ")"));
}

WriteResult RawWriter::write(const void* sample) {
  dds_return_t rc = dds_write(writer_.get(), sample);
  if (rc == DDS_RETCODE_TIMEOUT) {
    dropped_.fetch_add(1);
    return WriteResult::kDropped;
  }
  check(rc, "dds_write(" + name_ + ")");
  written_.fetch_add(1);
  return WriteResult::kOk;
}

uint32_t RawWriter::matched_readers() const {
  dds_publication_matched_status_t st;
  check(dds_get_publication_matched_status(writer_.get(), &st), "publication_matched");
  return st.current_count;
}

bool RawWriter::wait_for_readers(uint32_t n, std::chrono::milliseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (matched_readers() < n) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

RawReader::RawReader(const Participant& p, const dds_topic_descriptor_t* desc,
                     std::string_view name, QosProfile qos)
    : RawReader(p, desc, name, qos, 0) {}

RawReader::RawReader(const Participant& p, const dds_topic_descriptor_t* desc,
                     std::string_view name, QosProfile qos, int32_t min_depth)
    : name_(name) {
  dds_entity_t topic = make_topic(p, desc, name, qos);
  Qos q = make_qos(qos);
  dds_history_kind_t kind = DDS_HISTORY_KEEP_LAST;
  int32_t depth = 1;
  if (dds_qget_history(q.get(), &kind, &depth) && kind == DDS_HISTORY_KEEP_LAST &&
      depth < min_depth) {
    dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, min_depth);
  }
  reader_ = Entity(check(dds_create_reader(p.get(), topic, q.get(), nullptr),
                         "dds_create_reader(" + name_ + ")"));
  waitset_ = Entity(check(dds_create_waitset(p.get()), "dds_create_waitset"));
  dds_entity_t cond =
      check(dds_create_readcondition(reader_.get(), DDS_ANY_STATE), "dds_create_readcondition");
  check(dds_waitset_attach(waitset_.get(), cond, 0), "dds_waitset_attach");
}

bool RawReader::wait(std::chrono::nanoseconds timeout) const {
  dds_attach_t triggered;
  dds_return_t n = dds_waitset_wait(waitset_.get(), &triggered, 1, to_dds(timeout));
  check(n, "dds_waitset_wait(" + name_ + ")");
  return n > 0;
}

uint32_t RawReader::matched_writers() const {
  dds_subscription_matched_status_t st;
  check(dds_get_subscription_matched_status(reader_.get(), &st), "subscription_matched");
  return st.current_count;
}

bool RawReader::wait_for_writers(uint32_t n, std::chrono::milliseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (matched_writers() < n) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

}  // namespace sage::transport
