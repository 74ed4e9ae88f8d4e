// What sage-view's console page is sent, and what it sends back (docs/viewer.md). Core, no
// DDS: the node converts DDS messages to these JSON texts and the page's requests to mission
// commands here, where the unit tests reach them.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "components/common/result.h"
#include "components/mapping/octomap_io.h"
#include "components/mission/mission.h"

namespace sage::view {

// RFC 4648 base64 (with padding).
std::string base64(std::span<const uint8_t> bytes);

// The occupied leaves of a map as {"resolution_m", "count", "boxes": [x, y, z, size, ...]}
// (box centre and edge, m, world ENU), at most max_boxes (the rest counted in "dropped").
std::string map_json(std::span<const mapping::OctomapLeafBox> leaves, double resolution_m,
                     size_t max_boxes = 200000);

// The vehicle's pose: {"t", "x", "y", "z", "yaw"} (s, m, rad).
std::string pose_json(double t_s, const Eigen::Vector3d& p_m, double yaw_rad);

// The console's query box: {"text": "door:2", "mode": "add" | "set" | "remove"} (mode default
// "add") into the MissionCommand it asks for. Errors: not JSON, no text, a bad query (as
// mission::parse_query), an unknown mode.
common::Result<mission::MissionRequest> query_request(std::string_view payload);

// The JSON Schema the console's query channel is advertised with.
std::string_view query_schema();

}  // namespace sage::view
