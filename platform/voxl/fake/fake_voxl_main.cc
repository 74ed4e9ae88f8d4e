// sage-fake-voxl: the simulator behind the MPA pipes of a Starling 2 (tests, bench work).
#include <fstream>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "components/common/args.h"
#include "components/common/log.h"
#include "components/common/stop_signal.h"
#include "components/common/tool_main.h"
#include "platform/voxl/fake/fake_voxl.h"

namespace {
constexpr const char* kHelp = R"(usage: sage-fake-voxl [options]
A fake VOXL 2 (project code; no vehicle, no ModalAI library): the simulator with the
Starling 2 camera rig, in real time, serving tof_pc (point_cloud_metadata_t), hires_color
(NV12 camera_image_metadata_t) and vvhub_body_wrt_local (pose_vel_6dof_t) in the exact MPA
layouts, writing <mpa-root>/extrinsics.conf, and playing voxl-vision-hub on plan_msgs
(trajectory_t in, ACK / NACK out; STOP / PAUSE hover). Prints a JSON summary at the end.
  --mpa-root DIR          pipe directory (default /tmp/sage-fake-mpa)
  --scene SPEC            scene (default builtin:apartment; see sage-sim --help)
  --seed N                start pose and sensor noise seed (default 0)
  --duration-s S          real-time seconds to run (default 60)
  --corrupt-at-s S        fault: garbage, a truncated packet and a bad header on tof_pc
  --restart-at-s S        fault: every sensor pipe server destroyed and re-created
  --odometry-gap-at-s S   fault: no odometry for --odometry-gap-s seconds (default 1)
  --summary-out FILE      also write the JSON summary to FILE
Exit codes: 0 ran to the end (or SIGINT / SIGTERM), 1 bad arguments, 2 the pipes or the
scene could not be set up.
)";
}  // namespace

int main(int argc, char** argv) {
  using namespace sage;  // NOLINT: a short main
  voxl::FakeVoxlOptions o;
  std::string summary_out;
  return common::tool_main(
      argc, argv, {"sage-fake-voxl", kHelp, /*usage_exit=*/1, /*failure_exit=*/1},
      [&](common::ArgCursor& a) {
        if (a.is("--mpa-root")) {
          o.mpa_root = a.value();
        } else if (a.is("--scene")) {
          o.scene = a.value();
        } else if (a.is("--seed")) {
          o.seed = std::stoull(a.value());
        } else if (a.is("--duration-s")) {
          o.duration_s = std::stod(a.value());
        } else if (a.is("--corrupt-at-s")) {
          o.corrupt_at_s = std::stod(a.value());
        } else if (a.is("--restart-at-s")) {
          o.restart_at_s = std::stod(a.value());
        } else if (a.is("--odometry-gap-at-s")) {
          o.odometry_gap_at_s = std::stod(a.value());
        } else if (a.is("--odometry-gap-s")) {
          o.odometry_gap_s = std::stod(a.value());
        } else if (a.is("--summary-out")) {
          summary_out = a.value();
        } else {
          return false;
        }
        return true;
      },
      [&] {
        if (!(o.duration_s > 0)) throw std::invalid_argument("--duration-s must be > 0");
        auto r = voxl::run_fake_voxl(o, common::stop_flag());
        if (!r.ok()) {
          common::logger("sage-fake-voxl")->critical("{}", r.error().message);
          return 2;
        }
        const std::string json = r->to_json().dump();
        std::cout << json << std::endl;
        if (!summary_out.empty()) std::ofstream(summary_out) << json << "\n";
        return 0;
      });
}
