// Incremental frontier clusters with stable ids and sampled viewpoints (FALCON / FUEL
// frontier structure, docs/falcon-reference.md §4-5), over a mapping::VoxelMap.
//
//   Result<FrontierMap> fm = FrontierMap::create(FrontierConfig{}, map);
//   Result<VoxelBox> box = map.integrate_depth(depth, K, T_world_camera);
//   map.update_esdf();                              // viewpoints read the ESDF
//   Result<FrontierUpdateReport> r = fm->update(map, *box);
//   for (const Frontier* f : fm->frontiers()) plan(f->id, fm->best_viewpoint(*f, robot_m));
//
// Frontier voxel: FREE, at least one UNKNOWN 6-neighbour inside the grid (neighbours outside
// the grid do not count), centre z >= ground + ground_clearance, not within
// layer_boundary_margin of a cell-layer boundary, not within top_margin of the task-box top.
//
// Clusters (a canonical function of the frontier voxel set): a 26-connected component with
// <= cluster_min voxels is one "tiny" cluster (kept, never planned on). A larger component is
// cut into blocks: its parts connected within one xy split tile (squares of
// round(split_tile_xy_m / res) voxels from the grid origin, like the 5 m cells of the space
// decomposition, so each regular frontier lies in one cell; 0 = no tiles). Each block is split
// recursively in two by the plane through its voxel mean normal to the first principal xy axis of
// its downsampled cells (leaf = downsample_leaf voxels), while any downsampled cell is farther (xy)
// than cluster_size_xy_m from the piece's mean. Tiles keep that split local: without them one
// change re-cuts a whole component. Every statistic is computed from the voxel set sorted by linear
// index (integer sums), so the clusters after any update sequence equal those of a from-scratch
// rebuild (ids aside).
//
// Update (exact, per voxel rather than per cluster box): inside the update box, voxels whose
// state differs from the one seen at the previous update (a copy is kept, 1 byte per voxel)
// and their 6-neighbours are re-classified. A block is regrown (its clusters removed, BFS
// from the changed voxels) when one of its voxels stopped being a frontier or a new frontier
// voxel joins it; a tiny component when a new voxel touches it; a component whose size crosses
// cluster_min is regrown as a whole. Other clusters are kept untouched.
//
// Stable ids: each new cluster inherits the id of the removed cluster with which it shares
// the most voxels; greedy over (overlap desc, old id asc, new cluster's first voxel asc), each
// old id used at most once. Optionally (id_inherit_distance_m) an unmatched new cluster then
// inherits from an unmatched removed one whose mean lies within that distance (greedy by
// distance). Otherwise a fresh id, monotonically increasing, never reused. Tiny clusters have
// ids too (a frontier that shrinks below cluster_min and regrows keeps its id).
//
// Viewpoints (regular clusters only): rings at the cluster mean height, radii
// viewpoint_radii_m, angles -180 deg + k * step. A candidate is valid if inside the task box,
// on FREE and with no UNKNOWN voxel within +-floor(unknown_clearance / res) voxels in xy and
// +-unknown_clearance_z_voxels in z; ESDF < obstacle_clearance_m puts it on the fallback list
// (used only when no regular candidate survives). Yaw = circular mean of the bearings to the
// downsampled cells. visib_num = cells inside the level pinhole frustum (hfov x vfov, range)
// whose segment from the candidate crosses no OCCUPIED / UNKNOWN voxel (Amanatides-Woo, the
// cell's own voxel ignored); must exceed min_visib_num. Unknown-ray filter: 7x7 rays to the far
// plane at camera_range_m, UNKNOWN voxels counted up to the first OCCUPIED one; keep candidates
// with score >= mean + k sd. Sorted by (visib desc, unknown score desc, candidate index asc);
// up to top_view_num with visib_num > top_view_visib_ratio x best. No viewpoint -> "dormant".
// Viewpoints are computed for new clusters only. When a voxel changes state inside the
// viewpoint region (box grown by the largest radius + clearance) of a kept cluster (or of a
// regrown one with unchanged voxels), a dormant cluster is recomputed (revisited); otherwise
// its viewpoints are re-validated (positions that became invalid or near an obstacle are
// dropped; recomputed if none is left), or recomputed if refresh_kept_viewpoints is set.
// visib_num of a kept viewpoint can therefore be stale; FALCON keeps them unchecked.
//
// The map must be the one given to create() (same layout), every update box since the map
// was created must be passed to update() (for a map that already had content, or after missed
// boxes, call rebuild()), and the ESDF must be current (update() rejects a map with a pending
// ESDF box). Memory: 6 bytes per voxel (owner slot, flags, last seen state). Not thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "components/common/config_fwd.h"
#include "components/common/geometry.h"
#include "components/common/result.h"
#include "components/mapping/voxel_map.h"

namespace sage::planning {

struct FrontierConfig {
  // ---- frontier voxels
  std::optional<double> ground_height_m;   // unset = task box min z
  double ground_clearance_m = 0.1;         // skip voxel centres below ground + this
  std::vector<double> layer_boundaries_m;  // cell-layer boundary heights; empty = one layer
  double layer_boundary_margin_m = 0.1;    // skip centres closer than this to a boundary
  double top_margin_m = 0.1;               // skip centres above task-box top - this
  // ---- clusters
  int cluster_min_voxels = 100;                 // components with <= this many voxels are tiny
  double coarse_resolution_m = 0.15;            // resolution above this counts as coarse
  double coarse_cluster_min_scale = 0.5;        // cluster_min x this at coarse resolution
  double cluster_size_xy_m = 2.5;               // split while a cell is farther from the mean
  double split_tile_xy_m = 5.0;                 // clusters never cross these xy tiles (0 = off)
  int downsample_leaf_voxels = 3;               // downsample leaf = this x resolution
  std::optional<double> id_inherit_distance_m;  // unset = inherit by voxel overlap only
  // ---- viewpoints
  std::vector<double> viewpoint_radii_m{1.5, 1.5 + 1.0 / 3.0, 1.5 + 2.0 / 3.0, 2.5};
  double viewpoint_angle_step_deg = 15.0;
  double unknown_clearance_m = 0.21;   // no UNKNOWN within this (xy) of a candidate
  int unknown_clearance_z_voxels = 1;  // ... and this many voxels in z
  double obstacle_clearance_m = 0.5;   // ESDF below this -> fallback candidate
  double camera_hfov_deg = 90.0;       // EPEE camera: 640 x 480, f = 320 px
  double camera_vfov_deg = 73.74;
  double camera_range_m = 5.0;            // frustum range and unknown-ray far plane
  int min_visib_num = 15;                 // visib_num must exceed this
  double coarse_visib_scale = 0.8;        // min_visib_num x this at coarse resolution
  int unknown_rays_per_side = 7;          // 7 x 7 rays for the unknown-ray filter
  double unknown_filter_sd_factor = 0.0;  // keep score >= mean + this x sd
  int top_view_num = 15;                  // viewpoints kept per frontier
  double top_view_visib_ratio = 0.8;      // kept if visib_num > this x best
  double min_robot_distance_m = 0.5;      // best viewpoint at least this far from robot
  bool refresh_kept_viewpoints = false;   // recompute (not just re-validate) kept clusters'
                                          // viewpoints when their region changed
};

void declare_config(FrontierConfig& c, common::ConfigDeclarer& d);

using FrontierId = int64_t;
inline constexpr FrontierId kNoFrontier = -1;

struct Viewpoint {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;          // ENU, counter-clockwise from +x
  int visib_num = 0;             // visible downsampled cells
  int unknown_score_voxels = 0;  // UNKNOWN voxels on the 7x7 rays
  bool near_obstacle = false;    // from the fallback list
  int candidate_index = 0;       // radius_index x angles + angle_index
};

struct Frontier {
  FrontierId id = kNoFrontier;
  std::vector<Eigen::Vector3i> voxels;               // sorted by linear index
  Eigen::Vector3d mean_m = Eigen::Vector3d::Zero();  // mean of voxel centres
  mapping::VoxelBox box;                             // voxel index bounds
  common::AxisAlignedBox box_m;                      // metric bounds (voxel faces)
  std::vector<Eigen::Vector3d> downsampled_m;        // leaf-cell centroids, sorted by cell
  bool tiny = false;
  bool dormant = false;               // regular cluster without a viewpoint
  std::vector<Viewpoint> viewpoints;  // best first; empty when tiny or dormant
  uint64_t first_update = 0;          // update() counter (1-based) when the id appeared
  uint64_t last_changed_update = 0;   // update() counter when the voxel set last changed
  uint64_t viewpoints_update = 0;     // update() counter when viewpoints were computed
  double changed_fraction = 0.0;      // of the previous voxels, the fraction not kept by the
                                      // last update (1 for a fresh id, 0 if untouched)
  int64_t previous_voxel_count = 0;   // voxel count before the last update (0 for a fresh id)

  size_t voxel_count() const { return voxels.size(); }
};

// Per-update summary (no timings; deterministic).
struct FrontierUpdateReport {
  uint64_t update_index = 0;
  std::vector<FrontierId> added;     // ids that entered frontiers() (fresh or no longer tiny)
  std::vector<FrontierId> removed;   // ids that left frontiers() (gone or now tiny)
  std::vector<FrontierId> changed;   // ids in frontiers() before and after, voxel set changed
  int64_t scanned_voxels = 0;        // voxels of the (clipped) update box compared
  int64_t state_changed_voxels = 0;  // ... whose state differs from the last update
  int64_t frontier_voxels_gained = 0;
  int64_t frontier_voxels_lost = 0;
  int64_t clusters_removed = 0;  // internal removals (incl. tiny and re-created ones)
  int64_t clusters_created = 0;
  int64_t clusters_regrown_unchanged = 0;  // created with exactly a removed cluster's voxels
  int64_t viewpoint_evaluations = 0;       // clusters whose viewpoints were (re)computed
  int64_t viewpoint_revalidations = 0;     // kept clusters whose viewpoints were re-validated
  int64_t viewpoints_dropped = 0;          // ... and the viewpoints that failed
  int64_t candidates_evaluated = 0;        // ring positions examined
  int64_t frontier_count = 0;              // regular, after the update
  int64_t tiny_count = 0;
  int64_t dormant_count = 0;
  int64_t frontier_voxel_count = 0;
};

// ---- viewpoint evaluation building blocks (used by FrontierMap; public for tests and for
// object-frontier viewpoints).

enum class CandidateClass { kInvalid, kFallback, kRegular };

// Validity of a viewpoint position (see the header comment). Non-finite -> kInvalid.
CandidateClass classify_viewpoint_candidate(const mapping::VoxelMap& map, const FrontierConfig& cfg,
                                            const Eigen::Vector3d& position_m);
// Circular mean of the xy bearings from `from_m` to `targets_m`; if they cancel (or all
// targets sit on from_m), the bearing to their mean (0 if that is undefined too).
double mean_bearing_yaw(const std::vector<Eigen::Vector3d>& targets_m,
                        const Eigen::Vector3d& from_m);
// Targets inside the level frustum at (position, yaw) and not blocked by OCCUPIED / UNKNOWN
// voxels strictly before the target's voxel.
int count_visible_cells(const mapping::VoxelMap& map, const FrontierConfig& cfg,
                        const std::vector<Eigen::Vector3d>& targets_m,
                        const Eigen::Vector3d& position_m, double yaw_rad);
// UNKNOWN voxels crossed by the unknown_rays_per_side^2 rays to the far plane, each counted
// up to its first OCCUPIED voxel or the grid border.
int unknown_ray_score(const mapping::VoxelMap& map, const FrontierConfig& cfg,
                      const Eigen::Vector3d& position_m, double yaw_rad);
// Voxels of the segment a -> b in traversal order (Amanatides-Woo): voxel_of(a), then every
// voxel crossed over more than 1e-9 of the segment (so not those touched only at a point, an
// edge or the far end); may leave the grid. Empty for non-finite input.
std::vector<Eigen::Vector3i> traverse_segment(const mapping::VoxelMap& map,
                                              const Eigen::Vector3d& a_m,
                                              const Eigen::Vector3d& b_m);

class FrontierMap {
 public:
  // Validates the config; binds to the layout (dims, origin, resolution) of `map`. Rejects a
  // map whose ESDF saturates below obstacle_clearance_m.
  static common::Result<FrontierMap> create(const FrontierConfig& config,
                                            const mapping::VoxelMap& map);

  FrontierMap(FrontierMap&&) = default;
  FrontierMap& operator=(FrontierMap&&) = default;
  FrontierMap(const FrontierMap&) = delete;
  FrontierMap& operator=(const FrontierMap&) = delete;

  // Incremental update for the voxels of `update_box` (clipped to the grid; empty = only the
  // counter advances). Errors (map unchanged): other layout, pending ESDF box.
  common::Result<FrontierUpdateReport> update(const mapping::VoxelMap& map,
                                              const mapping::VoxelBox& update_box);
  // update() over the whole grid: re-synchronises after missed update boxes (ids kept by the
  // usual rule). On a new FrontierMap this is the from-scratch computation.
  common::Result<FrontierUpdateReport> rebuild(const mapping::VoxelMap& map);

  // ---- queries. Pointers stay valid until the next update() / rebuild().
  const std::vector<const Frontier*>& frontiers() const { return regular_; }  // by id
  const std::vector<const Frontier*>& tiny() const { return tiny_; }          // by id
  std::vector<FrontierId> dormant_ids() const;                                // ascending
  const Frontier* find(FrontierId id) const;  // regular or tiny; nullptr if none
  int64_t frontier_voxel_count() const { return frontier_voxel_count_; }
  // Frontier id (regular or tiny) owning the voxel; kNoFrontier if none or out of the grid.
  FrontierId owner(const Eigen::Vector3i& voxel) const;
  FrontierId owner_of_index(size_t linear_index) const;
  bool is_frontier_voxel(const Eigen::Vector3i& voxel) const;
  // First viewpoint of f at least min_robot_distance_m from the robot; f's first viewpoint if
  // all are closer; nullptr if f has none (tiny / dormant).
  const Viewpoint* best_viewpoint(const Frontier& f, const Eigen::Vector3d& robot_m) const;

  uint64_t update_count() const { return update_count_; }
  FrontierId next_id() const { return next_id_; }
  const FrontierConfig& config() const { return config_; }
  int effective_cluster_min_voxels() const { return cluster_min_; }
  int effective_min_visib_num() const { return min_visib_; }

 private:
  struct Slot {
    Frontier f;
    uint64_t block = 0;  // block (component within one split tile) the cluster was grown from
    bool live = false;
    bool removed = false;    // scheduled for removal in the running update
    bool fresh = false;      // created in the running update
    bool identical = false;  // fresh, with the voxels of the removed cluster it inherits from
  };
  struct Piece {
    std::vector<uint32_t> members;  // indices into component_
  };
  struct Inherit {
    int64_t overlap;
    FrontierId old_id;
    size_t first_voxel;
    int32_t new_slot;
    int32_t old_slot;
  };

  FrontierMap(const FrontierConfig& config, const mapping::VoxelMap& map);

  common::Status check_map(const mapping::VoxelMap& map) const;
  bool predicate(const uint8_t* state, int i, int j, int k) const;
  int32_t allocate_slot();
  template <typename F>
  void for_each_neighbour(size_t idx, bool same_tile, F&& f) const;
  bool probe_component(size_t seed);
  void grow_block(size_t seed);
  void split(std::vector<uint32_t> members, std::vector<Piece>& out) const;
  void fill_geometry(Frontier& f) const;
  void compute_viewpoints(const mapping::VoxelMap& map, Frontier& f,
                          FrontierUpdateReport& report) const;
  void rebuild_lists();
  bool region_overlaps(const Frontier& f, const mapping::VoxelBox& box) const;
  bool region_has_change(const Frontier& f, size_t nx, size_t ny) const;

  FrontierConfig config_;
  Eigen::Vector3i dims_ = Eigen::Vector3i::Zero();
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double res_ = 0.1;
  int cluster_min_ = 100;
  int min_visib_ = 15;
  std::vector<uint8_t> skip_layer_;  // per k: voxel centres of this layer never frontier

  static constexpr uint8_t kFrontierBit = 1;  // flag_ bits
  static constexpr uint8_t kProbeBit = 2;     // transient: visited by probe_component()
  static constexpr uint8_t kDoneBit = 4;      // transient: regrown in the running update
  static constexpr uint8_t kRegularBit = 8;   // transient: component known to be > cluster_min
  static constexpr uint8_t kScanBit = 16;     // transient: re-classified in the running update
  std::vector<uint8_t> flag_;                 // per voxel: frontier + transient bits
  std::vector<int32_t> tile_i_;               // per i / j: xy split tile index
  std::vector<int32_t> tile_j_;
  std::vector<int32_t> owner_;       // per voxel: slot index, -1 none
  std::vector<uint8_t> seen_state_;  // per voxel: map state at the last update
  mapping::VoxelBox changed_box_;    // bounding box of the state changes of the running update
  std::vector<Slot> slots_;
  std::vector<int32_t> free_slots_;
  std::vector<const Frontier*> regular_;
  std::vector<const Frontier*> tiny_;
  int64_t frontier_voxel_count_ = 0;
  uint64_t update_count_ = 0;
  uint64_t next_block_ = 1;
  FrontierId next_id_ = 1;

  // scratch, reused across updates (no per-voxel allocation)
  std::vector<size_t> new_voxels_;
  std::vector<uint64_t> dirty_blocks_;
  std::vector<size_t> seeds_;
  std::vector<size_t> state_changed_;
  std::vector<size_t> lost_voxels_;
  std::vector<size_t> probe_seeds_;
  std::vector<size_t> regular_marked_;
  std::vector<std::pair<size_t, int32_t>> component_;  // (linear index, old slot or -1)
  std::vector<Eigen::Vector3i> comp_vox_;              // voxel of component_[i]
  std::vector<size_t> queue_;
  std::vector<int32_t> created_;
  std::vector<Inherit> inherit_;
};

}  // namespace sage::planning
