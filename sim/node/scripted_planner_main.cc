// sage-scripted-planner: flies a seeded tour of every room (sim/core/scripted_tour.h)
// so that the simulator and evaluator run end to end without the exploration
// planner; a lockstep consumer like the real planner. It reads the scene itself:
// it is the evaluator's test driver, not an explorer.
#include <chrono>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include "components/common/args.h"
#include "components/common/log.h"
#include "components/common/stop_signal.h"
#include "components/lockstep/client.h"
#include "components/transport/convert.h"
#include "components/transport/endpoint.h"
#include "components/transport/node_main.h"
#include "components/transport/sequence.h"
#include "components/transport/waitset.h"
#include "sim/core/scripted_tour.h"

namespace {
constexpr const char* kHelp = R"(usage: sage-scripted-planner --scene SPEC [--seed N] [--lockstep]
Publishes a seeded waypoint tour through every room as PolyTrajectory chunks
(<= 20 segments each), then MissionStatus FINISHED when the vehicle is at the
last waypoint. With --lockstep it registers with the simulator and acks each frame.
  --domain/--tag/--dds-config   DDS settings (else SAGE_DDS_* environment)
)";
const std::string kNode = "sage-scripted-planner";
int run(const sage::transport::DomainOptions& dds, const std::string& spec, uint64_t seed,
        bool lockstep);
}  // namespace

int main(int argc, char** argv) {
  using namespace sage;  // NOLINT: a short main
  std::string spec = "builtin:apartment";
  uint64_t seed = 0;
  bool lockstep = false;
  return transport::node_main(
      argc, argv, {kNode, kHelp, /*usage_exit=*/1, /*failure_exit=*/1},
      [&](common::ArgCursor& a) {
        if (a.is("--scene")) {
          spec = a.value();
        } else if (a.is("--seed")) {
          seed = std::stoull(a.value());
        } else if (a.is("--lockstep")) {
          lockstep = true;
        } else {
          return false;
        }
        return true;
      },
      [&](const transport::DomainOptions& dds) { return run(dds, spec, seed, lockstep); });
}

namespace {
int run(const sage::transport::DomainOptions& dds, const std::string& spec, uint64_t seed,
        bool lockstep) {
  using namespace sage;  // NOLINT
  auto log = common::logger(kNode);
  {
    auto scene = sim::load_scene(spec);
    if (!scene.ok()) throw std::invalid_argument(scene.error().message);

    transport::Participant p(dds);
    namespace t = transport::topics;
    transport::Reader<nav_msgs_msg_dds__Odometry_> odom_r(p, t::kOdometry);
    transport::Reader<sage_msgs_msg_dds__Heartbeat_> hb_r(p, t::kLockstepHeartbeat);
    transport::Writer<sage_msgs_msg_dds__Heartbeat_> hb_w(p, t::kLockstepHeartbeat);
    transport::Writer<sage_msgs_msg_dds__Ack_> ack_w(p, t::kLockstepAck);
    transport::Writer<sage_msgs_msg_dds__PolyTrajectory_> traj_w(p, t::kTrajectory);
    transport::Writer<sage_msgs_msg_dds__MissionStatus_> status_w(p, t::kMissionStatus);
    transport::WaitSet ws(p);
    ws.attach(odom_r.raw(), 1);
    ws.attach(hb_r.raw(), 2);
    common::RejectCounter odom_rejects(log, "odometry");
    lockstep::LockstepClient client;
    std::optional<common::Time> processed;  // the newest odometry stamp consumed

    sim::TourConfig tour_config;
    std::vector<sim::PolyTrajectory> chunks;
    size_t next_chunk = 0;
    uint32_t last_id = 0;
    bool finished = false;
    const auto wall0 = std::chrono::steady_clock::now();

    auto publish_status = [&](uint8_t state, common::Time stamp, const std::string& message) {
      auto st = transport::zeroed<sage_msgs_msg_dds__MissionStatus_>();
      const std::string id = "scripted", planner = "scripted", query = "";
      st.header.stamp = transport::to_msg(stamp);
      st.header.frame_id = transport::borrow(id);
      st.mission_id = transport::borrow(id);
      st.planner = transport::borrow(planner);
      st.query = transport::borrow(query);
      st.message = transport::borrow(message);
      st.state = state;
      status_w.write(st);
    };
    auto publish_chunk = [&](const sim::PolyTrajectory& tr) {
      const std::string world = "world";
      traj_w.write(transport::PolyTrajectoryMsg(tr, world).get());
      last_id = tr.id;
    };

    log->info("scene {}, seed {}, lockstep {}", spec, seed, lockstep);
    while ((!finished || lockstep) && !common::stop_requested()) {
      const auto wall_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                               std::chrono::steady_clock::now() - wall0)
                               .count();
      const auto wall = common::Time::from_nanoseconds(wall_ns);
      // Register only once the inputs are matched: a volatile frame published before
      // matching would be lost and never acknowledged.
      const bool inputs_matched =
          odom_r.raw().matched_writers() > 0 && hb_r.raw().matched_writers() > 0;
      if (auto seq = client.heartbeat_due(wall, lockstep && inputs_matched)) {
        hb_w.write(transport::registration_msg(kNode, *seq, common::Time::from_nanoseconds(0)));
      }
      ws.wait(std::chrono::milliseconds(100));
      bool sim_gone = false;
      hb_r.take([&](const sage_msgs_msg_dds__Heartbeat_& m, const dds_sample_info_t&) {
        client.on_heartbeat(transport::view_string(m.node), m.sequence,
                            transport::from_msg(m.header.stamp), m.has_camera, m.has_color);
      });
      odom_r.take([&](const nav_msgs_msg_dds__Odometry_& m, const dds_sample_info_t&) {
        auto c = transport::from_msg(m);
        if (!c.ok()) {
          odom_rejects.reject(c.rejection.reason, c.rejection.detail);
          return;
        }
        const common::Odometry& o = *c.value;
        if (chunks.empty()) {  // first odometry: plan from where the vehicle is
          auto tour = sim::plan_tour(scene.value(), o.T_world_body.position, seed, tour_config);
          if (!tour.ok()) {
            log->error("{}", tour.error().message);
            publish_status(sage_msgs_msg_dds__MissionStatus_Constants_FAILED, o.stamp,
                           tour.error().message);
            finished = true;
            return;
          }
          chunks = sim::tour_trajectories(tour.value(),
                                          common::yaw_from_quaternion(o.T_world_body.orientation),
                                          o.stamp, 1, tour_config);
          log->info("tour: {} waypoints, {} trajectories", tour->size(), chunks.size());
          publish_status(sage_msgs_msg_dds__MissionStatus_Constants_EXEC_TRAJ, o.stamp, "touring");
        }
        // Keep one chunk ahead: chunk k is sent once chunk k-1 has started.
        while (next_chunk < chunks.size() &&
               (next_chunk == 0 || o.stamp >= chunks[next_chunk - 1].t0)) {
          publish_chunk(chunks[next_chunk++]);
        }
        if (!finished && !chunks.empty() && next_chunk == chunks.size() &&
            o.stamp >= chunks.back().end_time()) {
          publish_status(sage_msgs_msg_dds__MissionStatus_Constants_FINISHED, o.stamp,
                         "scripted tour complete");
          finished = true;
          log->info("tour complete at sim t = {:.2f} s", o.stamp.seconds());
        }
        if (!processed || o.stamp > *processed) processed = o.stamp;
      });
      if (lockstep) {
        if (processed) {
          for (const auto& ack : client.ack_processed(*processed, last_id)) {
            ack_w.write(transport::borrow_msg(ack, kNode));
          }
        }
        // The simulator ends the mission after FINISHED; stop when it is gone.
        if (finished && hb_w.raw().matched_readers() == 0) sim_gone = true;
      }
      if (sim_gone) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    return 0;
  }
}
}  // namespace
