// Domain + participant. The domain id, discovery tag and Cyclone XML profile
// come from the environment (SAGE_DDS_DOMAIN, SAGE_DDS_TAG, SAGE_DDS_CONFIG) or
// from flags (--domain, --tag, --dds-config), flags winning.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "components/transport/dds.h"

namespace sage::transport {

struct DomainOptions {
  uint32_t domain_id = 0;   // DDS domain id, 0..232
  std::string tag;          // Cyclone discovery tag; empty = untagged (ROS 2 / Fast DDS visible)
  std::string config_uri;   // Cyclone config: file:// URI or inline XML; empty = CYCLONEDDS_URI / defaults

  // Reads SAGE_DDS_DOMAIN, SAGE_DDS_TAG, SAGE_DDS_CONFIG. Throws std::invalid_argument
  // on a malformed domain id.
  static DomainOptions from_environment();
  // Removes --domain N, --tag T, --dds-config URI from args and applies them.
  // Throws std::invalid_argument on a missing or malformed value.
  void consume_flags(std::vector<std::string>& args);
  // The Cyclone configuration string handed to dds_create_domain.
  std::string cyclone_config() const;
  std::string describe() const;
};

// A DDS participant on a domain created with the project's configuration.
// Several participants in one process share the domain (refcounted).
class Participant {
 public:
  explicit Participant(const DomainOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  dds_entity_t get() const { return participant_.get(); }
  const DomainOptions& options() const { return options_; }

 private:
  DomainOptions options_;
  std::shared_ptr<Entity> domain_;
  Entity participant_;
};

}  // namespace sage::transport
