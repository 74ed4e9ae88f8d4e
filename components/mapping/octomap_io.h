// OctoMap interop without linking OctoMap: the VoxelMap's occupancy as OctoMap's binary
// occupancy stream (octomap::OcTree::writeBinaryData, what octomap_msgs/Octomap carries
// with binary = true, id "OcTree") and as .bt files (octovis, octomap::OcTree(path)), and
// .bt files loaded back into a VoxelMap. Tests check the bytes against OctoMap itself.
//
// Grid alignment. OctoMap's tree (depth 16) has cells [key * res, (key + 1) * res) on each
// axis in world coordinates, key = floor(x / res) + 32768, i.e. aligned at 0. A VoxelMap's
// grid starts at the task-box min, which need not be a multiple of res. Voxel v maps to the
// octree cell containing its centre: key(v) = key_offset + v, with key_offset = floor(centre
// of voxel 0 / res + 1e-6) + 32768 per axis (a centre exactly on a cell boundary, box origin
// offset by half a voxel, goes to the upper cell). The exported map is therefore shifted by
// less than half a voxel per axis; loading uses the same mapping backwards, so export then
// load is the identity on states. The box must fit OctoMap's key range [0, 65535] per axis
// (+-3276.8 m at 0.1 m).
//
// Export: FREE voxels -> free leaves, OCCUPIED -> occupied leaves, UNKNOWN -> absent; the
// tree is fully pruned (a node whose 2^k-cube is entirely known with one state is one
// leaf, as octomap::OcTree::prune() leaves it). The root is never a leaf. An all-UNKNOWN
// map gives empty data (OctoMap writes nothing for a tree without root).
// Load: every leaf sets the state of each map voxel whose key lies in the leaf's cube
// (pruned coarse leaves cover all their voxels); voxels no leaf covers keep their state;
// leaves entirely outside the task box are ignored and counted. The whole stream is parsed
// and validated before the map is touched: a truncated or corrupt file leaves it unchanged.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "components/common/result.h"
#include "components/mapping/voxel_map.h"

namespace sage::mapping {

// OctoMap's fixed tree layout.
inline constexpr int kOctomapTreeDepth = 16;
inline constexpr int kOctomapKeyCenter = 32768;
inline constexpr std::string_view kOctomapTreeId = "OcTree";

struct OctomapBinary {
  std::string id{kOctomapTreeId};
  double resolution_m = 0.0;
  std::string data;         // writeBinaryData bytes
  uint64_t node_count = 0;  // nodes of the tree incl. root and inner nodes (.bt "size")
  int64_t free_leaves = 0;
  int64_t occupied_leaves = 0;
};

// Key of voxel (0, 0, 0); errors if the grid does not fit the key range.
common::Result<Eigen::Vector3i> octomap_key_offset(const VoxelMap& map);

common::Result<OctomapBinary> to_octomap_binary(const VoxelMap& map);

// Writes a standard .bt file (header + binary data); replaces `path` atomically.
common::Status export_bt(const VoxelMap& map, const std::string& path);

struct OctomapLoadStats {
  uint64_t node_count = 0;     // nodes parsed
  int64_t leaves = 0;          // leaves in the tree
  int64_t leaves_outside = 0;  // leaves with no voxel in the task box (ignored)
  int64_t leaves_clipped = 0;  // leaves partly outside the task box
  int64_t voxels_set = 0;      // map voxels written
};

// Applies a writeBinaryData stream of a tree with resolution `resolution_m` (must equal
// the map's within 1e-5 relative, as .bt headers print 6 digits). `expected_node_count`
// (the .bt "size"), if given, must match.
common::Status load_octomap_binary(std::string_view data, double resolution_m, VoxelMap& map,
                                   OctomapLoadStats* stats = nullptr,
                                   std::optional<uint64_t> expected_node_count = std::nullopt);

// Loads a .bt file written by OctoMap (or export_bt). Errors: missing / unreadable file,
// not a .bt file (e.g. an .ot file), tree id other than "OcTree", resolution different
// from the map's, truncated or corrupt data, node count different from the header's.
// The leaves of a binary OctoMap stream (what rt/sage/map/octomap carries) as metric boxes
// (world frame of the tree, m), without a VoxelMap: for viewers and reports. Errors: corrupt
// or truncated data, a resolution that is not positive and finite.
struct OctomapLeafBox {
  Eigen::Vector3d min_m = Eigen::Vector3d::Zero(), max_m = Eigen::Vector3d::Zero();
  bool occupied = false;  // else free
};
common::Result<std::vector<OctomapLeafBox>> octomap_leaf_boxes(std::string_view data,
                                                               double resolution_m);

common::Status load_bt(const std::string& path, VoxelMap& map, OctomapLoadStats* stats = nullptr);

}  // namespace sage::mapping
