// MCAP files (https://mcap.dev/spec, major version 0): a writer and a reader. Core, no DDS.
//
//   auto w = McapWriter::open("flight.mcap", {});                 // magic + Header
//   uint16_t s = *w->add_schema("sensor_msgs/msg/Image", "ros2msg", definition);
//   uint16_t c = *w->add_channel(s, "rt/sage/camera/depth", "cdr", {{"offered_qos_profiles",
//   ...}}); w->write({c, seq, log_time_ns, publish_time_ns, cdr_bytes});   // into the open chunk
//   w->close();                                                   // summary, index, footer
//
//   auto r = McapReader::open("flight.mcap");
//   r->read_messages([](const McapMessageView& m) { ... });        // every message, in order
//   McapInfo i = r->info();                                        // summary (or a scan)
//
// Layout written: magic, Header, then in the data section the Schema and Channel records as
// they are added (uncompressed, outside chunks, so every chunk after them can be decoded
// alone) and Chunks (zstd, or none) each followed by one Message Index per channel in it;
// at close a Data End (CRC-32 of the data section), the summary section (every Schema,
// every Channel, one Statistics, one Chunk Index per chunk), one Summary Offset per group,
// the Footer (summary CRC) and the magic. A chunk goes to disk (and is flushed) when its
// uncompressed records reach chunk_size_bytes or on flush(): a file cut by a crash keeps
// every chunk written before the cut, and the reader reads those (McapInfo::truncated).
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "components/common/result.h"

namespace sage::record {

enum class Compression { kNone, kZstd };
const char* to_string(Compression c);  // "" | "zstd" (the spec's names)
common::Result<Compression> parse_compression(std::string_view s);  // "none" | "zstd"

struct McapWriterOptions {
  std::string profile = "ros2";
  std::string library = "sage-record";
  Compression compression = Compression::kZstd;
  int zstd_level = 1;                  // 1: fast (the recorder must keep up with depth)
  size_t chunk_size_bytes = 4u << 20;  // uncompressed records per chunk
};

struct McapSchema {
  uint16_t id = 0;
  std::string name, encoding, data;
};

struct McapChannel {
  uint16_t id = 0;
  uint16_t schema_id = 0;
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
};

struct McapMessageView {
  uint16_t channel_id = 0;
  uint32_t sequence = 0;
  uint64_t log_time_ns = 0;
  uint64_t publish_time_ns = 0;
  std::span<const uint8_t> data;  // valid during the call / until the next write
};

struct McapStatistics {
  uint64_t message_count = 0;
  uint32_t chunk_count = 0;
  uint64_t message_start_time_ns = 0, message_end_time_ns = 0;
  std::map<uint16_t, uint64_t> channel_message_counts;
};

class McapWriter {
 public:
  static common::Result<std::unique_ptr<McapWriter>> open(const std::string& path,
                                                          const McapWriterOptions& options);
  ~McapWriter();  // closes if still open (errors are lost: call close())
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // Ids from 1. Errors: more than 65535, a write failure.
  common::Result<uint16_t> add_schema(std::string name, std::string encoding, std::string data);
  // schema_id 0 = no schema. Errors: an unknown schema id.
  common::Result<uint16_t> add_channel(uint16_t schema_id, std::string topic,
                                       std::string message_encoding,
                                       std::map<std::string, std::string> metadata);
  // Errors: an unknown channel, a closed writer, a write failure (the disk is full).
  common::Status write(const McapMessageView& m);
  // The open chunk to disk now (nothing when it is empty), then fflush.
  common::Status flush();
  // The last chunk, Data End, summary, summary offsets, footer, magic; the file is complete.
  common::Status close();

  const McapStatistics& statistics() const { return stats_; }
  uint64_t bytes_written() const { return offset_; }
  uint64_t uncompressed_bytes() const { return uncompressed_total_; }

 private:
  McapWriter() = default;
  common::Status put(std::string_view bytes);  // to the file, counted, into the data CRC
  common::Status write_chunk();

  std::FILE* file_ = nullptr;
  std::string path_;
  McapWriterOptions options_;
  uint64_t offset_ = 0;
  uint32_t data_crc_ = 0;
  bool closed_ = false;
  std::vector<McapSchema> schemas_;
  std::vector<McapChannel> channels_;
  McapStatistics stats_;
  uint64_t uncompressed_total_ = 0;
  // The open chunk.
  std::string chunk_records_;
  uint64_t chunk_start_ns_ = 0, chunk_end_ns_ = 0;
  bool chunk_has_messages_ = false;
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_index_;  // log time, offset
  std::vector<std::string> chunk_indexes_;  // serialised Chunk Index records (summary)
};

struct McapInfo {
  std::string profile, library;
  std::map<uint16_t, McapSchema> schemas;
  std::map<uint16_t, McapChannel> channels;
  McapStatistics statistics;
  bool from_summary = false;  // true: read from the summary section; false: from a scan
  bool truncated = false;     // the file ends before its footer (a cut recording)
  std::string note;           // why the summary was not used / where the scan stopped
  uint64_t file_bytes = 0;
};

class McapReader {
 public:
  // Reads the leading magic and the Header. Errors: not an MCAP file, unreadable.
  static common::Result<std::unique_ptr<McapReader>> open(const std::string& path);
  ~McapReader();
  McapReader(const McapReader&) = delete;
  McapReader& operator=(const McapReader&) = delete;

  // Every message from the start, in file order (chunks decompressed, chunk CRCs checked).
  // A cut file: the messages of every complete record, then OK with info().truncated set.
  // Errors: a corrupt record (bad CRC, a length past the record, an unknown compression, a
  // message on an unknown channel); messages before it were delivered. f returns false to
  // stop early.
  common::Status read_messages(const std::function<bool(const McapMessageView&)>& f);
  // The summary section when the footer and its CRC are good, else a full scan.
  common::Result<McapInfo> info();
  // Schemas and channels met so far by read_messages (or the summary after info()).
  const std::map<uint16_t, McapChannel>& channels() const { return channels_; }
  const std::map<uint16_t, McapSchema>& schemas() const { return schemas_; }
  bool truncated() const { return truncated_; }

 private:
  McapReader() = default;
  common::Result<McapInfo> read_summary();

  std::FILE* file_ = nullptr;
  std::string path_;
  uint64_t size_ = 0;
  std::string profile_, library_;
  std::map<uint16_t, McapChannel> channels_;
  std::map<uint16_t, McapSchema> schemas_;
  bool truncated_ = false;
  std::string note_;
};

// CRC-32 (IEEE, zlib's) of bytes, continuing from crc.
uint32_t crc32(std::string_view bytes, uint32_t crc = 0);

}  // namespace sage::record
