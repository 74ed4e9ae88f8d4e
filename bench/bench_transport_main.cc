// sage-bench-transport: latency and throughput of 640x480 depth (16UC1) and RGB
// (rgb8) images through SAGE's transport, against ddsperf (cyclonedds-tools)
// with the same payload size, on the same machine and DDS profile, in the same run.
//
// Latency is half the round trip of a ping-pong between two processes, as ddsperf
// reports it. Throughput is samples/s received by a separate process while the
// writer publishes as fast as reliable flow control allows.
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "components/common/args.h"
#include "components/common/bench_report.h"
#include "components/common/log.h"
#include "components/transport/convert.h"
#include "components/transport/endpoint.h"
#include "components/process/process_group.h"

namespace {

using namespace sage;  // NOLINT: a short main
using Clock = std::chrono::steady_clock;

constexpr const char* kHelp = R"(usage: sage-bench-transport [--seconds S] [--out FILE.json] [--no-ddsperf]
Measures 640x480 depth (16UC1, 614400 B) and RGB (rgb8, 921600 B) images through
SAGE's transport between two processes, then ddsperf with the same payload size:
  latency     half round trip, p50 and p99 (ddsperf ping/pong reports the same)
  throughput  samples/s received (ddsperf pub/sub)
--seconds S   duration of each measurement (3)
Runs on a private DDS domain + tag with deploy/dds/localhost.xml.
)";

struct Payload {
  std::string name;
  common::Encoding encoding;
  uint32_t bytes() const { return 640u * 480u * common::bytes_per_pixel(encoding); }
};

common::Image make_image(const Payload& p) {
  auto img = common::Image::create(640, 480, p.encoding, common::Time::from_nanoseconds(1),
                                   "bench_optical");
  for (size_t i = 0; i < img.data.size(); ++i) img.data[i] = static_cast<uint8_t>(i * 31u);
  return img;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())));
  return v[i];
}

double median(std::vector<double> v) { return percentile(std::move(v), 0.5); }

// ---- child roles ----

// Echo every image from the payload topic back on rt/sage/diag/echo.
int run_pong(const transport::DomainOptions& dds, double seconds) {
  transport::Participant p(dds);
  transport::Reader<sensor_msgs_msg_dds__Image_> in(p, transport::topics::kDepth);
  transport::Writer<sensor_msgs_msg_dds__Image_> out(p, transport::topics::kBenchEcho);
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  while (Clock::now() < end) {
    if (!in.wait(std::chrono::milliseconds(100))) continue;
    in.take([&](const sensor_msgs_msg_dds__Image_& m, const dds_sample_info_t&) { out.write(m); });
  }
  return 0;
}

// Count images on the payload topic; print {"received": n, "rate_hz": r}.
int run_sink(const transport::DomainOptions& dds, double seconds) {
  transport::Participant p(dds);
  transport::Reader<sensor_msgs_msg_dds__Image_> in(p, transport::topics::kDepth);
  uint64_t n = 0;
  Clock::time_point first{}, last{};
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  while (Clock::now() < end) {
    if (!in.wait(std::chrono::milliseconds(100))) continue;
    in.take([&](const sensor_msgs_msg_dds__Image_& m, const dds_sample_info_t&) {
      if (m.data._length == 0) return;
      const auto now = Clock::now();
      if (n == 0) first = now;
      last = now;
      ++n;
    }, 64);
  }
  const double span = std::chrono::duration<double>(last - first).count();
  nlohmann::json j = {{"received", n}, {"rate_hz", n > 1 && span > 0 ? (n - 1) / span : 0.0}};
  std::cout << j.dump() << std::endl;
  return 0;
}

// ---- measurements in the parent ----

struct Latency {
  double p50_ms = 0, p99_ms = 0;
  size_t samples = 0;
};

Latency sage_latency(process::ProcessGroup& g, const transport::DomainOptions& dds,
                     const Payload& payload, double seconds) {
  auto& pong = g.start("sage-bench-transport", {"--role", "pong", "--seconds",
                                                std::to_string(seconds + 15)});
  transport::Participant p(dds);
  transport::Writer<sensor_msgs_msg_dds__Image_> ping(p, transport::topics::kDepth);
  transport::Reader<sensor_msgs_msg_dds__Image_> echo(p, transport::topics::kBenchEcho);
  if (!ping.wait_for_readers(1, std::chrono::seconds(15)) ||
      !echo.wait_for_writers(1, std::chrono::seconds(15))) {
    throw std::runtime_error("pong process did not match: " + pong.stderr_text());
  }
  auto img = make_image(payload);
  std::vector<double> half_rtt_ms, window, window_p99;
  auto window_start = Clock::now();
  const auto warmup_end = Clock::now() + std::chrono::milliseconds(500);
  const auto end = warmup_end + std::chrono::duration<double>(seconds);
  int64_t seq = 0;
  while (Clock::now() < end) {
    img.stamp = common::Time::from_nanoseconds(++seq);
    const auto t0 = Clock::now();
    ping.write(transport::borrow_msg(img));
    bool got = false;
    while (!got && Clock::now() - t0 < std::chrono::seconds(2)) {
      echo.wait(std::chrono::milliseconds(100));
      echo.take([&](const sensor_msgs_msg_dds__Image_& m, const dds_sample_info_t&) {
        if (transport::from_msg(m.header.stamp).nanoseconds() == seq) got = true;
      });
    }
    const auto t1 = Clock::now();
    if (got && t0 > warmup_end) {
      const double v = std::chrono::duration<double, std::milli>(t1 - t0).count() / 2;
      half_rtt_ms.push_back(v);
      window.push_back(v);
    }
    // ddsperf prints percentiles per 1 s window; report the median of those, as it does.
    if (t1 - window_start >= std::chrono::seconds(1)) {
      if (!window.empty()) window_p99.push_back(percentile(window, 0.99));
      window.clear();
      window_start = t1;
    }
  }
  pong.terminate();
  return {median(half_rtt_ms), median(window_p99), half_rtt_ms.size()};
}

struct Throughput {
  double rate_hz = 0;
  uint64_t dropped = 0, written = 0;
};

Throughput sage_throughput(process::ProcessGroup& g, const transport::DomainOptions& dds,
                       const Payload& payload, double seconds) {
  auto& sink = g.start("sage-bench-transport", {"--role", "sink", "--seconds",
                                                std::to_string(seconds + 2)});
  transport::Participant p(dds);
  transport::Writer<sensor_msgs_msg_dds__Image_> w(p, transport::topics::kDepth);
  if (!w.wait_for_readers(1, std::chrono::seconds(15))) {
    throw std::runtime_error("sink process did not match: " + sink.stderr_text());
  }
  auto img = make_image(payload);
  const auto end = Clock::now() + std::chrono::duration<double>(seconds);
  while (Clock::now() < end) w.write(transport::borrow_msg(img));
  Throughput out{0, w.raw().dropped(), w.raw().written()};
  auto r = sink.wait(std::chrono::seconds(static_cast<int>(seconds) + 20));
  if (!r) throw std::runtime_error("sink did not finish");
  std::istringstream in(sink.stdout_text());
  std::string line;
  double rate = 0;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '{') rate = nlohmann::json::parse(line)["rate_hz"];
  }
  out.rate_hz = rate;
  return out;
}

std::string run_capture(const std::string& cmd) {
  std::array<char, 4096> buf{};
  std::string out;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(cmd.c_str(), "r"), pclose);
  if (!pipe) throw std::runtime_error("popen failed: " + cmd);
  while (fgets(buf.data(), buf.size(), pipe.get())) out += buf.data();
  return out;
}

std::string ddsperf_env(const process::PrivateDdsEnv& env) {
  return "CYCLONEDDS_URI='" + env.config_uri + "' SAGE_DDS_TAG='" + env.tag + "' ";
}

// ddsperf ping/pong: per-second lines "... size S mean Xus min Xus 50% Xus 90% Xus 99% Xus ...".
std::optional<Latency> ddsperf_latency(const process::PrivateDdsEnv& env, uint32_t bytes,
                                       double seconds) {
  const int dur = static_cast<int>(seconds) + 2;
  const std::string e = ddsperf_env(env), d = " -i " + std::to_string(env.domain_id);
  const std::string cmd = "(" + e + "timeout " + std::to_string(dur + 10) + " ddsperf" + d +
                          " -D " + std::to_string(dur + 2) + " pong >/dev/null 2>&1 &); sleep 0.5; " +
                          e + "timeout " + std::to_string(dur + 10) + " ddsperf" + d + " -D " +
                          std::to_string(dur) + " ping size " + std::to_string(bytes) + " 2>&1";
  const std::string out = run_capture(cmd);
  std::regex re(R"(50% ([0-9.]+)us 90% [0-9.]+us 99% ([0-9.]+)us .* cnt ([0-9]+))");
  std::vector<double> p50, p99;
  size_t cnt = 0;
  bool first = true;
  for (auto it = std::sregex_iterator(out.begin(), out.end(), re); it != std::sregex_iterator();
       ++it) {
    if (first) {  // skip the warm-up second, as for SAGE
      first = false;
      continue;
    }
    p50.push_back(std::stod((*it)[1]) / 1000.0);
    p99.push_back(std::stod((*it)[2]) / 1000.0);
    cnt += std::stoul((*it)[3]);
  }
  if (p50.empty()) return std::nullopt;
  return Latency{median(p50), median(p99), cnt};
}

// ddsperf pub/sub: per-second lines "... rate X kS/s ...".
std::optional<double> ddsperf_throughput(const process::PrivateDdsEnv& env, uint32_t bytes,
                                         double seconds) {
  const int dur = static_cast<int>(seconds) + 1;
  const std::string e = ddsperf_env(env), d = " -i " + std::to_string(env.domain_id);
  const std::string cmd = "(" + e + "timeout " + std::to_string(dur + 10) + " ddsperf" + d +
                          " -D " + std::to_string(dur + 1) + " pub size " + std::to_string(bytes) +
                          " >/dev/null 2>&1 &); " + e + "timeout " + std::to_string(dur + 10) +
                          " ddsperf" + d + " -D " + std::to_string(dur + 2) + " sub 2>&1";
  const std::string out = run_capture(cmd);
  std::regex re(R"(delta [0-9]+ lost [0-9]+ rate ([0-9.]+) kS/s)");
  std::vector<double> rates;
  for (auto it = std::sregex_iterator(out.begin(), out.end(), re); it != std::sregex_iterator();
       ++it) {
    const double r = std::stod((*it)[1]) * 1000.0;
    if (r > 0) rates.push_back(r);
  }
  if (rates.size() > 2) rates.erase(rates.begin());  // warm-up second
  if (rates.empty()) return std::nullopt;
  return median(rates);
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  double seconds = 3;
  std::string role, out_path;
  bool with_ddsperf = true;
  auto log = common::logger("bench-transport");
  try {
    auto dds = transport::DomainOptions::from_environment();
    dds.consume_flags(args);
    for (common::ArgCursor a(args); a.next();) {
      if (a.is_help()) {
        std::cout << kHelp;
        return 0;
      } else if (a.is("--seconds")) {
        seconds = std::stod(a.value());
      } else if (a.is("--out")) {
        out_path = a.value();
      } else if (a.is("--role")) {
        role = a.value();
      } else if (a.is("--no-ddsperf")) {
        with_ddsperf = false;
      } else {
        a.unknown();
      }
    }
    if (role == "pong") return run_pong(dds, seconds);
    if (role == "sink") return run_sink(dds, seconds);
    if (!role.empty()) throw std::invalid_argument("unknown role '" + role + "'");

    auto env = process::PrivateDdsEnv::make_private("bench_transport");
    env.apply_to_this_process();
    auto private_dds = transport::DomainOptions::from_environment();
    log->info("transport bench on {}; {} s per measurement", private_dds.describe(), seconds);

    common::BenchReport report("transport");
    for (const Payload& payload : {Payload{"depth_640x480_16UC1", common::Encoding::kDepth16UC1},
                                   Payload{"rgb_640x480_rgb8", common::Encoding::kRgb8}}) {
      log->info("{}: SAGE latency", payload.name);
      process::ProcessGroup g(env);
      Latency lat = sage_latency(g, private_dds, payload, seconds);
      log->info("{}: SAGE throughput", payload.name);
      const Throughput thr = sage_throughput(g, private_dds, payload, seconds);
      std::optional<Latency> dlat;
      std::optional<double> dthr;
      if (with_ddsperf) {
        log->info("{}: ddsperf ping/pong and pub/sub, {} bytes", payload.name, payload.bytes());
        dlat = ddsperf_latency(env, payload.bytes(), seconds);
        dthr = ddsperf_throughput(env, payload.bytes(), seconds);
        if (!dlat || !dthr) log->warn("ddsperf produced no figures (is cyclonedds-tools installed?)");
      }
      auto add = [&](std::string name, double value, std::string unit, common::Better better,
                     std::optional<double> base, std::string note) {
        common::BenchResult r;
        r.name = payload.name + "_" + std::move(name);
        r.value = value;
        r.unit = std::move(unit);
        r.better = better;
        if (with_ddsperf) {
          r.baseline_name = "ddsperf";
          r.baseline_value = base;
        }
        r.note = std::move(note);
        report.add(std::move(r));
      };
      add("latency_p50", lat.p50_ms, "ms", common::Better::kLower,
          dlat ? std::optional(dlat->p50_ms) : std::nullopt,
          "half round trip, " + std::to_string(lat.samples) + " round trips");
      add("latency_p99", lat.p99_ms, "ms", common::Better::kLower,
          dlat ? std::optional(dlat->p99_ms) : std::nullopt, "half round trip");
      add("throughput", thr.rate_hz, "samples/s", common::Better::kHigher, dthr,
          std::to_string(static_cast<int>(thr.rate_hz * payload.bytes() * 8 / 1e6)) +
              " Mb/s; writer " + std::to_string(thr.written) + " written, " +
              std::to_string(thr.dropped) + " timed out");
    }
    report.print_table(std::cout);
    if (!out_path.empty()) {
      report.write_json(out_path);
      std::cout << "wrote " << out_path << "\n";
    }
    return 0;
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return 1;
  }
}
