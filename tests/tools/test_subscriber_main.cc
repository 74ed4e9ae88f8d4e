// sage-test-subscriber: receives the synthetic streams of sage-test-publisher,
// validates them at the boundary (malformed input: one log line + a counter,
// then carry on), checks every depth frame bit-exact, and prints a JSON summary.
// Exit 0 when the expectations hold.
#include <chrono>
#include <iostream>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "components/common/args.h"
#include "components/common/log.h"
#include "components/transport/convert.h"
#include "components/transport/endpoint.h"
#include "components/transport/sequence.h"
#include "components/transport/waitset.h"
#include "tests/tools/synthetic.h"

namespace {
constexpr const char* kHelp = R"(usage: sage-test-subscriber [options]
  --expect N          depth frames the publisher sends (100); the last one ends the run
  --min-fraction F    fraction of frames that must arrive (0.95)
  --malformed         expect exactly one of each malformed input
  --frame-id ID       the expected depth frame id; others count as foreign (sage_depth_optical)
  --timeout-s S       give up after S seconds (30)
  --domain/--tag/--dds-config   DDS settings (else SAGE_DDS_* environment)
Prints one JSON line: received/corrupt/foreign counts and rejections by reason.
)";
}  // namespace

int main(int argc, char** argv) {
  using namespace sage;  // NOLINT: a short main
  std::vector<std::string> args(argv + 1, argv + argc);
  uint64_t expect = 100;
  double min_fraction = 0.95, timeout_s = 30;
  bool malformed = false;
  std::string frame_id = "sage_depth_optical";
  auto log = common::logger("test-subscriber");
  try {
    auto dds = transport::DomainOptions::from_environment();
    dds.consume_flags(args);
    for (common::ArgCursor a(args); a.next();) {
      if (a.is_help()) {
        std::cout << kHelp;
        return 0;
      } else if (a.is("--expect")) {
        expect = std::stoull(a.value());
      } else if (a.is("--min-fraction")) {
        min_fraction = std::stod(a.value());
      } else if (a.is("--malformed")) {
        malformed = true;
      } else if (a.is("--frame-id")) {
        frame_id = a.value();
      } else if (a.is("--timeout-s")) {
        timeout_s = std::stod(a.value());
      } else {
        a.unknown();
      }
    }

    transport::Participant p(dds);
    transport::Reader<sensor_msgs_msg_dds__Image_> depth(p, transport::topics::kDepth);
    transport::Reader<nav_msgs_msg_dds__Odometry_> odom(p, transport::topics::kOdometry);
    transport::Reader<sage_msgs_msg_dds__PatchEmbeddings_> patches(p, transport::topics::kPatches);
    transport::WaitSet ws(p);
    ws.attach(depth.raw(), 1);
    ws.attach(odom.raw(), 2);
    ws.attach(patches.raw(), 3);
    common::RejectCounter depth_rejects(log, "depth image");
    common::RejectCounter odom_rejects(log, "odometry");
    common::RejectCounter patch_rejects(log, "patch embeddings");

    uint64_t depth_ok = 0, corrupt = 0, foreign = 0, odom_ok = 0, odom_wrong = 0;
    std::set<int64_t> seen;
    bool got_last = false;
    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(timeout_s));
    std::chrono::steady_clock::time_point end_at = std::chrono::steady_clock::time_point::max();
    while (std::chrono::steady_clock::now() < std::min(deadline, end_at)) {
      ws.wait(std::chrono::milliseconds(50));
      depth.take([&](const sensor_msgs_msg_dds__Image_& m, const dds_sample_info_t&) {
        auto c = transport::from_msg(m);
        if (!c.ok()) {
          depth_rejects.reject(c.rejection.reason, c.rejection.detail);
          return;
        }
        const common::Image& img = *c.value;
        if (img.frame_id != frame_id) {
          ++foreign;
          return;
        }
        const int64_t seq = testing::synthetic_seq(img.stamp);
        if (img.encoding != common::Encoding::kDepth16UC1 ||
            testing::first_depth_mismatch(img, static_cast<uint64_t>(seq)) >= 0) {
          ++corrupt;
          log->error("frame {} content differs from the pattern", seq);
          return;
        }
        seen.insert(seq);
        ++depth_ok;
        if (static_cast<uint64_t>(seq) + 1 == expect && !got_last) {
          got_last = true;
          end_at = std::chrono::steady_clock::now() + std::chrono::milliseconds(300);
        }
      });
      odom.take([&](const nav_msgs_msg_dds__Odometry_& m, const dds_sample_info_t&) {
        auto c = transport::from_msg(m);
        if (!c.ok()) {
          odom_rejects.reject(c.rejection.reason, c.rejection.detail);
          return;
        }
        // Bit-exact on the wire: compare the received fields, not the normalised pose.
        const auto want = testing::synthetic_odometry(
            static_cast<uint64_t>(testing::synthetic_seq(c.value->stamp)));
        const auto& pos = m.pose.pose.position;
        const auto& q = m.pose.pose.orientation;
        const auto& wp = want.T_world_body.position;
        const auto& wq = want.T_world_body.orientation;
        if (pos.x == wp.x() && pos.y == wp.y() && pos.z == wp.z() && q.x == wq.x() && q.y == wq.y() &&
            q.z == wq.z() && q.w == wq.w()) {
          ++odom_ok;
        } else {
          ++odom_wrong;
        }
      });
      patches.take([&](const sage_msgs_msg_dds__PatchEmbeddings_& m, const dds_sample_info_t&) {
        if (auto r = transport::validate(m)) patch_rejects.reject(r->reason, r->detail);
      });
    }

    nlohmann::json rejected = nlohmann::json::object();
    for (auto* rc : {&depth_rejects, &odom_rejects, &patch_rejects}) {
      for (const auto& [reason, n] : rc->snapshot()) rejected[reason] = n;
    }
    nlohmann::json out = {{"depth_ok", depth_ok},        {"depth_unique", seen.size()},
                          {"expected", expect},          {"corrupt", corrupt},
                          {"foreign", foreign},          {"odom_ok", odom_ok},
                          {"odom_wrong", odom_wrong},    {"got_last", got_last},
                          {"rejected", rejected}};
    std::cout << out.dump() << std::endl;
    std::string why;
    for (const auto& [reason, n] : rejected.items()) why += " " + reason + " x" + n.dump() + ";";
    log->info("received {}/{} depth frames bit-exact ({} corrupt, {} foreign), {} odometry "
              "bit-exact; rejected:{}",
              seen.size(), expect, corrupt, foreign, odom_ok, why.empty() ? " none" : why);

    bool ok = corrupt == 0 && foreign == 0 && odom_wrong == 0 && got_last &&
              static_cast<double>(seen.size()) >= min_fraction * static_cast<double>(expect);
    if (malformed) {
      for (const char* reason :
           {"data length", "unknown encoding", "bad quaternion", "empty grid"}) {
        const uint64_t want = std::string(reason) == "bad quaternion" ? 2 : 1;
        if (!rejected.contains(reason) || rejected[reason].get<uint64_t>() != want) {
          log->error("expected {} rejection(s) for '{}'", want, reason);
          ok = false;
        }
      }
    }
    return ok ? 0 : 3;
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return 1;
  }
}
