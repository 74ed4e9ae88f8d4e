#include "components/record/mcap.h"

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

namespace sage::record {
namespace {

namespace fs = std::filesystem;

struct Sent {
  uint16_t channel;
  uint32_t sequence;
  uint64_t log, publish;
  std::vector<uint8_t> data;
};

fs::path temp(const std::string& name) {
  const auto dir = fs::temp_directory_path() / "sage-mcap-test";
  fs::create_directories(dir);
  return dir / name;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

void spit(const fs::path& p, std::string_view bytes) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

template <class T>
T at(const std::string& b, size_t off) {
  T v{};
  std::memcpy(&v, b.data() + off, sizeof v);
  return v;
}

// Three channels, messages of random sizes (0 to 3 kB, some compressible), several chunks.
std::vector<Sent> write_file(const fs::path& path, McapWriterOptions o, size_t n = 600,
                             bool close = true) {
  auto w = McapWriter::open(path.string(), o);
  EXPECT_TRUE(w.ok()) << w.error().message;
  const uint16_t s1 =
      (*w)->add_schema("sensor_msgs/msg/Image", "ros2msg", "uint32 height\n").value();
  const uint16_t s2 = (*w)->add_schema("nav_msgs/msg/Odometry", "ros2msg", "float64 x\n").value();
  std::vector<uint16_t> ch = {
      (*w)->add_channel(s1, "rt/sage/camera/depth", "cdr", {{"offered_qos_profiles", "- depth: 1"}})
          .value(),
      (*w)->add_channel(s2, "rt/sage/odometry", "cdr", {}).value(),
      (*w)->add_channel(0, "rt/raw", "cdr", {{"a", "1"}, {"b", ""}}).value()};
  std::mt19937 rng(7);
  std::vector<Sent> sent;
  for (size_t k = 0; k < n; ++k) {
    Sent m;
    m.channel = ch[rng() % 3];
    m.sequence = static_cast<uint32_t>(k);
    m.log = 1'000'000'000ull + k * 33'000'000ull + rng() % 1000;
    m.publish = m.log - 5'000;
    m.data.resize(rng() % 3000);
    for (size_t i = 0; i < m.data.size(); ++i) m.data[i] = (k % 2) ? rng() & 0xff : i / 64;
    EXPECT_TRUE((*w)->write({m.channel, m.sequence, m.log, m.publish, m.data}).ok());
    sent.push_back(std::move(m));
  }
  if (close) {
    EXPECT_TRUE((*w)->close().ok());
  } else {
    EXPECT_TRUE((*w)->flush().ok());
    // Copy the file as a crash would leave it (the writer is still open).
    fs::copy_file(path, path.string() + ".crash", fs::copy_options::overwrite_existing);
  }
  return sent;
}

std::vector<Sent> read_all(const fs::path& path) {
  auto r = McapReader::open(path.string());
  EXPECT_TRUE(r.ok()) << r.error().message;
  std::vector<Sent> got;
  auto s = (*r)->read_messages([&](const McapMessageView& m) {
    got.push_back({m.channel_id, m.sequence, m.log_time_ns, m.publish_time_ns,
                   std::vector<uint8_t>(m.data.begin(), m.data.end())});
    return true;
  });
  EXPECT_TRUE(s.ok()) << s.error().message;
  return got;
}

void expect_prefix(const std::vector<Sent>& got, const std::vector<Sent>& sent) {
  ASSERT_LE(got.size(), sent.size());
  for (size_t k = 0; k < got.size(); ++k) {
    EXPECT_EQ(got[k].channel, sent[k].channel) << k;
    EXPECT_EQ(got[k].sequence, sent[k].sequence) << k;
    EXPECT_EQ(got[k].log, sent[k].log) << k;
    EXPECT_EQ(got[k].publish, sent[k].publish) << k;
    EXPECT_EQ(got[k].data, sent[k].data) << k;
  }
}

TEST(Mcap, WrittenMessagesReadBackExactlyWithEitherCompression) {
  for (Compression c : {Compression::kZstd, Compression::kNone}) {
    McapWriterOptions o;
    o.compression = c;
    o.chunk_size_bytes = 64 * 1024;
    const auto path = temp(std::string("roundtrip_") + (c == Compression::kZstd ? "zstd" : "none"));
    const auto sent = write_file(path, o);
    const auto got = read_all(path);
    ASSERT_EQ(got.size(), sent.size());
    expect_prefix(got, sent);
    auto r = McapReader::open(path.string());
    ASSERT_TRUE(r.ok());
    auto info = (*r)->info();
    ASSERT_TRUE(info.ok());
    EXPECT_TRUE(info->from_summary) << info->note;
    EXPECT_FALSE(info->truncated);
    EXPECT_EQ(info->profile, "ros2");
    EXPECT_EQ(info->library, "sage-record");
    EXPECT_EQ(info->statistics.message_count, sent.size());
    EXPECT_GT(info->statistics.chunk_count, 5u);
    EXPECT_EQ(info->statistics.message_start_time_ns, sent.front().log);
    ASSERT_EQ(info->channels.size(), 3u);
    EXPECT_EQ(info->channels.at(1).topic, "rt/sage/camera/depth");
    EXPECT_EQ(info->channels.at(1).metadata.at("offered_qos_profiles"), "- depth: 1");
    EXPECT_EQ(info->channels.at(3).schema_id, 0);
    EXPECT_EQ(info->channels.at(3).metadata.size(), 2u);
    EXPECT_EQ(info->schemas.at(2).name, "nav_msgs/msg/Odometry");
    EXPECT_EQ(info->schemas.at(2).data, "float64 x\n");
    uint64_t per_channel = 0;
    for (const auto& [id, n] : info->statistics.channel_message_counts) per_channel += n;
    EXPECT_EQ(per_channel, sent.size());
  }
}

// The file's layout against the spec, byte by byte: magic, Header; Data End with the CRC of
// everything before it; the footer's summary_start at the first Schema, its CRC over the
// summary; every Summary Offset naming a group that starts with a record of its opcode; every
// Chunk Index pointing at a Chunk and at Message Index records; the trailing magic.
TEST(Mcap, TheLayoutIsTheSpecs) {
  McapWriterOptions o;
  o.chunk_size_bytes = 32 * 1024;
  const auto path = temp("layout");
  const auto sent = write_file(path, o, 200);
  const std::string b = slurp(path);
  const std::string magic("\x89MCAP0\r\n", 8);
  ASSERT_GE(b.size(), 64u);
  EXPECT_EQ(b.substr(0, 8), magic);
  EXPECT_EQ(b.substr(b.size() - 8), magic);
  EXPECT_EQ(static_cast<uint8_t>(b[8]), 0x01);
  const size_t footer = b.size() - 8 - 29;
  ASSERT_EQ(static_cast<uint8_t>(b[footer]), 0x02);
  EXPECT_EQ(at<uint64_t>(b, footer + 1), 20u);
  const uint64_t summary_start = at<uint64_t>(b, footer + 9);
  const uint64_t offsets_start = at<uint64_t>(b, footer + 17);
  EXPECT_EQ(static_cast<uint8_t>(b[summary_start]), 0x03) << "the summary starts with a Schema";
  EXPECT_EQ(at<uint32_t>(b, footer + 25),
            crc32(std::string_view(b).substr(summary_start, footer + 25 - summary_start)));
  // Data End: the record just before the summary.
  const size_t data_end = summary_start - 13;
  ASSERT_EQ(static_cast<uint8_t>(b[data_end]), 0x0F);
  EXPECT_EQ(at<uint32_t>(b, data_end + 9), crc32(std::string_view(b).substr(0, data_end)));
  int groups = 0, chunk_indexes = 0;
  for (size_t p = offsets_start; p < footer;) {
    ASSERT_EQ(static_cast<uint8_t>(b[p]), 0x0E);
    const uint8_t op = static_cast<uint8_t>(b[p + 9]);
    const uint64_t start = at<uint64_t>(b, p + 10);
    const uint64_t length = at<uint64_t>(b, p + 18);
    EXPECT_EQ(static_cast<uint8_t>(b[start]), op);
    // Walk the group's records: each of the group's opcode, ending exactly at its length.
    size_t q = start;
    while (q < start + length) {
      EXPECT_EQ(static_cast<uint8_t>(b[q]), op);
      if (op == 0x08) {
        ++chunk_indexes;
        const uint64_t chunk_at = at<uint64_t>(b, q + 9 + 16);
        const uint64_t chunk_len = at<uint64_t>(b, q + 9 + 24);
        EXPECT_EQ(static_cast<uint8_t>(b[chunk_at]), 0x06);
        EXPECT_EQ(static_cast<uint8_t>(b[chunk_at + chunk_len]), 0x07)
            << "a Message Index follows the chunk";
        const uint32_t map_len = at<uint32_t>(b, q + 9 + 32);
        for (uint32_t e = 0; e < map_len; e += 10) {
          const uint64_t mi = at<uint64_t>(b, q + 9 + 36 + e + 2);
          EXPECT_EQ(static_cast<uint8_t>(b[mi]), 0x07);
          EXPECT_EQ(at<uint16_t>(b, mi + 9), at<uint16_t>(b, q + 9 + 36 + e));
        }
      }
      q += 9 + at<uint64_t>(b, q + 1);
    }
    EXPECT_EQ(q, start + length);
    ++groups;
    p += 9 + 17;
  }
  EXPECT_EQ(groups, 4) << "schemas, channels, statistics, chunk indexes";
  EXPECT_GT(chunk_indexes, 2);
}

// A recording cut anywhere (a crash, a full disk) reads up to its last complete record:
// the messages are a prefix of those written, nothing else, and the reader says it is cut.
TEST(Mcap, ACutRecordingIsReadUpToItsLastCompleteChunk) {
  McapWriterOptions o;
  o.chunk_size_bytes = 16 * 1024;
  const auto path = temp("cut");
  const auto sent = write_file(path, o, 300);
  const std::string b = slurp(path);
  size_t previous = 0;
  for (size_t n = 60; n < b.size(); n += 997) {  // from just after the Header
    const auto cut = temp("cut_part");
    spit(cut, std::string_view(b).substr(0, n));
    auto r = McapReader::open(cut.string());
    ASSERT_TRUE(r.ok()) << n;
    std::vector<Sent> got;
    auto s = (*r)->read_messages([&](const McapMessageView& m) {
      got.push_back({m.channel_id, m.sequence, m.log_time_ns, m.publish_time_ns,
                     std::vector<uint8_t>(m.data.begin(), m.data.end())});
      return true;
    });
    ASSERT_TRUE(s.ok()) << n << ": " << s.error().message;
    expect_prefix(got, sent);
    EXPECT_GE(got.size(), previous) << "a longer prefix never reads fewer messages";
    previous = got.size();
    if (n < b.size() - 200) {
      auto info = (*r)->info();
      ASSERT_TRUE(info.ok());
      EXPECT_FALSE(info->from_summary);
      EXPECT_EQ(info->statistics.message_count, got.size());
    }
  }
  EXPECT_GT(previous, sent.size() * 9 / 10);
  // A writer that flushed but never closed (the process was killed): every flushed message.
  const auto open = temp("crash");
  const auto crashed = write_file(open, o, 250, false);
  const auto got = read_all(open.string() + ".crash");
  ASSERT_EQ(got.size(), crashed.size());
  expect_prefix(got, crashed);
}

TEST(Mcap, CorruptionIsAnErrorAndAForeignFileIsRefused) {
  McapWriterOptions o;
  o.chunk_size_bytes = 16 * 1024;
  const auto path = temp("corrupt");
  write_file(path, o, 100);
  std::string b = slurp(path);
  // A byte inside the first chunk's compressed records.
  const size_t chunk = b.find('\x06', 8 + 9);
  ASSERT_NE(chunk, std::string::npos);
  std::string bad = b;
  size_t first_chunk = 0;
  for (size_t p = 8; p < b.size();) {  // walk records to the first Chunk
    if (static_cast<uint8_t>(b[p]) == 0x06) {
      first_chunk = p;
      break;
    }
    p += 9 + at<uint64_t>(b, p + 1);
  }
  ASSERT_GT(first_chunk, 0u);
  bad[first_chunk + 200] = static_cast<char>(bad[first_chunk + 200] ^ 0x5a);
  const auto bad_path = temp("corrupt_chunk");
  spit(bad_path, bad);
  auto r = McapReader::open(bad_path.string());
  ASSERT_TRUE(r.ok());
  auto s = (*r)->read_messages([](const McapMessageView&) { return true; });
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("chunk"), std::string::npos) << s.error().message;
  // A flipped byte in the summary: its CRC fails, info() scans instead and says why.
  std::string bad_summary = b;
  const uint64_t summary_start = at<uint64_t>(b, b.size() - 8 - 29 + 9);
  bad_summary[summary_start + 12] ^= 0x01;
  spit(bad_path, bad_summary);
  auto r2 = McapReader::open(bad_path.string());
  ASSERT_TRUE(r2.ok());
  auto info = (*r2)->info();
  ASSERT_TRUE(info.ok());
  EXPECT_FALSE(info->from_summary);
  EXPECT_NE(info->note.find("CRC"), std::string::npos) << info->note;
  EXPECT_EQ(info->statistics.message_count, 100u);
  // Not MCAP at all.
  spit(bad_path, "PK\x03\x04 this is a zip file, not a recording");
  auto r3 = McapReader::open(bad_path.string());
  ASSERT_FALSE(r3.ok());
  EXPECT_NE(r3.error().message.find("not an MCAP file"), std::string::npos);
  EXPECT_FALSE(McapReader::open(temp("does_not_exist").string()).ok());
  // The writer refuses a message on a channel it does not have.
  auto w = McapWriter::open(temp("bad_writes").string(), o);
  ASSERT_TRUE(w.ok());
  const std::vector<uint8_t> data(4, 0);
  EXPECT_FALSE((*w)->write({1, 0, 0, 0, data}).ok());
  EXPECT_FALSE((*w)->add_channel(3, "t", "cdr", {}).ok());
  EXPECT_TRUE((*w)->close().ok());
  EXPECT_FALSE((*w)->write({1, 0, 0, 0, data}).ok());
}

// An independent reader: Foxglove's @mcap/core (the library of the Foxglove app and of the
// MCAP CLI), through the summary and chunk indexes and by streaming every record, CRCs
// validated, reads what we wrote. Needs node and `./sage setup` (npm ci into build/node).
TEST(Mcap, FoxglovesReaderReadsOurFiles) {
  const fs::path check(SAGE_MCAP_CHECK);
  if (!fs::exists(check.parent_path() / "node_modules" / "@mcap" / "core")) {
    GTEST_SKIP() << "@mcap/core is not installed in " << check.parent_path()
                 << " (./sage setup installs it with npm ci when node and npm are there)";
  }
  if (std::system("node --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "no node";
  for (Compression c : {Compression::kZstd, Compression::kNone}) {
    McapWriterOptions o;
    o.compression = c;
    o.chunk_size_bytes = 48 * 1024;
    const auto path = temp(std::string("foxglove_") + to_string(c));
    const auto sent = write_file(path, o, 400);
    std::map<std::string, int> want;
    for (const auto& m : sent) {
      want[m.channel == 1   ? "rt/sage/camera/depth"
           : m.channel == 2 ? "rt/sage/odometry"
                            : "rt/raw"]++;
    }
    const auto out = temp("foxglove.json");
    const std::string cmd =
        "node '" + check.string() + "' '" + path.string() + "' --no-decode > '" + out.string() +
        "' 2>&1";  // synthetic payloads: read, not decoded (the record test decodes real ones)
    const int rc = std::system(cmd.c_str());
    const std::string text = slurp(out);
    ASSERT_EQ(rc, 0) << text;
    for (const char* reader : {"\"indexed\":", "\"stream\":"}) {
      const size_t at = text.find(reader);
      ASSERT_NE(at, std::string::npos) << text;
      const std::string part = text.substr(at, text.find("}}", at) - at);
      EXPECT_NE(part.find("\"messages\":" + std::to_string(sent.size())), std::string::npos)
          << part;
      for (const auto& [topic, n] : want) {
        EXPECT_NE(part.find("\"" + topic + "\":" + std::to_string(n)), std::string::npos)
            << topic << " " << part;
      }
    }
    EXPECT_NE(text.find("\"profile\":\"ros2\""), std::string::npos) << text;
    EXPECT_NE(text.find("\"footer\":true"), std::string::npos) << text;
  }
}

}  // namespace
}  // namespace sage::record
