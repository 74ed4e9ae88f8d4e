// sage-replay (also `./sage replay`): republishes a recording on its DDS topics (replay_node.h).
#include <atomic>
#include <chrono>
#include <iostream>
#include <string>
#include <thread>

#include "components/common/log.h"
#include "components/common/stop_signal.h"
#include "components/record_node/replay_node.h"
#include "components/transport/node_main.h"

namespace {

constexpr const char* kHelp =
    R"(usage: sage-replay FILE.mcap [--rate R] [--start-offset-s S] [--topics LIST] [--loop]
Republishes the messages of a recording (sage-record, or any ros2-profile MCAP of SAGE's
topics) on their DDS topics with the topic table's QoS, spaced as they were recorded: the
explorer, the CLIP server and every other reader cannot tell replay from the vehicle (the
messages carry their recorded stamps; rt/clock too when it was recorded). Every message is
checked against its topic's type before it is sent; one that does not fit is skipped and
counted. Topics that are not SAGE's are left out.
  --rate R            playback speed (default 1; 2 = twice as fast)
  --start-offset-s S  skip the first S seconds of the recording
  --topics LIST       only these topics (comma-separated DDS or ROS names)
  --loop              start over at the end (until Ctrl-C)
  --domain/--tag/--dds-config   DDS settings (else SAGE_DDS_* environment)
Exit 0 after the last message, 1 when the file cannot be read.
)";

}  // namespace

int main(int argc, char** argv) {
  using namespace sage;  // NOLINT: a short main
  std::string file;
  record::ReplayOptions o;
  return transport::node_main(
      argc, argv, {"sage-replay", kHelp},
      [&](common::ArgCursor& a) {
        if (a.is("--rate")) {
          o.rate = std::stod(a.value());
        } else if (a.is("--start-offset-s")) {
          o.start_offset_s = std::stod(a.value());
        } else if (a.is("--topics")) {
          o.topics = a.value();
        } else if (a.is("--loop")) {
          o.loop = true;
        } else if (!a.current().empty() && a.current()[0] != '-' && file.empty()) {
          file = a.current();
        } else {
          return false;
        }
        return true;
      },
      [&](const transport::DomainOptions& dds) {
        if (file.empty()) throw std::invalid_argument("sage-replay needs a FILE.mcap");
        auto log = common::logger("sage-replay");
        transport::Participant p(dds);
        record::ReplayNode node(p, file, o, log);
        std::atomic<bool> stop{false};
        std::thread watch([&] {
          while (!stop.load()) {
            if (common::stop_requested()) stop = true;
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
          }
        });
        const auto started = std::chrono::steady_clock::now();
        const auto s = node.run(stop);
        stop = true;
        watch.join();
        const auto& st = node.stats();
        const double wall =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
        if (!s.ok()) {
          log->error("{}", s.error().message);
          return transport::kExitFailure;
        }
        log->info(
            "replayed {} messages in {:.1f} s ({} refused, {} dropped by slow readers, {} "
            "on topics left out, {} passes)",
            st.published, wall, st.refused, st.dropped, st.skipped_topic, st.passes);
        return transport::kExitOk;
      });
}
