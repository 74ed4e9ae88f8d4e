// sage-bench-record (./sage bench record): what recording costs.
//
//  1. In flight: a real-time SAGE mission (sage-sim, sage-clip-server with the oracle,
//     sage-explorer) on the builtin apartment with sage-record taking every topic. Reported:
//     the recorder's CPU share (utime + stime over wall time, from /proc, as a share of one
//     core) beside the explorer's, the MB/s it wrote and the samples it recorded of the
//     depth frames the simulator rendered.
//  2. Throughput: every message of that recording written again in-process through
//     record::Recorder (zstd level 1, and uncompressed) into a file, against `cp` of the same
//     payload bytes (a raw file) on the same disk in the same run: MB/s of payload.
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "components/common/args.h"
#include "components/common/bench_report.h"
#include "components/process/process_group.h"
#include "components/record/mcap.h"
#include "components/record/recorder.h"

namespace {

using namespace sage;  // NOLINT: a short main
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr const char* kHelp = R"(usage: sage-bench-record [--seconds S] [--out FILE.json]
1. A real-time SAGE mission on builtin:apartment (simulator, CLIP oracle server, explorer) for
   S seconds (default 30) with sage-record on every topic: the recorder's CPU share of one
   core beside the explorer's, MB/s written, depth frames recorded of those rendered.
2. That recording's messages written again in-process by the recorder (zstd level 1, and
   uncompressed) vs `cp` of the same payload bytes on the same disk: MB/s of payload.
Files go to build/bench/record/ (removed at the end).
)";

// utime + stime of a process, seconds.
double cpu_seconds(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string s;
  std::getline(f, s);
  const auto close = s.rfind(')');
  if (close == std::string::npos) return 0.0;
  std::istringstream rest(s.substr(close + 2));
  std::string field;
  unsigned long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i == 14) utime = std::stoul(field);
    if (i == 15) stime = std::stoul(field);
  }
  return static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

struct Message {
  uint16_t channel;
  uint64_t log, pub;
  std::vector<uint8_t> data;
};

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  double seconds = 30;
  std::string out_path;
  try {
    for (common::ArgCursor a(args); a.next();) {
      if (a.is_help()) {
        std::cout << kHelp;
        return 0;
      } else if (a.is("--seconds")) {
        seconds = std::stod(a.value());
        if (!(seconds >= 5)) throw std::invalid_argument("--seconds must be >= 5");
      } else if (a.is("--out")) {
        out_path = a.value();
      } else {
        a.unknown();
      }
    }
    const fs::path dir = fs::path(SAGE_BINARY_DIR) / "bench" / "record";
    fs::remove_all(dir);
    fs::create_directories(dir);
    common::BenchReport report("record");
    const std::string flight = (dir / "flight.mcap").string();

    // 1. In flight.
    std::cout << "1. a " << seconds
              << " s real-time SAGE mission with sage-record on every topic\n";
    double rec_cpu = 0, ex_cpu = 0, wall = 0;
    {
      process::ProcessGroup g(process::PrivateDdsEnv::make_private("bench_record"));
      auto& rec = g.start("sage-record", {"--out", flight});
      if (!rec.wait_for_output("recording", std::chrono::seconds(30))) {
        throw std::runtime_error("sage-record did not start: " + rec.stderr_text());
      }
      auto& clip = g.start("sage-clip-server", {"--backend", "oracle"});
      auto& ex = g.start("sage-explorer", {"--start", "--box", "0,0,0,11.2,10,2.6", "--planner",
                                           "sage", "--query", "chair", "--id", "bench"});
      auto& sim =
          g.start("sage-sim", {"--scene", "builtin:apartment", "--planner", "sage", "--query",
                               "chair", "--max-mission-s", std::to_string(seconds)});
      const double rec0 = cpu_seconds(rec.pid()), ex0 = cpu_seconds(ex.pid());
      const auto t0 = Clock::now();
      if (!sim.wait(std::chrono::seconds(static_cast<int>(seconds) + 120))) {
        throw std::runtime_error("the mission did not end");
      }
      wall = std::chrono::duration<double>(Clock::now() - t0).count();
      rec_cpu = cpu_seconds(rec.pid()) - rec0;
      ex_cpu = cpu_seconds(ex.pid()) - ex0;
      std::this_thread::sleep_for(std::chrono::seconds(1));
      rec.terminate(std::chrono::seconds(20));
      (void)clip;
    }
    auto reader = record::McapReader::open(flight);
    if (!reader.ok()) throw std::runtime_error(reader.error().message);
    auto info = (*reader)->info();
    if (!info.ok()) throw std::runtime_error(info.error().message);
    uint64_t depth = 0;
    for (const auto& [id, c] : info->channels) {
      if (c.topic == "/sage/camera/depth") depth = info->statistics.channel_message_counts[id];
    }
    const double file_mb = static_cast<double>(info->file_bytes) / 1e6;
    report.add({"recorder_cpu_share", 100.0 * rec_cpu / wall, "%", common::Better::kLower,
                "explorer", 100.0 * ex_cpu / wall,
                "of one core, sage-record on every topic during the mission (wall " +
                    std::to_string(wall) + " s)"});
    report.add({"recording_rate", file_mb / wall, "MB/s", common::Better::kHigher, std::nullopt,
                std::nullopt,
                std::to_string(info->statistics.message_count) + " messages, " +
                    std::to_string(depth) + " depth frames, " + std::to_string(file_mb) +
                    " MB file"});

    // 2. Throughput on the recording's messages.
    std::vector<Message> msgs;
    std::vector<record::RecordedTopic> topics(info->channels.size());
    for (const auto& [id, c] : info->channels) {
      const auto& s = info->schemas.at(c.schema_id);
      topics[id - 1] = {c.metadata.at("dds_topic"), s.name, s.data,
                        c.metadata.at("offered_qos_profiles")};
    }
    uint64_t payload = 0;
    auto st = (*reader)->read_messages([&](const record::McapMessageView& m) {
      msgs.push_back({m.channel_id, m.log_time_ns, m.publish_time_ns,
                      std::vector<uint8_t>(m.data.begin(), m.data.end())});
      payload += m.data.size();
      return true;
    });
    if (!st.ok()) throw std::runtime_error(st.error().message);
    const double payload_mb = static_cast<double>(payload) / 1e6;
    std::cout << "2. " << msgs.size() << " messages, " << payload_mb
              << " MB of CDR, written again\n";
    auto write_through = [&](const std::string& compression) {
      record::RecorderConfig cfg;
      cfg.compression = compression;
      const std::string path = (dir / ("again_" + compression + ".mcap")).string();
      const auto t0 = Clock::now();
      auto rec = record::Recorder::open(path, cfg);
      if (!rec.ok()) throw std::runtime_error(rec.error().message);
      for (const auto& t : topics) (void)(*rec)->add_topic(t);
      for (const auto& m : msgs) {
        (void)(*rec)->on_sample(
            m.channel, common::Time::from_nanoseconds(static_cast<int64_t>(m.log)),
            common::Time::from_nanoseconds(static_cast<int64_t>(m.pub)), m.data);
      }
      if (auto s = (*rec)->close(); !s.ok()) throw std::runtime_error(s.error().message);
      const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
      const double out_mb = static_cast<double>(fs::file_size(path)) / 1e6;
      fs::remove(path);
      return std::pair{payload_mb / secs, out_mb};
    };
    // The baseline: the same payload bytes as one raw file, copied by cp.
    const std::string raw = (dir / "payload.raw").string(), copy = (dir / "payload.copy").string();
    {
      std::ofstream f(raw, std::ios::binary);
      for (const auto& m : msgs)
        f.write(reinterpret_cast<const char*>(m.data.data()),
                static_cast<std::streamsize>(m.data.size()));
    }
    const auto c0 = Clock::now();
    if (std::system(("cp '" + raw + "' '" + copy + "'").c_str()) != 0) {
      throw std::runtime_error("cp failed");
    }
    const double cp_mbs = payload_mb / std::chrono::duration<double>(Clock::now() - c0).count();
    fs::remove(raw);
    fs::remove(copy);
    const auto [zstd_mbs, zstd_mb] = write_through("zstd");
    const auto [none_mbs, none_mb] = write_through("none");
    report.add({"write_zstd", zstd_mbs, "MB/s", common::Better::kHigher, "cp", cp_mbs,
                "payload MB/s; file " + std::to_string(zstd_mb) + " MB of " +
                    std::to_string(payload_mb) + " MB (zstd level 1)"});
    report.add({"write_uncompressed", none_mbs, "MB/s", common::Better::kHigher, "cp", cp_mbs,
                "payload MB/s; file " + std::to_string(none_mb) + " MB"});
    fs::remove_all(dir);
    report.print_table(std::cout);
    if (!out_path.empty()) report.write_json(out_path);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "sage-bench-record: " << e.what() << "\n";
    return 1;
  }
}
