// Space decomposition (FALCON's one-level "hierarchical grid", docs/falcon-reference.md §2):
// the task box is cut into cells, each cell into zones (the paper's subregions) by
// connected-component labelling of FREE and UNKNOWN samples; zones are the nodes of the
// connectivity graph and, once activated, of the coverage path.
//
//   Result<SpaceDecomposition> dec = SpaceDecomposition::create(config, map);
//   map.update_esdf();                                      // zones use the ESDF
//   Result<std::vector<CellId>> cells = dec->update(map, map.accumulated_update_box());
//   graph.update(map, *dec, *cells);
//   dec->activate(map, viewpoints, graph.holes());
//
// Cells. cell_size_m (5 m) in x and y, in whole voxels: c = round(cell_size_m / res), cell
// (ix, iy) covers voxels [c*ix, min(c*(ix+1), n) - 1] (the last one may be partial). z: one
// layer over the full height when two_d; else 2 (< 5 m), 3 (< 10 m), 4 (< 20 m) or
// floor(height / 5) layers, layer l covering voxels [l*nz/L, (l+1)*nz/L - 1]. Cell id =
// ix + nx*(iy + ny*iz). Neighbours: face-adjacent cells (4 in 2-D, 6 in 3-D).
//
// Samples. A global lattice of voxels with every index a multiple of sample_stride_voxels (2):
// 2-D: only the slice voxel layer at slice_height_m (1.0 m, world z), 8-neighbourhood in
// the slice; 3-D: the whole cell, 26-neighbourhood. A FREE sample is FREE with ESDF >
// free_clearance_m (0.5 m); an UNKNOWN sample is UNKNOWN. Two neighbouring samples of the same
// kind in the same cell are linked iff the stride-1 voxels strictly between them on the
// lattice diagonal (one voxel for stride 2: the midpoint) are of that kind too (FREE + ESDF
// > free_clearance_m, or UNKNOWN). So a FREE zone is a component of the clearance-eroded
// free space; the ESDF must be up to date (update() refuses a map with a pending ESDF box).
// This is FALCON's rule except that the clearance is also required of the samples
// themselves (FALCON tests it only on the intermediate voxels), so every free-zone sample
// has the clearance.
// Zones. Components with < min_zone_samples (10) samples are dropped, UNKNOWN components with
// < min_unknown_zone_fraction (10 %) of the cell's lattice samples too; of the rest the
// max_zones_per_cell (10) largest are kept (ties: smallest first sample index). Order: free
// zones first, then unknown, each by decreasing size (same tie rule); zone id = cell_id * 10 +
// index. Centre = the sample nearest to the centroid of the zone's sample centres (ties:
// smallest index). Zone ids of a cell are only stable until that cell is relabelled.
//
// Incremental: update(map, box) relabels the cells whose box intersects `box` grown by
// ceil(free_clearance_m / res) + 1 voxels (an OCCUPIED change can flip the ESDF > clearance
// test that far away) and returns their ids (ascending); the result equals a rebuild().
// `box` must cover every voxel whose state changed since the previous update (e.g. the
// map's accumulated update box). Relabelled cells lose their activation.
//
// Activation (§2 end): activate(map, viewpoints, holes) assigns each viewpoint to the free
// zone of its cell with the lowest PathCostModel time of the (shortened) path from the
// viewpoint to the zone centre (FREE voxels, bounded to the cell box; ties: lower index). The
// paths come from one VoxelAstar::search_many per free zone (from its centre to every
// viewpoint of the cell, reversed), on the astar grid (default 0.3 m conservative nodes, see
// voxel_astar.h). If every such time is > unreachable_cost_s (499 s; no path and caps count
// as unreachable) it goes to every free zone of the cell; a cell with one free zone needs no
// search. A free zone is active iff it owns viewpoints; its active centre is the mean of its
// viewpoints snapped to the nearest zone sample. UNKNOWN zones are active unless their id is
// in `hole_zones`; their active centre is the centre.
//
// Not thread-safe.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "components/common/config_fwd.h"
#include "components/common/result.h"
#include "components/mapping/voxel_map.h"
#include "components/planning/path_cost.h"
#include "components/planning/voxel_astar.h"

namespace sage::planning {

using CellId = uint32_t;
using ZoneId = uint32_t;
inline constexpr uint32_t kZoneIdsPerCell = 10;  // zone id = cell id * 10 + index
inline constexpr CellId cell_of_zone(ZoneId z) { return z / kZoneIdsPerCell; }

enum class ZoneKind : uint8_t { kFree, kUnknown };
std::string_view to_string(ZoneKind k);

struct SpaceDecompositionConfig {
  double cell_size_m = 5.0;                // x, y cell size (rounded to whole voxels)
  bool two_d = true;                       // one z layer and a single sample slice
  double slice_height_m = 1.0;             // world z of the 2-D sample slice
  int sample_stride_voxels = 2;            // lattice spacing
  double free_clearance_m = 0.5;           // FREE samples / links need ESDF > this
  int min_zone_samples = 10;               // smaller components are dropped
  double min_unknown_zone_fraction = 0.1;  // of the cell's lattice samples
  int max_zones_per_cell = 10;             // <= 10 (zone id scheme)
  double unreachable_cost_s = 499.0;       // activation: above this = unreachable
  VoxelAstarConfig astar = [] {            // activation searches; deterministic cap only
    VoxelAstarConfig c;
    c.max_expansions = 1000000;
    c.grid_step_m = 0.3;                 // 3 voxels at 0.1 m
    c.conservative_coarse_nodes = true;  // a node is open only if all its voxels are
    return c;
  }();
  PathCostConfig cost;
};
void declare_config(SpaceDecompositionConfig& c, common::ConfigDeclarer& d);

struct ViewpointRef {
  uint64_t frontier_id = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
};

struct Zone {
  ZoneId id = 0;
  CellId cell = 0;
  uint8_t index = 0;  // id - cell * 10
  ZoneKind kind = ZoneKind::kFree;
  Eigen::Vector3i centre_voxel = Eigen::Vector3i::Zero();
  Eigen::Vector3d centre_m = Eigen::Vector3d::Zero();  // centre of centre_voxel
  std::vector<uint32_t> samples;                       // linear voxel indices, ascending
  // Activation (see activate()).
  bool active = false;
  Eigen::Vector3d active_centre_m = Eigen::Vector3d::Zero();
  std::vector<uint64_t> frontier_ids;  // viewpoints owned (free zones), in input order

  size_t sample_count() const { return samples.size(); }
};

struct Cell {
  CellId id = 0;
  Eigen::Vector3i index = Eigen::Vector3i::Zero();  // (ix, iy, layer)
  mapping::VoxelBox box;                            // inclusive voxel box
  int layer = 0;
  std::vector<CellId> neighbours;  // face-adjacent, ascending
  uint32_t sample_count = 0;       // lattice samples in the cell (any state)
  std::vector<Zone> zones;         // free first, then unknown; zones[i].index == i
  int free_zone_count = 0;
};

struct ActivationResult {
  // Per input viewpoint: the free zones it was assigned to (empty: outside the task box or
  // no free zone in its cell).
  std::vector<std::vector<ZoneId>> assignments;
  int unreachable = 0;            // viewpoints assigned to every free zone of their cell
  int unassigned = 0;             // empty assignments
  uint64_t astar_expansions = 0;  // search-phase expansions
  uint64_t reach_visits = 0;      // reachability-pass node visits
  int searches = 0;               // A* / Dijkstra runs
};

class SpaceDecomposition {
 public:
  // `layout` fixes the grid (dims, origin, resolution); no zones until update()/rebuild().
  static common::Result<SpaceDecomposition> create(const SpaceDecompositionConfig& config,
                                                   const mapping::VoxelMap& layout);

  SpaceDecomposition(SpaceDecomposition&&) = default;
  SpaceDecomposition& operator=(SpaceDecomposition&&) = default;
  SpaceDecomposition(const SpaceDecomposition&) = delete;
  SpaceDecomposition& operator=(const SpaceDecomposition&) = delete;

  // Relabels the cells touched by `update_box` (see header); returns their ids. Errors: a
  // map of another layout, or a map whose ESDF has a pending box.
  common::Result<std::vector<CellId>> update(const mapping::VoxelMap& map,
                                             const mapping::VoxelBox& update_box);
  // Relabels every cell.
  common::Result<std::vector<CellId>> rebuild(const mapping::VoxelMap& map);

  // See header. Viewpoints outside the task box or with non-finite positions are unassigned.
  common::Result<ActivationResult> activate(const mapping::VoxelMap& map,
                                            const std::vector<ViewpointRef>& viewpoints,
                                            const std::vector<ZoneId>& hole_zones);

  const std::vector<Cell>& cells() const { return cells_; }
  const Cell& cell(CellId id) const { return cells_.at(id); }
  // nullptr if no such zone.
  const Zone* zone(ZoneId id) const;
  size_t zone_count() const;
  const Eigen::Vector3i& cell_grid_dims() const { return grid_; }
  int cell_size_voxels() const { return cell_voxels_; }

  std::optional<CellId> cell_of(const Eigen::Vector3d& p_world) const;
  // The zone labelling the lattice sample nearest to p inside p's cell (in 2-D the sample in
  // the slice nearest in x, y: a 2-D zone stands for its column); nullopt if that sample is
  // in no zone or p is outside the box.
  std::optional<ZoneId> zone_of(const Eigen::Vector3d& p_world) const;

  // The sample rules (for tests and callers): FREE with ESDF > clearance / UNKNOWN.
  bool is_free_sample(const mapping::VoxelMap& map, const Eigen::Vector3i& v) const;
  bool is_unknown_sample(const mapping::VoxelMap& map, const Eigen::Vector3i& v) const;

  const SpaceDecompositionConfig& config() const { return config_; }

 private:
  SpaceDecomposition(const SpaceDecompositionConfig& config, const mapping::VoxelMap& layout,
                     VoxelAstar astar, PathCostModel cost);

  common::Status check_map(const mapping::VoxelMap& map) const;
  void label_cell(const mapping::VoxelMap& map, Cell& cell);
  // Lattice range of a cell (inclusive, lattice coordinates).
  void lattice_range(const Cell& cell, Eigen::Vector3i& lo, Eigen::Vector3i& hi) const;
  size_t label_index(const Eigen::Vector3i& lattice) const;

  SpaceDecompositionConfig config_;
  Eigen::Vector3i dims_;  // map voxels
  Eigen::Vector3d origin_;
  double res_ = 0.1;
  int cell_voxels_ = 50;
  int slice_k_ = 0;                                    // 2-D slice voxel layer
  Eigen::Vector3i grid_ = Eigen::Vector3i::Ones();     // cells per axis
  Eigen::Vector3i lattice_ = Eigen::Vector3i::Ones();  // global lattice dims (z = 1 in 2-D)
  std::vector<Cell> cells_;
  std::vector<uint8_t> labels_;  // zone index per lattice sample, kNoZone if none
  VoxelAstar astar_;
  PathCostModel cost_;
  // Labelling scratch (reused).
  std::vector<int32_t> comp_;
  std::vector<uint8_t> kind_;
  std::vector<int32_t> queue_;
};

}  // namespace sage::planning
