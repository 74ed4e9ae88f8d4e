#include "components/record/mcap.h"

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cstring>
#include <limits>
#include <tuple>

#include <zlib.h>
#include <zstd.h>

namespace sage::record {

using common::Error;
using common::Result;
using common::Status;

namespace {

constexpr std::string_view kMagic("\x89MCAP0\r\n", 8);
enum Op : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};
// A chunk larger than this uncompressed is refused (a corrupt length must not allocate GBs).
constexpr uint64_t kMaxChunkBytes = 1ull << 30;

// Little-endian serialisation of the spec's types.
struct Out {
  std::string b;
  void u8(uint8_t v) { b.push_back(static_cast<char>(v)); }
  void u16(uint16_t v) { raw(&v, 2); }
  void u32(uint32_t v) { raw(&v, 4); }
  void u64(uint64_t v) { raw(&v, 8); }
  void str(std::string_view s) {
    u32(static_cast<uint32_t>(s.size()));
    b.append(s);
  }
  void raw(const void* p, size_t n) { b.append(static_cast<const char*>(p), n); }
};
static_assert(std::endian::native == std::endian::little, "MCAP is little-endian");

std::string record(uint8_t op, std::string_view content) {
  Out o;
  o.u8(op);
  o.u64(content.size());
  o.b.append(content);
  return std::move(o.b);
}

std::string schema_content(const McapSchema& s) {
  Out o;
  o.u16(s.id);
  o.str(s.name);
  o.str(s.encoding);
  o.str(s.data);  // uint32 length-prefixed bytes
  return std::move(o.b);
}

std::string channel_content(const McapChannel& c) {
  Out o;
  o.u16(c.id);
  o.u16(c.schema_id);
  o.str(c.topic);
  o.str(c.message_encoding);
  Out m;
  for (const auto& [k, v] : c.metadata) {
    m.str(k);
    m.str(v);
  }
  o.str(m.b);
  return std::move(o.b);
}

// Reads the spec's types from a record's content; any overrun sets ok = false.
struct In {
  std::string_view b;
  size_t at = 0;
  bool ok = true;
  bool take(void* p, size_t n) {
    if (!ok || b.size() - at < n) return ok = false;
    std::memcpy(p, b.data() + at, n);
    at += n;
    return true;
  }
  uint8_t u8() {
    uint8_t v = 0;
    take(&v, 1);
    return v;
  }
  uint16_t u16() {
    uint16_t v = 0;
    take(&v, 2);
    return v;
  }
  uint32_t u32() {
    uint32_t v = 0;
    take(&v, 4);
    return v;
  }
  uint64_t u64() {
    uint64_t v = 0;
    take(&v, 8);
    return v;
  }
  std::string_view bytes(uint64_t n) {
    if (!ok || b.size() - at < n) {
      ok = false;
      return {};
    }
    auto v = b.substr(at, n);
    at += n;
    return v;
  }
  std::string str() { return std::string(bytes(u32())); }
};

Result<McapSchema> parse_schema(std::string_view content) {
  In in{content};
  McapSchema s;
  s.id = in.u16();
  s.name = in.str();
  s.encoding = in.str();
  s.data = in.str();
  if (!in.ok || s.id == 0) return Error{"a malformed Schema record"};
  return s;
}

Result<McapChannel> parse_channel(std::string_view content) {
  In in{content};
  McapChannel c;
  c.id = in.u16();
  c.schema_id = in.u16();
  c.topic = in.str();
  c.message_encoding = in.str();
  In m{in.bytes(in.u32())};
  while (in.ok && m.ok && m.at < m.b.size()) {
    std::string k = m.str();
    std::string v = m.str();
    c.metadata[std::move(k)] = std::move(v);
  }
  if (!in.ok || !m.ok) return Error{"a malformed Channel record"};
  return c;
}

}  // namespace

uint32_t crc32(std::string_view bytes, uint32_t crc) {
  return static_cast<uint32_t>(
      ::crc32_z(crc, reinterpret_cast<const Bytef*>(bytes.data()), bytes.size()));
}

const char* to_string(Compression c) { return c == Compression::kZstd ? "zstd" : ""; }

Result<Compression> parse_compression(std::string_view s) {
  if (s == "zstd") return Compression::kZstd;
  if (s == "none" || s.empty()) return Compression::kNone;
  return Error{"compression '" + std::string(s) + "' (zstd or none)"};
}

// ------------------------------------------------------------------------------------ writer

Result<std::unique_ptr<McapWriter>> McapWriter::open(const std::string& path,
                                                     const McapWriterOptions& options) {
  if (options.chunk_size_bytes == 0) return Error{"mcap: chunk_size_bytes must be > 0"};
  std::unique_ptr<McapWriter> w(new McapWriter());
  w->path_ = path;
  w->options_ = options;
  w->file_ = std::fopen(path.c_str(), "wb");
  if (w->file_ == nullptr) {
    return Error{"mcap: cannot create " + path + ": " + std::strerror(errno)};
  }
  Out h;
  h.str(options.profile);
  h.str(options.library);
  if (auto s = w->put(kMagic); !s.ok()) return s.error();
  if (auto s = w->put(record(kHeader, h.b)); !s.ok()) return s.error();
  return w;
}

McapWriter::~McapWriter() {
  if (file_ != nullptr) {
    if (!closed_) (void)close();
    if (file_ != nullptr) std::fclose(file_);
  }
}

Status McapWriter::put(std::string_view bytes) {
  if (file_ == nullptr) return Error{"mcap: " + path_ + " is closed"};
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) {
    return Error{"mcap: writing " + path_ + " failed: " + std::strerror(errno)};
  }
  data_crc_ = crc32(bytes, data_crc_);
  offset_ += bytes.size();
  return common::ok_status();
}

Result<uint16_t> McapWriter::add_schema(std::string name, std::string encoding, std::string data) {
  if (closed_) return Error{"mcap: the writer is closed"};
  if (schemas_.size() >= std::numeric_limits<uint16_t>::max())
    return Error{"mcap: too many schemas"};
  McapSchema s{static_cast<uint16_t>(schemas_.size() + 1), std::move(name), std::move(encoding),
               std::move(data)};
  if (auto st = put(record(kSchema, schema_content(s))); !st.ok()) return st.error();
  schemas_.push_back(std::move(s));
  return schemas_.back().id;
}

Result<uint16_t> McapWriter::add_channel(uint16_t schema_id, std::string topic,
                                         std::string message_encoding,
                                         std::map<std::string, std::string> metadata) {
  if (closed_) return Error{"mcap: the writer is closed"};
  if (schema_id > schemas_.size()) {
    return Error{"mcap: channel '" + topic + "' refers to unknown schema " +
                 std::to_string(schema_id)};
  }
  if (channels_.size() >= std::numeric_limits<uint16_t>::max()) {
    return Error{"mcap: too many channels"};
  }
  McapChannel c{static_cast<uint16_t>(channels_.size() + 1), schema_id, std::move(topic),
                std::move(message_encoding), std::move(metadata)};
  if (auto st = put(record(kChannel, channel_content(c))); !st.ok()) return st.error();
  channels_.push_back(std::move(c));
  return channels_.back().id;
}

Status McapWriter::write(const McapMessageView& m) {
  if (closed_) return Error{"mcap: the writer is closed"};
  if (m.channel_id == 0 || m.channel_id > channels_.size()) {
    return Error{"mcap: a message on unknown channel " + std::to_string(m.channel_id)};
  }
  const uint64_t at = chunk_records_.size();
  Out o;
  o.u8(kMessage);
  o.u64(2 + 4 + 8 + 8 + m.data.size());
  o.u16(m.channel_id);
  o.u32(m.sequence);
  o.u64(m.log_time_ns);
  o.u64(m.publish_time_ns);
  chunk_records_.append(o.b);
  chunk_records_.append(reinterpret_cast<const char*>(m.data.data()), m.data.size());
  chunk_index_[m.channel_id].emplace_back(m.log_time_ns, at);
  if (!chunk_has_messages_) {
    chunk_start_ns_ = chunk_end_ns_ = m.log_time_ns;
    chunk_has_messages_ = true;
  }
  chunk_start_ns_ = std::min(chunk_start_ns_, m.log_time_ns);
  chunk_end_ns_ = std::max(chunk_end_ns_, m.log_time_ns);
  if (stats_.message_count == 0) {
    stats_.message_start_time_ns = stats_.message_end_time_ns = m.log_time_ns;
  }
  stats_.message_start_time_ns = std::min(stats_.message_start_time_ns, m.log_time_ns);
  stats_.message_end_time_ns = std::max(stats_.message_end_time_ns, m.log_time_ns);
  ++stats_.message_count;
  ++stats_.channel_message_counts[m.channel_id];
  if (chunk_records_.size() >= options_.chunk_size_bytes) return write_chunk();
  return common::ok_status();
}

Status McapWriter::write_chunk() {
  if (chunk_records_.empty()) return common::ok_status();
  const std::string_view records = chunk_records_;
  std::string compressed;
  std::string_view payload = records;
  if (options_.compression == Compression::kZstd) {
    compressed.resize(ZSTD_compressBound(records.size()));
    const size_t n = ZSTD_compress(compressed.data(), compressed.size(), records.data(),
                                   records.size(), options_.zstd_level);
    if (ZSTD_isError(n)) return Error{std::string("mcap: zstd: ") + ZSTD_getErrorName(n)};
    compressed.resize(n);
    payload = compressed;
  }
  Out c;
  c.u64(chunk_start_ns_);
  c.u64(chunk_end_ns_);
  c.u64(records.size());
  c.u32(crc32(records));
  c.str(to_string(options_.compression));
  c.u64(payload.size());
  c.b.append(payload);
  const uint64_t chunk_start = offset_;
  if (auto s = put(record(kChunk, c.b)); !s.ok()) return s;
  const uint64_t chunk_length = offset_ - chunk_start;
  std::map<uint16_t, uint64_t> index_offsets;
  const uint64_t index_start = offset_;
  for (const auto& [channel, entries] : chunk_index_) {
    Out mi;
    mi.u16(channel);
    mi.u32(static_cast<uint32_t>(entries.size() * 16));
    for (const auto& [t, off] : entries) {
      mi.u64(t);
      mi.u64(off);
    }
    index_offsets[channel] = offset_;
    if (auto s = put(record(kMessageIndex, mi.b)); !s.ok()) return s;
  }
  Out ci;
  ci.u64(chunk_start_ns_);
  ci.u64(chunk_end_ns_);
  ci.u64(chunk_start);
  ci.u64(chunk_length);
  ci.u32(static_cast<uint32_t>(index_offsets.size() * 10));
  for (const auto& [channel, off] : index_offsets) {
    ci.u16(channel);
    ci.u64(off);
  }
  ci.u64(offset_ - index_start);
  ci.str(to_string(options_.compression));
  ci.u64(payload.size());
  ci.u64(records.size());
  chunk_indexes_.push_back(record(kChunkIndex, ci.b));
  ++stats_.chunk_count;
  uncompressed_total_ += records.size();
  chunk_records_.clear();
  chunk_index_.clear();
  chunk_has_messages_ = false;
  chunk_start_ns_ = chunk_end_ns_ = 0;
  if (std::fflush(file_) != 0) {
    return Error{"mcap: flushing " + path_ + " failed: " + std::strerror(errno)};
  }
  return common::ok_status();
}

Status McapWriter::flush() {
  if (closed_) return Error{"mcap: the writer is closed"};
  return write_chunk();
}

Status McapWriter::close() {
  if (closed_) return common::ok_status();
  closed_ = true;
  if (auto s = write_chunk(); !s.ok()) return s;
  Out de;
  de.u32(data_crc_);
  if (auto s = put(record(kDataEnd, de.b)); !s.ok()) return s;
  // Summary: groups of schemas, channels, statistics, chunk indexes.
  const uint64_t summary_start = offset_;
  data_crc_ = 0;  // from here on: the summary CRC
  std::vector<std::tuple<uint8_t, uint64_t, uint64_t>> groups;
  auto group = [&](uint8_t op, const std::vector<std::string>& records) -> Status {
    if (records.empty()) return common::ok_status();
    const uint64_t start = offset_;
    for (const auto& r : records) {
      if (auto s = put(r); !s.ok()) return s;
    }
    groups.emplace_back(op, start, offset_ - start);
    return common::ok_status();
  };
  std::vector<std::string> rs;
  for (const auto& s : schemas_) rs.push_back(record(kSchema, schema_content(s)));
  if (auto s = group(kSchema, rs); !s.ok()) return s;
  rs.clear();
  for (const auto& c : channels_) rs.push_back(record(kChannel, channel_content(c)));
  if (auto s = group(kChannel, rs); !s.ok()) return s;
  Out st;
  st.u64(stats_.message_count);
  st.u16(static_cast<uint16_t>(schemas_.size()));
  st.u32(static_cast<uint32_t>(channels_.size()));
  st.u32(0);  // attachments
  st.u32(0);  // metadata
  st.u32(stats_.chunk_count);
  st.u64(stats_.message_start_time_ns);
  st.u64(stats_.message_end_time_ns);
  st.u32(static_cast<uint32_t>(stats_.channel_message_counts.size() * 10));
  for (const auto& [channel, n] : stats_.channel_message_counts) {
    st.u16(channel);
    st.u64(n);
  }
  if (auto s = group(kStatistics, {record(kStatistics, st.b)}); !s.ok()) return s;
  if (auto s = group(kChunkIndex, chunk_indexes_); !s.ok()) return s;
  const uint64_t summary_offset_start = offset_;
  for (const auto& [op, start, length] : groups) {
    Out so;
    so.u8(op);
    so.u64(start);
    so.u64(length);
    if (auto s = put(record(kSummaryOffset, so.b)); !s.ok()) return s;
  }
  Out f;
  f.u8(kFooter);
  f.u64(20);
  f.u64(summary_start);
  f.u64(summary_offset_start);
  if (auto s = put(f.b); !s.ok()) return s;
  Out crc;
  crc.u32(data_crc_);  // over the summary, the summary offsets and the footer so far
  if (auto s = put(crc.b); !s.ok()) return s;
  if (auto s = put(kMagic); !s.ok()) return s;
  const bool ok = std::fclose(file_) == 0;
  file_ = nullptr;
  if (!ok) return Error{"mcap: closing " + path_ + " failed: " + std::strerror(errno)};
  return common::ok_status();
}

// ------------------------------------------------------------------------------------ reader

Result<std::unique_ptr<McapReader>> McapReader::open(const std::string& path) {
  std::unique_ptr<McapReader> r(new McapReader());
  r->path_ = path;
  r->file_ = std::fopen(path.c_str(), "rb");
  if (r->file_ == nullptr) return Error{"mcap: cannot open " + path + ": " + std::strerror(errno)};
  std::fseek(r->file_, 0, SEEK_END);
  r->size_ = static_cast<uint64_t>(std::ftell(r->file_));
  std::fseek(r->file_, 0, SEEK_SET);
  char head[8 + 9];
  if (r->size_ < sizeof head || std::fread(head, 1, sizeof head, r->file_) != sizeof head ||
      std::string_view(head, 8) != kMagic) {
    return Error{"mcap: " + path + " is not an MCAP file (no MCAP magic)"};
  }
  uint64_t len = 0;
  std::memcpy(&len, head + 9, 8);
  if (static_cast<uint8_t>(head[8]) != kHeader || len > r->size_ - sizeof head) {
    return Error{"mcap: " + path + " has no Header record"};
  }
  std::string content(len, '\0');
  if (std::fread(content.data(), 1, len, r->file_) != len) {
    return Error{"mcap: " + path + ": the Header is cut"};
  }
  In in{content};
  r->profile_ = in.str();
  r->library_ = in.str();
  if (!in.ok) return Error{"mcap: " + path + ": a malformed Header"};
  return r;
}

McapReader::~McapReader() {
  if (file_ != nullptr) std::fclose(file_);
}

Status McapReader::read_messages(const std::function<bool(const McapMessageView&)>& f) {
  truncated_ = false;
  note_.clear();
  std::fseek(file_, 8, SEEK_SET);
  uint64_t at = 8;
  std::string content, records;
  bool keep_going = true;
  // One record of a chunk or of the data section; false + error on corruption.
  auto handle = [&](uint8_t op, std::string_view c, uint64_t where) -> Status {
    const std::string pos = " at byte " + std::to_string(where);
    switch (op) {
      case kSchema: {
        auto s = parse_schema(c);
        if (!s.ok()) return Error{"mcap: " + s.error().message + pos};
        schemas_[s->id] = std::move(*s);
        break;
      }
      case kChannel: {
        auto ch = parse_channel(c);
        if (!ch.ok()) return Error{"mcap: " + ch.error().message + pos};
        channels_[ch->id] = std::move(*ch);
        break;
      }
      case kMessage: {
        In in{c};
        McapMessageView m;
        m.channel_id = in.u16();
        m.sequence = in.u32();
        m.log_time_ns = in.u64();
        m.publish_time_ns = in.u64();
        if (!in.ok) return Error{"mcap: a malformed Message record" + pos};
        if (!channels_.count(m.channel_id)) {
          return Error{"mcap: a message on unknown channel " + std::to_string(m.channel_id) + pos};
        }
        m.data = {reinterpret_cast<const uint8_t*>(c.data()) + in.at, c.size() - in.at};
        keep_going = f(m);
        break;
      }
      default:
        break;  // indexes, attachments, metadata, private records: not needed to read messages
    }
    return common::ok_status();
  };
  while (keep_going) {
    unsigned char prefix[9];
    const size_t got = std::fread(prefix, 1, 9, file_);
    if (got < 9) {
      truncated_ = true;
      note_ = "the file ends at byte " + std::to_string(at + got) + " before its footer";
      return common::ok_status();
    }
    const uint8_t op = prefix[0];
    uint64_t len = 0;
    std::memcpy(&len, prefix + 1, 8);
    if (len > size_ - at - 9) {
      truncated_ = true;
      note_ = "a record at byte " + std::to_string(at) + " is cut (the file ends inside it)";
      return common::ok_status();
    }
    if (op == kFooter || op == kDataEnd) return common::ok_status();
    content.resize(len);
    if (std::fread(content.data(), 1, len, file_) != len) {
      return Error{"mcap: reading " + path_ + " failed"};
    }
    if (op == kChunk) {
      In in{content};
      in.u64();
      in.u64();
      const uint64_t usize = in.u64();
      const uint32_t ucrc = in.u32();
      const std::string compression = in.str();
      const std::string_view payload = in.bytes(in.u64());
      const std::string pos = " at byte " + std::to_string(at);
      if (!in.ok) return Error{"mcap: a malformed Chunk" + pos};
      if (usize > kMaxChunkBytes)
        return Error{"mcap: a chunk of " + std::to_string(usize) + " bytes uncompressed" + pos +
                     " (corrupt?)"};
      std::string_view inner;
      if (compression.empty()) {
        inner = payload;
      } else if (compression == "zstd") {
        records.resize(usize);
        const size_t n = ZSTD_decompress(records.data(), usize, payload.data(), payload.size());
        if (ZSTD_isError(n) || n != usize) return Error{"mcap: a chunk does not decompress" + pos};
        inner = records;
      } else {
        return Error{"mcap: a chunk compressed with '" + compression + "'" + pos +
                     " (this reader knows zstd and none)"};
      }
      if (inner.size() != usize) return Error{"mcap: a chunk's size does not match" + pos};
      if (ucrc != 0 && crc32(inner) != ucrc) return Error{"mcap: a chunk's CRC fails" + pos};
      In rs{inner};
      while (keep_going && rs.at < inner.size()) {
        const uint8_t iop = rs.u8();
        const uint64_t ilen = rs.u64();
        const std::string_view ic = rs.bytes(ilen);
        if (!rs.ok) return Error{"mcap: a malformed record inside the chunk" + pos};
        if (auto s = handle(iop, ic, at); !s.ok()) return s;
      }
    } else if (auto s = handle(op, content, at); !s.ok()) {
      return s;
    }
    at += 9 + len;
  }
  return common::ok_status();
}

Result<McapInfo> McapReader::read_summary() {
  constexpr uint64_t kFooterRecord = 9 + 20;
  if (size_ < 8 + 9 + kFooterRecord + 8) return Error{"too short for a footer"};
  std::string tail(kFooterRecord + 8, '\0');
  std::fseek(file_, static_cast<long>(size_ - tail.size()), SEEK_SET);
  if (std::fread(tail.data(), 1, tail.size(), file_) != tail.size()) return Error{"unreadable"};
  if (std::string_view(tail).substr(kFooterRecord) != kMagic) {
    return Error{"no trailing magic (a cut recording?)"};
  }
  In in{tail};
  if (in.u8() != kFooter || in.u64() != 20) return Error{"no footer"};
  const uint64_t summary_start = in.u64();
  in.u64();
  const uint32_t summary_crc = in.u32();
  const uint64_t footer_at = size_ - tail.size();
  if (summary_start == 0) return Error{"no summary section"};
  if (summary_start >= footer_at) return Error{"a summary offset past the footer"};
  std::string summary(footer_at - summary_start, '\0');
  std::fseek(file_, static_cast<long>(summary_start), SEEK_SET);
  if (std::fread(summary.data(), 1, summary.size(), file_) != summary.size()) {
    return Error{"unreadable summary"};
  }
  if (summary_crc != 0 &&
      crc32(std::string_view(tail).substr(0, 1 + 8 + 8 + 8), crc32(summary)) != summary_crc) {
    return Error{"the summary CRC fails"};
  }
  McapInfo info;
  info.from_summary = true;
  In rs{summary};
  while (rs.ok && rs.at < summary.size()) {
    const uint8_t op = rs.u8();
    const std::string_view c = rs.bytes(rs.u64());
    if (!rs.ok) break;
    if (op == kSchema) {
      auto s = parse_schema(c);
      if (!s.ok()) return s.error();
      info.schemas[s->id] = std::move(*s);
    } else if (op == kChannel) {
      auto ch = parse_channel(c);
      if (!ch.ok()) return ch.error();
      info.channels[ch->id] = std::move(*ch);
    } else if (op == kStatistics) {
      In st{c};
      info.statistics.message_count = st.u64();
      st.u16();
      st.u32();
      st.u32();
      st.u32();
      info.statistics.chunk_count = st.u32();
      info.statistics.message_start_time_ns = st.u64();
      info.statistics.message_end_time_ns = st.u64();
      In m{st.bytes(st.u32())};
      while (st.ok && m.ok && m.at < m.b.size()) {
        const uint16_t ch = m.u16();
        info.statistics.channel_message_counts[ch] = m.u64();
      }
      if (!st.ok || !m.ok) return Error{"a malformed Statistics record"};
    }
  }
  if (!rs.ok) return Error{"a malformed summary section"};
  return info;
}

Result<McapInfo> McapReader::info() {
  auto s = read_summary();
  if (s.ok()) {
    s->profile = profile_;
    s->library = library_;
    s->file_bytes = size_;
    schemas_ = s->schemas;
    channels_ = s->channels;
    return s;
  }
  McapInfo info;
  info.profile = profile_;
  info.library = library_;
  info.file_bytes = size_;
  auto& st = info.statistics;
  auto scan = read_messages([&](const McapMessageView& m) {
    if (st.message_count == 0) st.message_start_time_ns = st.message_end_time_ns = m.log_time_ns;
    st.message_start_time_ns = std::min(st.message_start_time_ns, m.log_time_ns);
    st.message_end_time_ns = std::max(st.message_end_time_ns, m.log_time_ns);
    ++st.message_count;
    ++st.channel_message_counts[m.channel_id];
    return true;
  });
  info.schemas = schemas_;
  info.channels = channels_;
  info.truncated = truncated_;
  info.note = "no usable summary (" + s.error().message + "): scanned" +
              (truncated_ ? "; " + note_ : std::string());
  if (!scan.ok()) info.note += "; the scan stopped: " + scan.error().message;
  return info;
}

}  // namespace sage::record
