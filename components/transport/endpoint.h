// Typed writers and readers. Take uses loans, so sample memory is always
// returned to Cyclone (LeakSanitizer-clean); writes that time out on a sensor
// stream are counted as dropped frames, not errors.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <string>
#include <thread>
#include <vector>

#include "sage_msgs/traits.h"

#include "components/transport/dds.h"
#include "components/transport/participant.h"
#include "components/transport/topics.h"

namespace sage::transport {

// Creates (or finds) the DDS topic for a descriptor. Owned by the participant.
dds_entity_t make_topic(const Participant& p, const dds_topic_descriptor_t* desc,
                        std::string_view name, QosProfile qos);

enum class WriteResult { kOk, kDropped };

// Untyped writer: the typed Writer<T> below is a thin wrapper.
class RawWriter {
 public:
  RawWriter(const Participant& p, const dds_topic_descriptor_t* desc, std::string_view name,
            QosProfile qos);
  // kDropped when the write timed out (reader too slow / gone); throws DdsError
  // for any other failure.
  WriteResult write(const void* sample);
  // Number of matched readers right now.
  uint32_t matched_readers() const;
  // Waits until at least n readers are matched; false on timeout.
  bool wait_for_readers(uint32_t n, std::chrono::milliseconds timeout) const;
  uint64_t written() const { return written_.load(); }
  uint64_t dropped() const { return dropped_.load(); }
  const std::string& topic_name() const { return name_; }
  dds_entity_t get() const { return writer_.get(); }

 private:
  std::string name_;
  Entity writer_;
  std::atomic<uint64_t> written_{0};
  std::atomic<uint64_t> dropped_{0};
};

// Untyped reader with its own read condition and waitset.
class RawReader {
 public:
  RawReader(const Participant& p, const dds_topic_descriptor_t* desc, std::string_view name,
            QosProfile qos);
  // The profile's QoS with a reader history of at least `min_depth` samples (keep-last): for
  // readers that must not lose a sample while they are busy (the recorder).
  RawReader(const Participant& p, const dds_topic_descriptor_t* desc, std::string_view name,
            QosProfile qos, int32_t min_depth);
  // Takes up to max_samples; calls f(const void* sample, const dds_sample_info_t&)
  // for each sample with valid data (dispose/unregister notifications are skipped).
  // Returns the number of valid samples handled.
  template <class F>
  size_t take(F&& f, size_t max_samples = 16);
  // Blocks until data is available or timeout; true if data is available.
  bool wait(std::chrono::nanoseconds timeout) const;
  uint32_t matched_writers() const;
  bool wait_for_writers(uint32_t n, std::chrono::milliseconds timeout) const;
  const std::string& topic_name() const { return name_; }
  dds_entity_t get() const { return reader_.get(); }

 private:
  std::string name_;
  Entity reader_;
  Entity waitset_;
};

template <class T>
class Writer {
 public:
  Writer(const Participant& p, const TopicDef<T>& def)
      : raw_(p, msgs::MsgTraits<T>::descriptor(), def.name, def.qos) {}
  WriteResult write(const T& sample) { return raw_.write(&sample); }
  RawWriter& raw() { return raw_; }
  const RawWriter& raw() const { return raw_; }
  bool wait_for_readers(uint32_t n, std::chrono::milliseconds timeout) const {
    return raw_.wait_for_readers(n, timeout);
  }

 private:
  RawWriter raw_;
};

template <class T>
class Reader {
 public:
  Reader(const Participant& p, const TopicDef<T>& def)
      : raw_(p, msgs::MsgTraits<T>::descriptor(), def.name, def.qos) {}
  // f(const T&, const dds_sample_info_t&) per valid sample.
  template <class F>
  size_t take(F&& f, size_t max_samples = 16) {
    return raw_.take(
        [&](const void* s, const dds_sample_info_t& info) { f(*static_cast<const T*>(s), info); },
        max_samples);
  }
  bool wait(std::chrono::nanoseconds timeout) const { return raw_.wait(timeout); }
  RawReader& raw() { return raw_; }
  const RawReader& raw_const() const { return raw_; }
  bool wait_for_writers(uint32_t n, std::chrono::milliseconds timeout) const {
    return raw_.wait_for_writers(n, timeout);
  }

 private:
  RawReader raw_;
};

// ---- implementation ----

template <class F>
size_t RawReader::take(F&& f, size_t max_samples) {
  constexpr size_t kBatch = 16;
  size_t handled = 0;
  while (handled < max_samples) {
    void* buf[kBatch] = {nullptr};
    dds_sample_info_t info[kBatch];
    const size_t want = std::min(kBatch, max_samples - handled);
    dds_return_t n = dds_take(reader_.get(), buf, info, want, static_cast<uint32_t>(want));
    check(n, "dds_take(" + name_ + ")");
    if (n == 0) break;
    // Return the loan even if the callback throws.
    struct LoanGuard {
      dds_entity_t r;
      void** b;
      dds_return_t n;
      ~LoanGuard() { dds_return_loan(r, b, n); }
    } guard{reader_.get(), buf, n};
    for (dds_return_t i = 0; i < n; ++i) {
      if (!info[i].valid_data) continue;
      f(static_cast<const void*>(buf[i]), info[i]);
      ++handled;
    }
    if (static_cast<size_t>(n) < want) break;
  }
  return handled;
}

}  // namespace sage::transport
