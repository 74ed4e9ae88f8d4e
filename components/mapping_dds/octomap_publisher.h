// DDS adapter of the voxel map (not core): publishes the map's occupancy on
// rt/sage/map/octomap as octomap_msgs/Octomap (binary = true, id "OcTree", the bytes of
// octomap::OcTree::writeBinaryData, see components/mapping/octomap_io.h), rate-limited.
//
//   auto pub = OctomapPublisher::create(participant, {});      // 0.2 Hz, frame "world"
//   Result<bool> sent = (*pub)->maybe_publish(map, clock.now());  // each loop iteration
//
// maybe_publish() publishes when no map was published yet, when at least
// 1 / publish_rate_hz has passed since the last one, or when `now` is before it (the clock
// was restarted). A map without any known voxel is not published (the OctoMap stream of an
// empty tree is empty, which ROS' octomap_msgs::msgToMap cannot read) and does not use up
// the slot. The topic is latched: a viewer that starts later gets the last map.
#pragma once

#include <memory>
#include <string>

#include "components/common/config_fwd.h"
#include "components/common/result.h"
#include "components/common/time.h"
#include "components/mapping/voxel_map.h"
#include "components/transport/endpoint.h"
#include "components/transport/participant.h"
#include "components/transport/topics.h"

namespace sage::mapping {

struct OctomapPublisherConfig {
  double publish_rate_hz = 0.2;    // at most this many maps per second
  std::string frame_id = "world";  // header.frame_id (the map frame, world ENU)
};

void declare_config(OctomapPublisherConfig& c, common::ConfigDeclarer& d);

class OctomapPublisher {
 public:
  // Errors: invalid config, DDS failure creating the writer.
  static common::Result<std::unique_ptr<OctomapPublisher>> create(
      const transport::Participant& participant, const OctomapPublisherConfig& config);

  // Publishes `map` with header.stamp = now if due (see the header comment). true if a
  // sample was written; an error if the map cannot be encoded (task box beyond OctoMap's
  // key range) or the write was dropped.
  common::Result<bool> maybe_publish(const VoxelMap& map, common::Time now);
  // Publishes now, regardless of the rate (still skips an empty map: returns false).
  common::Result<bool> publish(const VoxelMap& map, common::Time now);

  uint64_t published() const { return published_; }
  const OctomapPublisherConfig& config() const { return config_; }
  transport::Writer<octomap_msgs_msg_dds__Octomap_>& writer() { return writer_; }

 private:
  OctomapPublisher(const transport::Participant& participant, const OctomapPublisherConfig& c);

  OctomapPublisherConfig config_;
  transport::Writer<octomap_msgs_msg_dds__Octomap_> writer_;
  common::Duration period_;
  bool any_ = false;
  common::Time last_;
  uint64_t published_ = 0;
};

}  // namespace sage::mapping
