// sage-test-security-probe: one DDS endpoint on a SAGE topic, for the DDS Security test.
//
//   pub: writes --count samples (0 = until SIGTERM) at --rate-hz, each tagged with --origin
//        (header.frame_id) and a sequence number, stamped with the wall clock.
//   sub: counts the samples it receives per origin for --duration-s (or until SIGTERM, or
//        until the last of the --expect samples of --expect-from arrived: reliable
//        keep-last may overwrite older ones under load, never the last), with the one-way
//        latency (receive wall clock - stamp; same host only).
// Both print one JSON line on stdout, including the most readers / writers ever matched
// and when the first match happened (the security handshake's cost).
//
// Exit codes: 0 done; 1 other error; 2 bad usage; 3 expectation not met (sub: the last
// sample of --expect-from never came; pub: fewer than --wait-readers readers in --wait-s);
// 4 refused by DDS Security (participant, topic, reader or writer creation returned
// DDS_RETCODE_NOT_ALLOWED_BY_SECURITY), with the DDS error on stderr and in the JSON.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstring>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "components/common/args.h"
#include "components/common/log.h"
#include "components/common/time.h"
#include "components/transport/convert.h"
#include "components/transport/endpoint.h"
#include "components/transport/sequence.h"

namespace {

namespace transport = sage::transport;
namespace common = sage::common;
using SteadyClock = std::chrono::steady_clock;

constexpr const char* kHelp = R"(usage: sage-test-security-probe pub|sub --topic T [options]
  --topic T          rt/sage/odometry | rt/sage/mission/command | rt/sage/planner/setpoint
pub:
  --count N          samples to write (20); 0 = until SIGTERM
  --rate-hz R        write rate (20)
  --origin ID        tag written into header.frame_id (probe)
  --wait-readers N   wait for N matched readers before writing (0); exit 3 if not
  --wait-s S         how long to wait for them (10)
sub:
  --duration-s S     listen this long (10), or until SIGTERM
  --expect-from ID   origin whose samples are expected ...
  --expect N         ... N of them (seq 0..N-1): stop 0.3 s after seq N-1, exit 3 if it
                     never came
--domain/--tag/--dds-config   DDS settings (else SAGE_DDS_* environment)
Prints one JSON line. Exit: 0 ok, 1 error, 2 usage, 3 expectation not met, 4 refused
by DDS Security ("Not Allowed By Security").
)";

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

// A decoded probe sample.
struct Tagged {
  std::string origin;
  uint64_t seq = 0;
  common::Time stamp;
};

// Per message type: build a probe sample (pointing into `text`) and decode one.
nav_msgs_msg_dds__Odometry_ make_sample(nav_msgs_msg_dds__Odometry_*, const std::string& origin,
                                        uint64_t seq, common::Time stamp) {
  auto m = transport::zeroed<nav_msgs_msg_dds__Odometry_>();
  m.header.stamp = transport::to_msg(stamp);
  m.header.frame_id = transport::borrow(origin);
  static const std::string kChild = "body";
  m.child_frame_id = transport::borrow(kChild);
  m.pose.pose.position.x = static_cast<double>(seq);
  m.pose.pose.orientation.w = 1.0;
  return m;
}
Tagged decode(const nav_msgs_msg_dds__Odometry_& m) {
  return {std::string(transport::view_string(m.header.frame_id)),
          static_cast<uint64_t>(std::max(0.0, m.pose.pose.position.x)),
          transport::from_msg(m.header.stamp)};
}

sage_msgs_msg_dds__MissionCommand_ make_sample(sage_msgs_msg_dds__MissionCommand_*,
                                               const std::string& origin, uint64_t seq,
                                               common::Time stamp) {
  auto m = transport::zeroed<sage_msgs_msg_dds__MissionCommand_>();
  m.header.stamp = transport::to_msg(stamp);
  m.header.frame_id = transport::borrow(origin);
  m.command = sage_msgs_msg_dds__MissionCommand_Constants_STOP;
  static const std::string kEmpty;
  m.mission_id = m.planner = transport::borrow(kEmpty);
  m.task_box_min.x = static_cast<double>(seq);
  return m;
}
Tagged decode(const sage_msgs_msg_dds__MissionCommand_& m) {
  return {std::string(transport::view_string(m.header.frame_id)),
          static_cast<uint64_t>(std::max(0.0, m.task_box_min.x)),
          transport::from_msg(m.header.stamp)};
}

sage_msgs_msg_dds__Setpoint_ make_sample(sage_msgs_msg_dds__Setpoint_*, const std::string& origin,
                                         uint64_t seq, common::Time stamp) {
  auto m = transport::zeroed<sage_msgs_msg_dds__Setpoint_>();
  m.header.stamp = transport::to_msg(stamp);
  m.header.frame_id = transport::borrow(origin);
  m.trajectory_id = static_cast<uint32_t>(seq);
  return m;
}
Tagged decode(const sage_msgs_msg_dds__Setpoint_& m) {
  return {std::string(transport::view_string(m.header.frame_id)), m.trajectory_id,
          transport::from_msg(m.header.stamp)};
}

struct Options {
  std::string mode, topic, origin = "probe", expect_from;
  uint64_t count = 20, expect = 0;
  uint32_t wait_readers = 0;
  double rate_hz = 20.0, wait_s = 10.0, duration_s = 10.0;
};

common::Time wall_now() { return common::Time::from_chrono(std::chrono::system_clock::now()); }

double seconds_since(SteadyClock::time_point t0) {
  return std::chrono::duration<double>(SteadyClock::now() - t0).count();
}

// What a run prints and its exit code.
struct Outcome {
  nlohmann::json json;
  int code = 0;
};

template <class T>
Outcome publish(const transport::Participant& p, const transport::TopicDef<T>& def,
                const Options& o, SteadyClock::time_point t0) {
  transport::Writer<T> w(p, def);
  uint32_t matched_max = 0;
  std::optional<double> first_match_s;
  auto observe = [&] {
    const uint32_t m = w.raw().matched_readers();
    if (m > 0 && !first_match_s) first_match_s = seconds_since(t0);
    matched_max = std::max(matched_max, m);
  };
  nlohmann::json j = {{"mode", "pub"}, {"topic", def.name}, {"origin", o.origin}};
  auto finish = [&](int code) {
    j["written"] = w.raw().written();
    j["dropped"] = w.raw().dropped();
    j["matched_readers_max"] = matched_max;
    j["first_match_s"] = first_match_s ? nlohmann::json(*first_match_s) : nlohmann::json();
    return Outcome{j, code};
  };
  const auto wait_deadline = SteadyClock::now() + std::chrono::duration_cast<SteadyClock::duration>(
                                                      std::chrono::duration<double>(o.wait_s));
  while (o.wait_readers > 0 && !g_stop && w.raw().matched_readers() < o.wait_readers) {
    if (SteadyClock::now() >= wait_deadline) {
      observe();
      j["error"] = "fewer than " + std::to_string(o.wait_readers) + " readers matched";
      return finish(3);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const auto period = std::chrono::duration_cast<SteadyClock::duration>(
      std::chrono::duration<double>(1.0 / o.rate_hz));
  auto next = SteadyClock::now();
  for (uint64_t seq = 0; !g_stop && (o.count == 0 || seq < o.count); ++seq) {
    observe();
    T m = make_sample(static_cast<T*>(nullptr), o.origin, seq, wall_now());
    w.write(m);
    next += period;
    std::this_thread::sleep_until(next);
  }
  observe();
  // Reliable: let matched readers acknowledge everything before the writer goes away.
  dds_wait_for_acks(w.raw().get(), DDS_SECS(2));
  return finish(0);
}

template <class T>
Outcome subscribe(const transport::Participant& p, const transport::TopicDef<T>& def,
                  const Options& o, SteadyClock::time_point t0) {
  transport::Reader<T> r(p, def);
  std::map<std::string, uint64_t> received;
  std::map<std::string, std::set<uint64_t>> unique;
  std::map<std::string, std::vector<double>> latency_ms;
  uint32_t matched_max = 0;
  std::optional<double> first_match_s, first_sample_s;
  bool got_last = false;
  const auto deadline = t0 + std::chrono::duration_cast<SteadyClock::duration>(
                                 std::chrono::duration<double>(o.duration_s));
  auto end_at = SteadyClock::time_point::max();
  while (!g_stop && SteadyClock::now() < std::min(deadline, end_at)) {
    r.wait(std::chrono::milliseconds(50));
    const uint32_t m = r.raw().matched_writers();
    if (m > 0 && !first_match_s) first_match_s = seconds_since(t0);
    matched_max = std::max(matched_max, m);
    r.take([&](const T& msg, const dds_sample_info_t&) {
      const common::Time now = wall_now();
      const Tagged s = decode(msg);
      if (!first_sample_s) first_sample_s = seconds_since(t0);
      ++received[s.origin];
      unique[s.origin].insert(s.seq);
      latency_ms[s.origin].push_back((now - s.stamp).seconds() * 1e3);
      if (o.expect > 0 && s.origin == o.expect_from && s.seq + 1 == o.expect && !got_last) {
        got_last = true;
        end_at = SteadyClock::now() + std::chrono::milliseconds(300);
      }
    });
  }
  nlohmann::json rec = nlohmann::json::object(), uniq = nlohmann::json::object(),
                 p50 = nlohmann::json::object();
  for (auto& [origin, n] : received) {
    rec[origin] = n;
    uniq[origin] = unique[origin].size();
    auto& l = latency_ms[origin];
    std::nth_element(l.begin(), l.begin() + static_cast<std::ptrdiff_t>(l.size() / 2), l.end());
    p50[origin] = l[l.size() / 2];
  }
  nlohmann::json j = {{"mode", "sub"},         {"topic", def.name},
                      {"received", rec},       {"unique", uniq},
                      {"latency_ms_p50", p50}, {"matched_writers_max", matched_max}};
  j["first_match_s"] = first_match_s ? nlohmann::json(*first_match_s) : nlohmann::json();
  j["first_sample_s"] = first_sample_s ? nlohmann::json(*first_sample_s) : nlohmann::json();
  j["got_last"] = got_last;
  return {j, o.expect == 0 || got_last ? 0 : 3};
}

template <class T>
Outcome run(const transport::Participant& p, const transport::TopicDef<T>& def, const Options& o,
            SteadyClock::time_point t0) {
  return o.mode == "pub" ? publish(p, def, o, t0) : subscribe(p, def, o, t0);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  auto log = common::logger("security-probe");
  Options o;
  transport::DomainOptions dds;
  try {
    dds = transport::DomainOptions::from_environment();
    dds.consume_flags(args);
    for (common::ArgCursor a(args); a.next();) {
      if (a.is_help()) {
        std::cout << kHelp;
        return 0;
      } else if ((a.is("pub") || a.is("sub")) && o.mode.empty()) {
        o.mode = a.current();
      } else if (a.is("--topic")) {
        o.topic = a.value();
      } else if (a.is("--count")) {
        o.count = std::stoull(a.value());
      } else if (a.is("--rate-hz")) {
        o.rate_hz = std::stod(a.value());
      } else if (a.is("--origin")) {
        o.origin = a.value();
      } else if (a.is("--wait-readers")) {
        o.wait_readers = static_cast<uint32_t>(std::stoul(a.value()));
      } else if (a.is("--wait-s")) {
        o.wait_s = std::stod(a.value());
      } else if (a.is("--duration-s")) {
        o.duration_s = std::stod(a.value());
      } else if (a.is("--expect-from")) {
        o.expect_from = a.value();
      } else if (a.is("--expect")) {
        o.expect = std::stoull(a.value());
      } else {
        a.unknown();
      }
    }
    if (o.mode.empty()) throw std::invalid_argument("pub or sub is required (see --help)");
    if (o.topic.empty()) throw std::invalid_argument("--topic is required (see --help)");
    if (!(o.rate_hz > 0.0 && o.rate_hz <= 1000.0)) {
      throw std::invalid_argument("--rate-hz must be in (0, 1000]");
    }
    if (!(o.wait_s >= 0.0) || !(o.duration_s >= 0.0)) {
      throw std::invalid_argument("--wait-s and --duration-s must be >= 0");
    }
    if (o.expect > 0 && o.expect_from.empty()) {
      throw std::invalid_argument("--expect needs --expect-from");
    }
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return 2;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  namespace t = transport::topics;
  const auto t0 = SteadyClock::now();
  try {
    transport::Participant p(dds);
    Outcome out;
    if (o.topic == t::kOdometry.name) {
      out = run(p, t::kOdometry, o, t0);
    } else if (o.topic == t::kMissionCommand.name) {
      out = run(p, t::kMissionCommand, o, t0);
    } else if (o.topic == t::kSetpoint.name) {
      out = run(p, t::kSetpoint, o, t0);
    } else {
      log->error("--topic {}: not one of the probe's topics (see --help)", o.topic);
      return 2;
    }
    std::cout << out.json.dump() << std::endl;
    if (out.code != 0) log->error("{}", out.json.dump());
    return out.code;
  } catch (const transport::DdsError& e) {
    const bool refused = e.code() == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY;
    std::cout << nlohmann::json{{"mode", o.mode},
                                {"topic", o.topic},
                                {"refused", refused},
                                {"error", e.what()}}
                     .dump()
              << std::endl;
    log->error("{}{}", e.what(), refused ? " (refused by DDS Security)" : "");
    return refused ? 4 : 1;
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return 1;
  }
}
