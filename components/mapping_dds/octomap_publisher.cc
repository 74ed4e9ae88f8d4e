#include "components/mapping_dds/octomap_publisher.h"

#include <cstring>
#include <exception>

#include "components/common/config.h"
#include "components/mapping/octomap_io.h"
#include "components/transport/convert.h"
#include "components/transport/sequence.h"

namespace sage::mapping {

using common::Error;
using common::Result;

void declare_config(OctomapPublisherConfig& c, common::ConfigDeclarer& d) {
  d.name("OctomapPublisherConfig");
  d.field("publish_rate_hz", c.publish_rate_hz, "Hz").in_range(1e-3, 100.0);
  d.field("frame_id", c.frame_id);
  d.check(!c.frame_id.empty(), "frame_id must not be empty");
}

Result<std::unique_ptr<OctomapPublisher>> OctomapPublisher::create(
    const transport::Participant& participant, const OctomapPublisherConfig& config) {
  if (common::Status s = common::validate(config); !s.ok()) {
    return Error{"OctomapPublisherConfig: " + s.error().message};
  }
  try {
    return std::unique_ptr<OctomapPublisher>(new OctomapPublisher(participant, config));
  } catch (const std::exception& e) {
    return Error{std::string("OctomapPublisher: ") + e.what()};
  }
}

OctomapPublisher::OctomapPublisher(const transport::Participant& participant,
                                   const OctomapPublisherConfig& c)
    : config_(c),
      writer_(participant, transport::topics::kOctomap),
      period_(common::Duration::from_seconds(1.0 / c.publish_rate_hz)) {}

Result<bool> OctomapPublisher::maybe_publish(const VoxelMap& map, common::Time now) {
  if (any_ && now >= last_ && now - last_ < period_) return false;
  return publish(map, now);
}

Result<bool> OctomapPublisher::publish(const VoxelMap& map, common::Time now) {
  Result<OctomapBinary> bin = to_octomap_binary(map);
  if (!bin.ok()) return Error{"OctomapPublisher: " + bin.error().message};
  if (bin->data.empty()) return false;
  auto m = transport::zeroed<octomap_msgs_msg_dds__Octomap_>();
  m.header.stamp = transport::to_msg(now);
  m.header.frame_id = transport::borrow(config_.frame_id);
  m.binary = true;
  m.id = transport::borrow(bin->id);
  m.resolution = bin->resolution_m;
  transport::borrow(m.data, reinterpret_cast<const int8_t*>(bin->data.data()), bin->data.size());
  if (writer_.write(m) == transport::WriteResult::kDropped) {
    return Error{"OctomapPublisher: write of a " + std::to_string(bin->data.size()) +
                 "-byte map timed out (dropped)"};
  }
  any_ = true;
  last_ = now;
  ++published_;
  return true;
}

}  // namespace sage::mapping
