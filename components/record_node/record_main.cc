// sage-record (also `./sage record`): records the DDS topics of the topic table into MCAP;
// --info FILE prints what a recording holds (see record_node.h, docs/recording.md).
#include <chrono>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>

#include "components/common/clock.h"
#include "components/common/log.h"
#include "components/common/stop_signal.h"
#include "components/record/mcap.h"
#include "components/record/recorder.h"
#include "components/record_node/record_node.h"
#include "components/transport/node_main.h"

namespace {

constexpr const char* kHelp =
    R"(usage: sage-record [--out FILE.mcap] [--topics LIST] [--duration-s S] [options]
       sage-record --info FILE.mcap
Records DDS topics into an MCAP file of the ros2 profile (what rosbag2 writes and Foxglove,
Lichtblick and `ros2 bag` read): every sample as the CDR bytes that arrived, one channel per
topic with its ROS 2 name (/sage/odometry for rt/sage/odometry), its QoS
(offered_qos_profiles) and its type's .msg definition (ros2msg). Chunks are zstd-compressed
and flushed every flush_every_s, so a recorder that is killed leaves a file readable up to
its last flush; Ctrl-C / SIGTERM / --duration-s end it cleanly (summary and index written).
  --out FILE        the recording (default recording-<unix time>.mcap)
  --topics LIST     comma-separated DDS or ROS names (default: every topic of the table,
                    sage-topic list)
  --duration-s S    stop after S seconds of wall time (default: until Ctrl-C)
  --info FILE       print a recording's profile, duration, size, chunks and per topic its
                    type, message count and rate, and exit (no DDS); a cut file is scanned
  --config FILE     RecorderConfig YAML: compression (zstd | none), chunk_size_bytes,
                    flush_every_s; --print-config prints it with units
  --domain/--tag/--dds-config   DDS settings (else SAGE_DDS_* environment)
Progress every 5 s on stderr: messages, MB written and the rate. Exit 0 when the file is
complete, 1 on a write error or an unreadable --info file.
)";

}  // namespace

int main(int argc, char** argv) {
  using namespace sage;  // NOLINT: a short main
  std::string out, topics, info;
  std::optional<double> duration_s;
  transport::ConfigFlags<record::RecorderConfig> config;
  return transport::node_main(
      argc, argv, {"sage-record", kHelp},
      [&](common::ArgCursor& a) {
        if (a.is("--out")) {
          out = a.value();
        } else if (a.is("--topics")) {
          topics = a.value();
        } else if (a.is("--duration-s")) {
          duration_s = std::stod(a.value());
          if (!(*duration_s > 0.0)) throw std::invalid_argument("--duration-s must be > 0");
        } else if (a.is("--info")) {
          info = a.value();
        } else {
          return config.parse(a);
        }
        return true;
      },
      [&](const transport::DomainOptions& dds) {
        if (!info.empty()) {
          auto r = record::McapReader::open(info);
          if (!r.ok()) {
            std::cerr << "sage-record: " << r.error().message << "\n";
            return transport::kExitFailure;
          }
          auto i = (*r)->info();
          if (!i.ok()) {
            std::cerr << "sage-record: " << i.error().message << "\n";
            return transport::kExitFailure;
          }
          std::cout << info << ": " << record::format_info(*i);
          return transport::kExitOk;
        }
        const record::RecorderConfig cfg = config.load(record::RecorderConfig{});
        if (config.print(cfg)) return transport::kExitOk;
        auto selected = record::select_topics(topics);
        if (!selected.ok()) throw std::invalid_argument(selected.error().message);
        if (out.empty()) {
          out = "recording-" +
                std::to_string(common::WallClock().now().nanoseconds() / 1000000000) + ".mcap";
        }
        auto log = common::logger("sage-record");
        log->info("config: {}", common::describe_config(cfg));
        auto rec = record::Recorder::open(out, cfg);
        if (!rec.ok()) {
          log->error("{}", rec.error().message);
          return transport::kExitFailure;
        }
        transport::Participant p(dds);
        common::WallClock clock;
        record::RecordNode node(p, **rec, *selected, clock, log);
        log->info("recording {} topics into {}", selected->size(), out);
        const auto start = std::chrono::steady_clock::now();
        auto last_report = start;
        uint64_t last_bytes = 0;
        while (!common::stop_requested()) {
          node.spin_once(std::chrono::milliseconds(100));
          const auto now = std::chrono::steady_clock::now();
          const double elapsed = std::chrono::duration<double>(now - start).count();
          if (now - last_report >= std::chrono::seconds(5)) {
            const double dt = std::chrono::duration<double>(now - last_report).count();
            log->info("{:.0f} s: {} messages, {:.1f} MB written ({:.2f} MB/s)", elapsed,
                      (*rec)->messages(), static_cast<double>((*rec)->bytes_written()) / 1e6,
                      static_cast<double>((*rec)->bytes_written() - last_bytes) / 1e6 / dt);
            last_report = now;
            last_bytes = (*rec)->bytes_written();
          }
          if (duration_s && elapsed >= *duration_s) break;
        }
        const auto s = (*rec)->close();
        std::ostringstream per_topic;
        for (const auto& c : (*rec)->counts()) {
          if (c.messages > 0 || c.rejected > 0) {
            per_topic << "\n  " << c.dds_topic << ": " << c.messages << " messages, " << std::fixed
                      << std::setprecision(2) << static_cast<double>(c.bytes) / 1e6 << " MB"
                      << (c.rejected ? ", " + std::to_string(c.rejected) + " refused" : "");
          }
        }
        if (!s.ok()) {
          log->error("{}", s.error().message);
          return transport::kExitFailure;
        }
        log->info("wrote {}: {} messages, {:.2f} MB ({:.2f} MB of CDR payload){}", out,
                  (*rec)->messages(), static_cast<double>((*rec)->bytes_written()) / 1e6,
                  static_cast<double>((*rec)->payload_bytes()) / 1e6, per_topic.str());
        return transport::kExitOk;
      });
}
