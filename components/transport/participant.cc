#include "components/transport/participant.h"

#include <cstdlib>
#include <map>
#include <mutex>
#include <stdexcept>

namespace sage::transport {
namespace {

uint32_t parse_domain(std::string_view s, std::string_view source) {
  if (s.empty()) throw std::invalid_argument(std::string(source) + ": empty domain id");
  uint64_t v = 0;
  for (char c : s) {
    if (c < '0' || c > '9' || v > 1000) {
      throw std::invalid_argument(std::string(source) + ": domain id '" + std::string(s) +
                                  "' is not an integer in 0..232");
    }
    v = v * 10 + static_cast<uint64_t>(c - '0');
  }
  if (v > 232) {
    throw std::invalid_argument(std::string(source) + ": domain id " + std::to_string(v) +
                                " out of range 0..232");
  }
  return static_cast<uint32_t>(v);
}

bool valid_tag(std::string_view t) {
  for (char c : t) {
    bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
              c == '-' || c == '_' || c == '.';
    if (!ok) return false;
  }
  return true;
}

struct DomainRegistry {
  std::mutex mu;
  std::map<uint32_t, std::pair<std::string, std::weak_ptr<Entity>>> domains;
};

DomainRegistry& registry() {
  static DomainRegistry r;
  return r;
}

std::shared_ptr<Entity> acquire_domain(const DomainOptions& o) {
  auto& reg = registry();
  std::lock_guard<std::mutex> lock(reg.mu);
  const std::string config = o.cyclone_config();
  auto it = reg.domains.find(o.domain_id);
  if (it != reg.domains.end()) {
    if (auto existing = it->second.second.lock()) {
      if (it->second.first != config) {
        throw std::invalid_argument("domain " + std::to_string(o.domain_id) +
                                    " already exists in this process with another configuration");
      }
      return existing;
    }
  }
  dds_entity_t d = dds_create_domain(o.domain_id, config.empty() ? nullptr : config.c_str());
  check(d, "dds_create_domain(" + std::to_string(o.domain_id) + ")");
  auto handle = std::make_shared<Entity>(d);
  reg.domains[o.domain_id] = {config, handle};
  return handle;
}

}  // namespace

DomainOptions DomainOptions::from_environment() {
  DomainOptions o;
  if (const char* d = std::getenv("SAGE_DDS_DOMAIN"); d && *d) {
    o.domain_id = parse_domain(d, "SAGE_DDS_DOMAIN");
  }
  if (const char* t = std::getenv("SAGE_DDS_TAG")) o.tag = t;
  if (const char* c = std::getenv("SAGE_DDS_CONFIG")) o.config_uri = c;
  if (!valid_tag(o.tag)) {
    throw std::invalid_argument("SAGE_DDS_TAG '" + o.tag + "' may only contain [A-Za-z0-9._-]");
  }
  return o;
}

void DomainOptions::consume_flags(std::vector<std::string>& args) {
  std::vector<std::string> rest;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&](std::string_view flag) -> std::string {
      if (i + 1 >= args.size()) throw std::invalid_argument(std::string(flag) + " needs a value");
      return args[++i];
    };
    if (a == "--domain") {
      domain_id = parse_domain(value("--domain"), "--domain");
    } else if (a == "--tag") {
      tag = value("--tag");
      if (!valid_tag(tag)) throw std::invalid_argument("--tag may only contain [A-Za-z0-9._-]");
    } else if (a == "--dds-config") {
      config_uri = value("--dds-config");
    } else {
      rest.push_back(a);
    }
  }
  args.swap(rest);
}

std::string DomainOptions::cyclone_config() const {
  // Cyclone accepts a comma-separated list of file URIs and XML fragments; later
  // entries override earlier ones. Base: explicit profile, else CYCLONEDDS_URI.
  std::string cfg = config_uri;
  if (cfg.empty()) {
    if (const char* env = std::getenv("CYCLONEDDS_URI")) cfg = env;
  }
  if (!tag.empty()) {
    if (!cfg.empty()) cfg += ",";
    cfg += "<CycloneDDS><Domain id=\"any\"><Discovery><Tag>" + tag +
           "</Tag></Discovery></Domain></CycloneDDS>";
  }
  return cfg;
}

std::string DomainOptions::describe() const {
  return "domain " + std::to_string(domain_id) + ", tag '" + (tag.empty() ? "(none)" : tag) +
         "', config " + (config_uri.empty() ? "(CYCLONEDDS_URI or defaults)" : config_uri);
}

Participant::Participant(const DomainOptions& options)
    : options_(options), domain_(acquire_domain(options)) {
  participant_ = Entity(check(dds_create_participant(options_.domain_id, nullptr, nullptr),
                              "dds_create_participant"));
}

Participant::~Participant() {
  participant_.reset();
  domain_.reset();
}

}  // namespace sage::transport
