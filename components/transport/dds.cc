#include "components/transport/dds.h"

#include <string>

namespace sage::transport {

DdsError::DdsError(std::string_view what, dds_return_t rc)
    : std::runtime_error(std::string(what) + ": " + dds_strretcode(rc) + " (" +
                         std::to_string(rc) + ")"),
      rc_(rc) {}

dds_return_t check(dds_return_t rc, std::string_view what) {
  if (rc < 0) throw DdsError(what, rc);
  return rc;
}

void Entity::reset() {
  if (e_ > 0) dds_delete(e_);
  e_ = 0;
}

}  // namespace sage::transport
