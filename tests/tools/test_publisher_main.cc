// sage-test-publisher: synthetic depth + odometry (+ optional malformed inputs)
// for the transport tests, `./sage topic echo` checks and the demo.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "components/common/args.h"
#include "components/common/log.h"
#include "components/transport/convert.h"
#include "components/transport/endpoint.h"
#include "components/transport/sequence.h"
#include "tests/tools/synthetic.h"

namespace {

constexpr const char* kHelp = R"(usage: sage-test-publisher [options]
Publishes a synthetic 16UC1 depth stream (rt/sage/camera/depth), its camera info
and odometry (rt/sage/odometry), one frame per sequence number; content is a
deterministic pattern that sage-test-subscriber checks bit-exact.
  --width N --height N    image size (640x480)
  --rate-hz R             frames per second (30)
  --count N               frames to publish (0 = until killed) (100)
  --malformed             half-way, also publish one of each malformed input
                          (bad data length, unknown encoding, NaN quaternion,
                          non-normalised quaternion, empty embedding grid)
  --frame-id ID           depth frame id (sage_depth_optical)
  --wait-readers N        wait for N depth readers before publishing (0)
  --linger-s S            keep running S seconds after the last frame (1)
  --domain/--tag/--dds-config   DDS settings (else SAGE_DDS_* environment)
)";

using namespace sage;  // NOLINT: a short main

void publish_malformed(transport::Participant& p, transport::Writer<sensor_msgs_msg_dds__Image_>& depth,
                       transport::Writer<nav_msgs_msg_dds__Odometry_>& odom, uint32_t w, uint32_t h) {
  auto log = common::logger("test-publisher");
  // 1. data length disagrees with height*step.
  auto img = testing::synthetic_depth(w, h, 999999);
  auto m = transport::borrow_msg(img);
  m.data._length -= 1;
  depth.write(m);
  // 2. unknown encoding.
  auto m2 = transport::borrow_msg(img);
  char bad_encoding[] = "16UC7";
  m2.encoding = bad_encoding;
  depth.write(m2);
  // 3. NaN quaternion, 4. non-normalised quaternion.
  auto o = testing::synthetic_odometry(999999);
  auto om = transport::borrow_msg(o);
  om.pose.pose.orientation.x = std::nan("");
  odom.write(om);
  auto om2 = transport::borrow_msg(o);
  om2.pose.pose.orientation = {0.0, 0.0, 0.0, 2.0};
  odom.write(om2);
  // 5. empty embedding grid.
  transport::Writer<sage_msgs_msg_dds__PatchEmbeddings_> patches(p, transport::topics::kPatches);
  patches.wait_for_readers(1, std::chrono::seconds(2));
  auto pe = transport::zeroed<sage_msgs_msg_dds__PatchEmbeddings_>();
  std::string model = "none", kind = "test", frame = "sage_color_optical";
  pe.model_id = transport::borrow(model);
  pe.feature_type = transport::borrow(kind);
  pe.header.frame_id = transport::borrow(frame);
  pe.crop_width = pe.crop_height = 1;
  patches.write(pe);
  log->info("published 5 malformed inputs");
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  uint32_t width = 640, height = 480;
  double rate_hz = 30;
  uint64_t count = 100;
  bool malformed = false;
  uint32_t wait_readers = 0;
  double linger_s = 1;
  std::string frame_id = "sage_depth_optical";
  auto log = common::logger("test-publisher");
  try {
    auto dds = transport::DomainOptions::from_environment();
    dds.consume_flags(args);
    for (common::ArgCursor a(args); a.next();) {
      if (a.is_help()) {
        std::cout << kHelp;
        return 0;
      } else if (a.is("--width")) {
        width = static_cast<uint32_t>(std::stoul(a.value()));
      } else if (a.is("--height")) {
        height = static_cast<uint32_t>(std::stoul(a.value()));
      } else if (a.is("--rate-hz")) {
        rate_hz = std::stod(a.value());
      } else if (a.is("--count")) {
        count = std::stoull(a.value());
      } else if (a.is("--malformed")) {
        malformed = true;
      } else if (a.is("--frame-id")) {
        frame_id = a.value();
      } else if (a.is("--wait-readers")) {
        wait_readers = static_cast<uint32_t>(std::stoul(a.value()));
      } else if (a.is("--linger-s")) {
        linger_s = std::stod(a.value());
      } else {
        a.unknown();
      }
    }
    if (width == 0 || height == 0 || !(rate_hz > 0)) throw std::invalid_argument("bad size or rate");

    transport::Participant p(dds);
    log->info("{}; {}x{} 16UC1 at {} Hz, {} frames", dds.describe(), width, height, rate_hz,
              count);
    transport::Writer<sensor_msgs_msg_dds__Image_> depth(p, transport::topics::kDepth);
    transport::Writer<sensor_msgs_msg_dds__CameraInfo_> info(p, transport::topics::kDepthInfo);
    transport::Writer<nav_msgs_msg_dds__Odometry_> odom(p, transport::topics::kOdometry);
    if (wait_readers > 0 &&
        !depth.wait_for_readers(wait_readers, std::chrono::seconds(30))) {
      log->error("no depth reader matched within 30 s");
      return 2;
    }
    // Camera info: EPEE default intrinsics, latched.
    auto ci = transport::zeroed<sensor_msgs_msg_dds__CameraInfo_>();
    std::string model = "plumb_bob";
    ci.header.frame_id = transport::borrow(frame_id);
    ci.width = width;
    ci.height = height;
    ci.distortion_model = transport::borrow(model);
    const double fx = 320.0 * width / 640.0, cx = (width - 1) / 2.0, cy = (height - 1) / 2.0;
    const double k[9] = {fx, 0, cx, 0, fx, cy, 0, 0, 1};
    std::memcpy(ci.k, k, sizeof(k));
    ci.r[0] = ci.r[4] = ci.r[8] = 1;
    ci.p[0] = fx, ci.p[2] = cx, ci.p[5] = fx, ci.p[6] = cy, ci.p[10] = 1;
    info.write(ci);

    const auto period = std::chrono::duration<double>(1.0 / rate_hz);
    auto next_time = std::chrono::steady_clock::now();
    for (uint64_t seq = 0; count == 0 || seq < count; ++seq) {
      auto img = testing::synthetic_depth(width, height, seq);
      img.frame_id = frame_id;
      depth.write(transport::borrow_msg(img));
      auto o = testing::synthetic_odometry(seq);
      odom.write(transport::borrow_msg(o));
      if (malformed && seq == count / 2) publish_malformed(p, depth, odom, width, height);
      next_time += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      std::this_thread::sleep_until(next_time);
    }
    const uint64_t bad = malformed ? 2 : 0;  // malformed depth messages among the writes
    log->info("published {} depth frames (+{} malformed), {} dropped by write timeouts",
              depth.raw().written() - bad, bad, depth.raw().dropped());
    std::this_thread::sleep_for(std::chrono::duration<double>(linger_s));
    return 0;
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return 1;
  }
}
