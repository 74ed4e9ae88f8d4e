// Dense volumetric map over the task box (FALCON's map, see docs/falcon-reference.md §1):
// projective TSDF + weight, three-state occupancy derived from them, and an unsigned ESDF
// to OCCUPIED voxels.
//
//   Result<VoxelMap> map = VoxelMap::create(config);
//   Result<VoxelBox> box = map->integrate_depth(depth, K, T_world_camera);
//   if (!box.ok()) rejects.reject("depth", box.error().message);
//   map->update_esdf();                         // ESDF inside the pending box
//   double explored = map->explored_m3();       // O(1)
//
// Voxel (i, j, k) covers [origin + (i, j, k) * res, origin + (i + 1, j + 1, k + 1) * res),
// origin = task box min, its centre is origin + (i + 0.5, ...) * res; dims = ceil(box size /
// res), so the grid covers the task box rounded up to whole voxels. Arrays are flat,
// x fastest: linear_index = i + nx * (j + ny * k).
//
// Integration (one depth frame). Each used pixel (every pixel_stride-th in u and v) with a
// return casts a ray, traversed voxel by voxel (3-D DDA in float) from range + truncation
// BACK toward the camera; rays shorter than min_ray_length_m are ignored, rays longer than
// max_ray_length_m are clipped there and are free space only. Each voxel takes at most ONE
// observation per frame:
//   - band (projective sdf = range - projection of the voxel centre on the ray, below
//     truncation): the first ray whose band covers the voxel wins; it replaces a free
//     observation of the same frame (surfaces are not eroded by grazing free rays);
//     weight 1/z^2, dropping linearly to 0 at sdf = -truncation;
//   - free (sdf >= truncation, value truncation, weight 1/z^2): only a voxel without an
//     observation this frame takes it.
// After all rays every observed voxel fuses its observation into the weighted average.
// Rays go in a fixed coarse-to-fine order of pixel lattices (squares of spacing 2^k x
// stride, k down from the first with >= 64 px, interleaved with their checkerboards;
// row-major inside each). With early_ray_termination, a ray's free part stops at the first
// voxel another ray's free part already cleared, but only inside its stop radius: the
// distance below which the lattice of rays cast before it is dense enough (covering radius
// < 0.42 voxel) to have crossed every voxel there. This keeps FALCON's early termination
// (stride 1: 2.6-3.7x faster) without its wedges of unobserved free space: band
// observations are exactly those of a full traversal, free space loses < 1 % per frame
// (voxels at occlusion edges and the frustum border). Per-frame bookkeeping is a one-byte
// tag per voxel (no clearing cost; cleared once every 127 frames when the tags wrap).
//
// Invariants:
//   - Each voxel has exactly one state (one uint8 per voxel), always equal to
//     classify(tsdf, weight) after any public call.
//   - Explored volume never decreases: an integration only adds non-negative weights and
//     the cap min(W + w, max_weight) never lowers W (W <= max_weight always), so a voxel
//     with W >= min_known_weight stays known. explored_m3() counts voxels turning known.
//   - Bad input (encoding, size, intrinsics, pose) is rejected before anything is
//     written: the map is unchanged on error.
//
// Not thread-safe: one integration in flight (as in FALCON); callers serialise.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "components/common/bytes.h"
#include "components/common/config_fwd.h"
#include "components/common/frames.h"
#include "components/common/geometry.h"
#include "components/common/image.h"
#include "components/common/result.h"

namespace sage::mapping {

struct VoxelMapConfig {
  double resolution_m = 0.1;
  Eigen::Vector3d box_min_m{-10.0, -10.0, 0.0};  // task box, world ENU
  Eigen::Vector3d box_max_m{10.0, 10.0, 3.0};
  double truncation_voxels = 2.0;    // truncation distance = truncation_voxels x resolution
  double max_ray_length_m = 5.0;     // longer rays are clipped; they still clear free space
  double min_ray_length_m = 0.1;     // shorter rays are ignored
  int pixel_stride = 4;              // use every n-th pixel in u and v (FALCON skip_pixel)
  double max_weight = 1e4;           // cap of the accumulated TSDF weight
  double min_known_weight = 1e-5;    // weight below this -> UNKNOWN
  double occupied_sdf_voxels = 0.5;  // sdf < this x resolution -> OCCUPIED, else FREE
  double esdf_max_distance_m = 2.0;  // ESDF saturates here; also the recompute margin
  // Stop a ray's free part (inside its stop radius, see above) at the first voxel another
  // ray's free part cleared this frame. false: every ray goes to the camera (exact union).
  bool early_ray_termination = true;
  // The ESDF also counts the task-box faces as obstacles: distance = min(distance to the
  // nearest OCCUPIED voxel, distance from the voxel centre to the nearest box face). For a
  // planner whose box is the space it may fly in (outer walls at or just beyond the box are
  // never mapped, so their clearance would be unknown). Off: the exact voxel ESDF.
  bool esdf_box_faces_are_obstacles = false;
};

void declare_config(VoxelMapConfig& c, common::ConfigDeclarer& d);

enum class VoxelState : uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

std::string_view to_string(VoxelState s);

// Inclusive axis-aligned box of voxel indices. Default: empty.
struct VoxelBox {
  Eigen::Vector3i min{INT32_MAX, INT32_MAX, INT32_MAX};
  Eigen::Vector3i max{INT32_MIN, INT32_MIN, INT32_MIN};

  bool empty() const { return (min.array() > max.array()).any(); }
  bool contains(const Eigen::Vector3i& v) const {
    return (v.array() >= min.array()).all() && (v.array() <= max.array()).all();
  }
  void expand(const Eigen::Vector3i& v) {
    min = min.cwiseMin(v);
    max = max.cwiseMax(v);
  }
  void expand(const VoxelBox& b) {
    if (b.empty()) return;
    expand(b.min);
    expand(b.max);
  }
  int64_t voxel_count() const;  // 0 when empty
};

struct DistanceAndGradient {
  double distance_m = 0.0;
  Eigen::Vector3d gradient = Eigen::Vector3d::Zero();  // d distance / d position (1/1)
};

class VoxelMap {
 public:
  // Validates the config (ranges, box min < max, grid size < 2^31 voxels).
  static common::Result<VoxelMap> create(const VoxelMapConfig& config);

  VoxelMap(VoxelMap&&) = default;
  VoxelMap& operator=(VoxelMap&&) = default;
  VoxelMap(const VoxelMap&) = delete;
  VoxelMap& operator=(const VoxelMap&) = delete;

  // Integrates one depth image (16UC1 in mm, 0 = no return; 32FC1 in m, NaN/0/inf = no
  // return) taken by a camera with intrinsics K whose optical frame has pose
  // T_world_camera. Returns this frame's update box (voxels whose TSDF/weight/state may
  // have changed; empty if none). The box is also merged into accumulated_update_box()
  // and the ESDF's pending box. Rejects, without changing the map: other encodings,
  // image size != K size, invalid K, a non-finite or non-rigid pose.
  common::Result<VoxelBox> integrate_depth(const common::Image& depth,
                                           const common::PinholeIntrinsics& K,
                                           const Eigen::Isometry3d& T_world_camera);

  // Sets one voxel's TSDF and weight directly (loading a saved map, hand-built maps in
  // tests). The state is re-derived by classify(); the known count, the accumulated update
  // box and the ESDF pending box follow. Unlike integration this may turn a known voxel
  // back to UNKNOWN (explored volume can drop). A keep-out voxel (set_keep_out) is left
  // as it is. Asserts is_in_box(voxel).
  void set_voxel(const Eigen::Vector3i& voxel, float tsdf_m, float weight);
  // Writes a voxel so that it classifies as `s`: UNKNOWN -> weight 0; FREE -> tsdf =
  // truncation, weight 1; OCCUPIED -> tsdf 0, weight 1.
  void set_state(const Eigen::Vector3i& voxel, VoxelState s);
  // Every voxel of `box` clipped to the grid.
  void set_state(const VoxelBox& box, VoxelState s);

  // Keep-out zones (world ENU AABBs, metres; a mission's keep-out boxes): every voxel that
  // overlaps one is set OCCUPIED and locked: integration never changes it (rays pass
  // through, as the sensor sees into a stairwell, but do not clear it; nor do set_voxel /
  // set_state, e.g. the explorer's start bubble), so frontiers, A*,
  // the ESDF and the trajectory checks treat the zone as an obstacle. Locked voxels count
  // as known. Replaces the previous set (whose voxels become UNKNOWN, to be observed
  // again); boxes outside the grid lock nothing. Errors
  // (nothing changes): a non-finite box or min >= max on an axis. Returns the number of
  // voxels locked.
  common::Result<int64_t> set_keep_out(const std::vector<Eigen::AlignedBox3d>& boxes_m);
  bool is_locked(const Eigen::Vector3i& voxel) const {
    return !locked_.empty() && locked_[linear_index(voxel)] != 0;
  }
  int64_t locked_voxel_count() const { return locked_count_; }

  // Save / resume (docs/missions.md): the persistent layers (layout, TSDF, weight, state) as
  // bytes, and back. restore_layers() needs the same layout (dims, origin, resolution; else an
  // error and the map is unchanged) and a well-formed record; locked keep-out voxels stay as
  // they are; the known count is recomputed and the whole box is marked updated (the
  // accumulated box and the ESDF's pending box), so the ESDF, frontiers and zones rebuild.
  void save_layers(common::ByteWriter& w) const;
  common::Status restore_layers(common::ByteReader& r);

  // Recomputes the ESDF for the pending box expanded by esdf_max_distance (voxels farther
  // from every changed voxel cannot change). Exact: min(Euclidean distance between voxel
  // centres to the nearest OCCUPIED voxel, esdf_max_distance_m). Returns the recomputed
  // box (empty if nothing was pending) and clears the pending box.
  VoxelBox update_esdf();
  const VoxelBox& esdf_pending_box() const { return esdf_pending_; }

  // Union of update boxes since the last clear (for frontier / decomposition updates).
  const VoxelBox& accumulated_update_box() const { return accumulated_; }
  void clear_accumulated_update_box() { accumulated_ = VoxelBox{}; }

  // ---- queries
  const VoxelMapConfig& config() const { return config_; }
  double resolution_m() const { return config_.resolution_m; }
  const Eigen::Vector3i& dims() const { return dims_; }
  const Eigen::Vector3d& origin_m() const { return origin_; }
  size_t voxel_count() const { return tsdf_.size(); }
  double explored_m3() const { return static_cast<double>(known_count_) * voxel_volume_m3_; }
  int64_t known_voxel_count() const { return known_count_; }

  bool is_in_box(const Eigen::Vector3i& voxel) const {
    return (voxel.array() >= 0).all() && (voxel.array() < dims_.array()).all();
  }
  bool is_in_box(const Eigen::Vector3d& p_world) const;
  // Voxel containing p (floor); may be outside the box.
  Eigen::Vector3i voxel_of(const Eigen::Vector3d& p_world) const;
  Eigen::Vector3d center_of(const Eigen::Vector3i& voxel) const;
  // Asserts is_in_box(voxel).
  size_t linear_index(const Eigen::Vector3i& voxel) const {
    return static_cast<size_t>(voxel.x()) +
           static_cast<size_t>(dims_.x()) *
               (static_cast<size_t>(voxel.y()) +
                static_cast<size_t>(dims_.y()) * static_cast<size_t>(voxel.z()));
  }
  Eigen::Vector3i voxel_of_index(size_t index) const;

  // UNKNOWN outside the box.
  VoxelState state(const Eigen::Vector3i& voxel) const;
  VoxelState state_at(const Eigen::Vector3d& p_world) const { return state(voxel_of(p_world)); }
  // Classification rule used for every voxel.
  VoxelState classify(float tsdf_m, float weight) const;

  // ESDF at a voxel centre (esdf_max_distance_m if none within range); asserts in box.
  float esdf_at(const Eigen::Vector3i& voxel) const { return esdf_[linear_index(voxel)]; }
  // Trilinear interpolation between voxel centres (clamped to the outermost centres);
  // nullopt outside the task box or for a non-finite p.
  std::optional<double> distance(const Eigen::Vector3d& p_world) const;
  std::optional<DistanceAndGradient> distance_and_gradient(const Eigen::Vector3d& p_world) const;

  // Raw contiguous arrays for the planner, indexed by linear_index().
  const float* tsdf_data() const { return tsdf_.data(); }      // m, clamped to truncation
  const float* weight_data() const { return weight_.data(); }  // 1/m^2
  const uint8_t* state_data() const { return state_.data(); }  // VoxelState values
  const float* esdf_data() const { return esdf_.data(); }      // m

  double truncation_m() const { return truncation_m_; }

 private:
  explicit VoxelMap(const VoxelMapConfig& config);
  float face_distance(const Eigen::Vector3i& voxel) const;  // centre to the nearest box face

  // Per-frame observation of a voxel (valid while its tag is this frame's).
  struct FrameObservation {
    float sdf_m;
    float weight;
  };
  // One used pixel: unit optical-frame ray (x, y, z), norm = |((u-cx)/fx, (v-cy)/fy, 1)|
  // (range = depth x norm) and its early-termination radius (voxels, 0 = never stops).
  struct CachedRay {
    uint32_t u, v;
    float x, y, z, norm;
    float stop_radius_vox;
  };
  // The used pixels in integration order, cached for the last (K, stride).
  struct RayCache {
    int width = 0, height = 0, stride = 0;
    double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
    std::vector<CachedRay> rays;
  };
  void prepare_rays(const common::PinholeIntrinsics& K, int stride);
  // Starts a frame: new tags (resets the tag array when the counter would wrap).
  void begin_frame();
  // Records this frame's observations along one ray: from the point end_vox (voxel units)
  // along the unit world direction dir from the camera at go (grid coordinates), back to
  // the camera. With `surface`, sdf = range_vox - projection of the voxel centre onto the
  // ray (linear weight drop-off behind the surface); without (a clipped ray), every voxel
  // is free. Inside stop_radius_vox of the camera the free part ends at the first voxel
  // cleared this frame. Grows `box` by the voxels written.
  void integrate_ray(const float go[3], const float dir[3], float end_vox, float range_vox,
                     bool surface, float base_weight, float stop_radius_vox, VoxelBox& box);
  // Fuses the frame's observations into TSDF / weight / state.
  void fuse_frame();

  VoxelMapConfig config_;
  std::vector<uint8_t> locked_;  // 1 = keep-out voxel (empty: none, the common case)
  int64_t locked_count_ = 0;
  Eigen::Vector3i dims_ = Eigen::Vector3i::Zero();
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double inv_res_ = 10.0;
  double truncation_m_ = 0.2;
  double voxel_volume_m3_ = 1e-3;
  float occupied_sdf_m_ = 0.05f;
  float min_known_weight_ = 1e-5f;

  std::vector<float> tsdf_;
  std::vector<float> weight_;
  std::vector<uint8_t> state_;
  std::vector<float> esdf_;
  int64_t known_count_ = 0;

  VoxelBox accumulated_;
  VoxelBox esdf_pending_;

  // Per-frame state of integrate_depth (see the header comment).
  // == band_tag_ / band_tag_ + 1 (free) if observed this frame. One byte per voxel keeps
  // the array cache-resident; it is cleared once every 127 frames when the tags wrap.
  std::vector<uint8_t> frame_tag_;
  std::vector<FrameObservation> frame_obs_;
  std::vector<uint32_t> touched_;  // voxels observed this frame, first-touch order
  size_t touched_count_ = 0;
  uint8_t band_tag_ = 0;
  RayCache ray_cache_;
};

}  // namespace sage::mapping
