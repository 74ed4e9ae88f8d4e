// sage-topic: list SAGE's DDS topics and echo any of them, type-aware (like
// `ros2 topic echo`). Large arrays print as summaries with their sizes.
#include <algorithm>
#include <chrono>
#include <initializer_list>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "sage_msgs/printers.h"
#include "sage_msgs/reflection.h"

#include "components/common/args.h"
#include "components/common/stop_signal.h"
#include "components/transport/endpoint.h"
#include "components/transport/node_main.h"
#include "components/transport/participant.h"
#include "components/transport/topics.h"

namespace {

using namespace sage;  // NOLINT: a short main

constexpr const char* kHelp = R"(usage: sage-topic list [--markdown] [--live [--wait-s S]]
       sage-topic echo <topic> [--count N] [--json] [--timeout-s S] [--max-array N]
list    every SAGE topic: type, QoS profile, rate, producers -> consumers.
        --markdown prints the table of docs/messages.md; --live adds the number
        of writers discovered on the domain within --wait-s (default 2).
echo    subscribe and print samples (text like ros2 topic echo, or one JSON
        object per line with --json); stops after --count samples (default:
        until interrupted) or when nothing arrives for --timeout-s (exit 1).
        Arrays longer than --max-array (16) print as a summary with their size.
        Topics outside SAGE's table are resolved by discovery (type must be one
        of SAGE's message types).
DDS: --domain N --tag T --dds-config URI, or SAGE_DDS_DOMAIN/SAGE_DDS_TAG/SAGE_DDS_CONFIG.
)";

// Writers on the domain, by topic name -> (type name, count), from DCPSPublication.
std::map<std::string, std::pair<std::string, int>> discover_writers(
    const transport::Participant& p, std::chrono::milliseconds wait) {
  transport::Entity reader(transport::check(
      dds_create_reader(p.get(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
      "builtin publication reader"));
  std::map<std::string, std::pair<std::string, int>> found;
  const auto deadline = std::chrono::steady_clock::now() + wait;
  while (std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  void* buf[64] = {nullptr};
  dds_sample_info_t info[64];
  dds_return_t n;
  while ((n = dds_read(reader.get(), buf, info, 64, 64)) > 0) {
    for (dds_return_t i = 0; i < n; ++i) {
      if (!info[i].valid_data || info[i].instance_state != DDS_IST_ALIVE) continue;
      const auto* ep = static_cast<const dds_builtintopic_endpoint_t*>(buf[i]);
      auto& e = found[ep->topic_name];
      e.first = ep->type_name;
      e.second += 1;
    }
    dds_return_loan(reader.get(), buf, n);
    if (n < 64) break;
  }
  return found;
}

// Every verb's flags; which verb takes which is checked once the verb is known.
struct Options {
  std::vector<std::string> positional;  // the verb and its words
  std::vector<std::string> flags;       // the flags given, to check against the verb
  bool markdown = false, live = false, json = false;
  double wait_s = 2.0, timeout_s = 10.0;
  uint64_t count = 0;
  msgs::PrintOptions print;
};

bool parse_flag(common::ArgCursor& a, Options& o) {
  if (!a.current().empty() && a.current()[0] != '-') {
    o.positional.push_back(a.current());
    return true;
  }
  o.flags.push_back(a.current());
  if (a.is("--markdown")) {
    o.markdown = true;
  } else if (a.is("--live")) {
    o.live = true;
  } else if (a.is("--wait-s")) {
    o.wait_s = std::stod(a.value());
  } else if (a.is("--count")) {
    o.count = std::stoull(a.value());
  } else if (a.is("--json")) {
    o.json = true;
  } else if (a.is("--timeout-s")) {
    o.timeout_s = std::stod(a.value());
  } else if (a.is("--max-array")) {
    o.print.max_array_elements = std::stoul(a.value());
  } else {
    return false;
  }
  return true;
}

void check_flags(const std::string& verb, const Options& o,
                 std::initializer_list<std::string_view> allowed) {
  for (const auto& f : o.flags) {
    if (std::find(allowed.begin(), allowed.end(), f) == allowed.end())
      throw std::invalid_argument(verb + ": unknown option '" + f + "' (see --help)");
  }
}

int cmd_list(const transport::DomainOptions& dds, const Options& o) {
  check_flags("list", o, {"--markdown", "--live", "--wait-s"});
  if (o.positional.size() > 1)
    throw std::invalid_argument("list: unexpected argument '" + o.positional[1] + "'");
  const bool live = o.live;
  if (o.markdown) {
    std::cout << "| topic | type | QoS | rate | producers | consumers | content |\n"
              << "|---|---|---|---|---|---|---|\n";
    for (const auto& t : transport::all_topics()) {
      std::cout << "| `" << t.name << "` | `" << t.type_name << "` | "
                << transport::to_string(t.qos) << " | " << t.rate << " | " << t.producers << " | "
                << t.consumers << " | " << t.description << " |\n";
    }
    std::cout << "\nQoS profiles:\n\n";
    for (auto q : {transport::QosProfile::kSensor, transport::QosProfile::kStream,
                   transport::QosProfile::kLatched, transport::QosProfile::kRequests,
                   transport::QosProfile::kEvents, transport::QosProfile::kCommand}) {
      std::cout << "- `" << transport::to_string(q) << "`: " << transport::describe(q) << "\n";
    }
    return 0;
  }
  std::map<std::string, std::pair<std::string, int>> writers;
  if (live) {
    transport::Participant p(dds);
    writers = discover_writers(p, std::chrono::milliseconds(static_cast<int>(o.wait_s * 1000)));
  }
  size_t wn = 0, wt = 0;
  for (const auto& t : transport::all_topics()) {
    wn = std::max(wn, t.name.size());
    wt = std::max(wt, t.type_name.size());
  }
  for (const auto& t : transport::all_topics()) {
    std::cout << std::left << std::setw(static_cast<int>(wn) + 2) << t.name
              << std::setw(static_cast<int>(wt) + 2) << t.type_name << std::setw(9)
              << transport::to_string(t.qos);
    if (live) {
      auto it = writers.find(std::string(t.name));
      std::cout << std::setw(11)
                << (it == writers.end() ? "0 writers"
                                        : std::to_string(it->second.second) + " writers");
    }
    std::cout << t.producers << " -> " << t.consumers << "\n";
  }
  if (live) {
    for (const auto& [name, e] : writers) {
      if (!transport::find_topic(name) && name.rfind("DCPS", 0) != 0) {
        std::cout << std::left << std::setw(static_cast<int>(wn) + 2) << name
                  << std::setw(static_cast<int>(wt) + 2) << e.first << "(not a SAGE topic) "
                  << e.second << " writers\n";
      }
    }
  }
  return 0;
}

int cmd_echo(const transport::DomainOptions& dds, const Options& o) {
  check_flags("echo", o, {"--count", "--json", "--timeout-s", "--max-array"});
  if (o.positional.size() < 2)
    throw std::invalid_argument("echo: which topic? (see 'sage-topic list')");
  if (o.positional.size() > 2)
    throw std::invalid_argument("echo: unexpected argument '" + o.positional[2] + "'");
  std::string topic = o.positional[1];
  if (topic.rfind("rt/", 0) != 0 && topic.rfind('/', 0) == 0) topic = "rt" + topic;  // ROS name
  const uint64_t count = o.count;
  const bool json = o.json;
  const double timeout_s = o.timeout_s;
  const msgs::PrintOptions& opts = o.print;
  transport::Participant p(dds);
  const msgs::TypeInfo* type = nullptr;
  transport::QosProfile qos = transport::QosProfile::kSensor;
  if (const auto* t = transport::find_topic(topic)) {
    type = msgs::find_type(t->type_name);
    qos = t->qos;
  } else {
    // Not ours: find its type by discovery.
    auto writers = discover_writers(p, std::chrono::milliseconds(1500));
    auto it = writers.find(topic);
    if (it == writers.end()) {
      throw std::invalid_argument("'" + topic +
                                  "' is not a SAGE topic and no writer of it was discovered "
                                  "(see 'sage-topic list')");
    }
    type = msgs::find_type(it->second.first);
    if (!type) {
      throw std::invalid_argument("topic '" + topic + "' has type '" + it->second.first +
                                  "', which is not one of SAGE's message types");
    }
  }
  if (!type) throw std::logic_error("topic table names a type without reflection");
  transport::RawReader reader(p, type->descriptor, topic, qos);
  std::cerr << "sage-topic: echo " << topic << " [" << type->name << "] on " << dds.describe()
            << "\n";
  uint64_t got = 0;
  auto last = std::chrono::steady_clock::now();
  while (count == 0 || got < count) {
    if (common::stop_requested()) return got > 0 ? 0 : 1;  // Ctrl-C: what was printed stays
    if (!reader.wait(std::chrono::milliseconds(200))) {
      if (std::chrono::steady_clock::now() - last > std::chrono::duration<double>(timeout_s)) {
        std::cerr << "sage-topic: no sample on " << topic << " for " << timeout_s << " s (writers "
                  << reader.matched_writers() << "; is a publisher running on " << dds.describe()
                  << "?)\n";
        return got > 0 ? 0 : 1;
      }
      continue;
    }
    reader.take(
        [&](const void* s, const dds_sample_info_t&) {
          if (count != 0 && got >= count) return;
          ++got;
          if (json) {
            std::cout << msgs::to_json(*type, s, opts) << "\n";
          } else {
            std::cout << msgs::to_text(*type, s, opts) << "---\n";
          }
        },
        count == 0 ? 16 : count - got);
    std::cout.flush();
    last = std::chrono::steady_clock::now();
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  return transport::node_main(
      argc, argv, {"sage-topic", kHelp, transport::kExitUsage, transport::kExitFailure},
      [&](common::ArgCursor& a) { return parse_flag(a, o); },
      [&](const transport::DomainOptions& dds) {
        if (o.positional.empty() || o.positional[0] == "help") {
          std::cout << kHelp;
          return o.positional.empty() ? transport::kExitUsage : transport::kExitOk;
        }
        const std::string& verb = o.positional[0];
        if (verb == "list") return cmd_list(dds, o);
        if (verb == "echo") return cmd_echo(dds, o);
        throw std::invalid_argument("unknown verb '" + verb + "' (list | echo)");
      });
}
