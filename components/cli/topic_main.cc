// sage-topic: list SAGE's DDS topics and echo any of them, type-aware (like
// `ros2 topic echo`). Large arrays print as summaries with their sizes.
#include <algorithm>
#include <chrono>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>
#include <string>
#include <vector>

#include "components/transport/endpoint.h"
#include "components/transport/participant.h"
#include "components/transport/topics.h"
#include "sage_msgs/printers.h"
#include "sage_msgs/reflection.h"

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

int cmd_list(const transport::DomainOptions& dds, const std::vector<std::string>& args) {
  bool markdown = false, live = false;
  double wait_s = 2.0;
  for (size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--markdown") {
      markdown = true;
    } else if (args[i] == "--live") {
      live = true;
    } else if (args[i] == "--wait-s" && i + 1 < args.size()) {
      wait_s = std::stod(args[++i]);
    } else {
      throw std::invalid_argument("list: unknown option '" + args[i] + "'");
    }
  }
  if (markdown) {
    std::cout << "| topic | type | QoS | rate | producers | consumers | content |\n"
              << "|---|---|---|---|---|---|---|\n";
    for (const auto& t : transport::all_topics()) {
      std::cout << "| `" << t.name << "` | `" << t.type_name << "` | " << transport::to_string(t.qos)
                << " | " << t.rate << " | " << t.producers << " | " << t.consumers << " | "
                << t.description << " |\n";
    }
    std::cout << "\nQoS profiles:\n\n";
    for (auto q : {transport::QosProfile::kSensor, transport::QosProfile::kStream,
                   transport::QosProfile::kLatched, transport::QosProfile::kCommand}) {
      std::cout << "- `" << transport::to_string(q) << "`: " << transport::describe(q) << "\n";
    }
    return 0;
  }
  std::map<std::string, std::pair<std::string, int>> writers;
  if (live) {
    transport::Participant p(dds);
    writers = discover_writers(p, std::chrono::milliseconds(static_cast<int>(wait_s * 1000)));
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
                << (it == writers.end() ? "0 writers" : std::to_string(it->second.second) + " writers");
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

int cmd_echo(const transport::DomainOptions& dds, const std::vector<std::string>& args) {
  if (args.empty()) throw std::invalid_argument("echo: which topic? (see 'sage-topic list')");
  std::string topic = args[0];
  if (topic.rfind("rt/", 0) != 0 && topic.rfind('/', 0) == 0) topic = "rt" + topic;  // ROS name
  uint64_t count = 0;
  bool json = false;
  double timeout_s = 10;
  msgs::PrintOptions opts;
  for (size_t i = 1; i < args.size(); ++i) {
    auto next = [&]() -> std::string {
      if (i + 1 >= args.size()) throw std::invalid_argument(args[i] + " needs a value");
      return args[++i];
    };
    if (args[i] == "--count") {
      count = std::stoull(next());
    } else if (args[i] == "--json") {
      json = true;
    } else if (args[i] == "--timeout-s") {
      timeout_s = std::stod(next());
    } else if (args[i] == "--max-array") {
      opts.max_array_elements = std::stoul(next());
    } else {
      throw std::invalid_argument("echo: unknown option '" + args[i] + "'");
    }
  }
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
    if (!reader.wait(std::chrono::milliseconds(200))) {
      if (std::chrono::steady_clock::now() - last > std::chrono::duration<double>(timeout_s)) {
        std::cerr << "sage-topic: no sample on " << topic << " for " << timeout_s << " s (writers "
                  << reader.matched_writers() << "; is a publisher running on "
                  << dds.describe() << "?)\n";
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
  std::vector<std::string> args(argv + 1, argv + argc);
  try {
    auto dds = transport::DomainOptions::from_environment();
    dds.consume_flags(args);
    if (args.empty() || args[0] == "-h" || args[0] == "--help" || args[0] == "help") {
      std::cout << kHelp;
      return args.empty() ? 1 : 0;
    }
    const std::string verb = args[0];
    args.erase(args.begin());
    if (verb == "list") return cmd_list(dds, args);
    if (verb == "echo") return cmd_echo(dds, args);
    throw std::invalid_argument("unknown verb '" + verb + "' (list | echo)");
  } catch (const std::exception& e) {
    std::cerr << "sage-topic: " << e.what() << "\n";
    return 2;
  }
}
