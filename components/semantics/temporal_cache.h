// SAGE's temporal observation cache and frontier embeddings (paper §3.3).
//
//   Result<TemporalCache> cache = TemporalCache::create(TemporalCacheConfig{});
//   cache->add_frame(patches, frame, map);        // every RGB-D frame with CLIP patches
//   store.update(frontier_map, *cache, robot_m, &semantic_memory);   // before SOP
//   const FrontierEmbedding* e = store.get(frontier.id);             // SOP cost (e_F, c_F)
//   cache->reset();                               // right after SOP
//
// Cache. For every pixel_stride-th depth pixel (u, v) with a return whose point sees a CLIP
// patch (DepthFrame::pixel_to_patch), the segment from the depth camera centre to the
// pixel's 3-D point (shortened to max_range_m; rays shorter than min_range_m are skipped) is
// clipped to the map box and traversed voxel by voxel (Amanatides-Woo 3-D DDA in grid
// units, for_each_segment_voxel below). Every voxel it crosses, whatever its state, gets a
// REFERENCE to that pixel's patch: a 32-bit entry (frame sequence number << 12 | patch
// index) in an open-addressing hash table keyed by the voxel's linear index (8 bytes per
// slot, load <= 1/2). The frames are held by shared_ptr in a ring of max_frames slots; the
// embedding itself is never copied. A later write replaces the earlier one (frames in
// arrival order, rays of one frame row-major): each voxel refers to the newest ray through
// it. When a frame beyond max_frames arrives, the oldest is released and the entries still
// referring to it read as empty. reset() drops everything, including the map layout and the
// model identity that the first frame after it fixes (later frames must match both).
//
// Frontier embedding (frontier_embedding()). For each voxel of the frontier: its entry's
// patch embedding if it has one (direct support), else, with neighbour_fusion, the
// normalised mean of the embeddings of its cached 26-neighbours (fused support; counts as
// support, as the paper's figure shows fusion from neighbours filling the frontier voxels).
// Each supported voxel contributes one unit vector; e_cur = normalised sum, n_cur = number
// of supported voxels, t_cur = number of frontier voxels. A previous pool (e_p, n_p, t_p)
// of the same frontier merges as e = normalise(n_p e_p + n_cur e_cur), n = n_p + n_cur,
// t = t_p + t_cur; a cycle without support is not evidence: the pool passes through
// unchanged. c_F = n / t. Without any support: object fallback (the semantic memory's
// instance embeddings within object_fallback_radius_m of the segment robot -> viewpoint,
// pooled as the normalised mean) with c_F = object_fallback_confidence (0.5); else e = 0
// and c_F = 0.
//
// FrontierEmbeddingStore keeps the pools across replans (see its comment). Not thread-safe.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "components/clip/encoder.h"
#include "components/common/config_fwd.h"
#include "components/common/result.h"
#include "components/mapping/voxel_map.h"
#include "components/planning/frontiers.h"
#include "components/semantics/depth_frame.h"

namespace sage::semantics {

// ---------------------------------------------------------------- ray traversal

// The voxel layout of a mapping::VoxelMap (voxel i spans origin + [i, i + 1) x resolution).
struct VoxelGrid {
  Eigen::Vector3d origin_m = Eigen::Vector3d::Zero();
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();
  double resolution_m = 0.1;

  static VoxelGrid of(const mapping::VoxelMap& map) {
    return {map.origin_m(), map.dims(), map.resolution_m()};
  }
  bool operator==(const VoxelGrid& o) const {
    return origin_m == o.origin_m && dims == o.dims && resolution_m == o.resolution_m;
  }
  bool contains(const Eigen::Vector3i& v) const {
    return (v.array() >= 0).all() && (v.array() < dims.array()).all();
  }
  size_t linear_index(const Eigen::Vector3i& v) const {
    return static_cast<size_t>(v.x()) +
           static_cast<size_t>(dims.x()) *
               (static_cast<size_t>(v.y()) + static_cast<size_t>(dims.y()) * v.z());
  }
};

// Calls visit(voxel, linear_index) for every grid voxel that the segment a -> b (world, m)
// crosses over a positive length (> ~1e-10 voxel), in traversal order: the segment is first
// clipped to the grid box; voxels touched only at a point or an edge (exact ties, stepped
// over diagonally) or only at the end point are not visited. Returns the number of voxels
// visited; 0 for non-finite input or a segment missing the box.
template <typename Visit>
size_t for_each_segment_voxel(const VoxelGrid& g, const Eigen::Vector3d& a_m,
                              const Eigen::Vector3d& b_m, Visit&& visit) {
  constexpr double kTieT = 1e-12;  // in segment parameter units
  const double inv_res = 1.0 / g.resolution_m;
  const Eigen::Vector3d A = (a_m - g.origin_m) * inv_res;
  const Eigen::Vector3d D = (b_m - a_m) * inv_res;
  if (!A.allFinite() || !D.allFinite() || D.isZero(0.0)) return 0;
  double t0 = 0.0, t1 = 1.0;
  for (int ax = 0; ax < 3; ++ax) {
    const double n = g.dims[ax];
    if (D[ax] == 0.0) {
      if (A[ax] < 0.0 || A[ax] >= n) return 0;
      continue;
    }
    double ta = (0.0 - A[ax]) / D[ax];
    double tb = (n - A[ax]) / D[ax];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (!(t1 - t0 > kTieT)) return 0;
  int idx[3], step[3];
  double t_max[3], t_delta[3];
  for (int ax = 0; ax < 3; ++ax) {
    const double p = A[ax] + t0 * D[ax];
    double f = std::floor(p);
    if (D[ax] < 0.0 && f == p) f -= 1.0;  // on a face, moving down: the lower voxel
    idx[ax] = std::clamp(static_cast<int>(f), 0, g.dims[ax] - 1);
    if (D[ax] > 0.0) {
      step[ax] = 1;
      t_delta[ax] = 1.0 / D[ax];
      t_max[ax] = (idx[ax] + 1 - A[ax]) / D[ax];
    } else if (D[ax] < 0.0) {
      step[ax] = -1;
      t_delta[ax] = -1.0 / D[ax];
      t_max[ax] = (idx[ax] - A[ax]) / D[ax];
    } else {
      step[ax] = 0;
      t_delta[ax] = std::numeric_limits<double>::infinity();
      t_max[ax] = std::numeric_limits<double>::infinity();
    }
  }
  const int64_t sy = g.dims.x(), sz = static_cast<int64_t>(g.dims.x()) * g.dims.y();
  const int64_t lin_step[3] = {step[0], step[1] * sy, step[2] * sz};
  int64_t lin = idx[0] + idx[1] * sy + idx[2] * sz;
  size_t count = 0;
  double t_enter = t0;
  for (;;) {
    const double t = std::min(t_max[0], std::min(t_max[1], t_max[2]));
    // Only the first voxel can be crossed over ~0 length (a start within round-off of a
    // face); later ones are entered at t and left after t + kTieT (ties step together).
    if (std::min(t, t1) - t_enter > kTieT) {
      visit(Eigen::Vector3i(idx[0], idx[1], idx[2]), static_cast<size_t>(lin));
      ++count;
    }
    if (t >= t1 - kTieT) break;
    t_enter = t;
    // Every axis crossed at (about) t steps: ties are diagonal steps.
    const double lim = t + kTieT;
    bool out = false;
    for (int ax = 0; ax < 3; ++ax) {
      if (t_max[ax] <= lim) {
        idx[ax] += step[ax];
        lin += lin_step[ax];
        t_max[ax] += t_delta[ax];
        out |= static_cast<unsigned>(idx[ax]) >= static_cast<unsigned>(g.dims[ax]);
      }
    }
    if (out) break;  // round-off at the clipped end
  }
  return count;
}

// ---------------------------------------------------------------- object fallback

// Embeddings of object instances near a segment (implemented by the semantic memory).
class ObjectEmbeddingSource {
 public:
  virtual ~ObjectEmbeddingSource() = default;
  // Embeddings (unit length) of the instances within radius_m of the segment a -> b (world,
  // m), in a deterministic order. The spans stay valid until the source is next modified.
  virtual std::vector<std::span<const float>> embeddings_near_segment(const Eigen::Vector3d& a_m,
                                                                      const Eigen::Vector3d& b_m,
                                                                      double radius_m) const = 0;
};

// The segment of the object fallback: robot position -> frontier viewpoint.
struct ObjectFallback {
  const ObjectEmbeddingSource* source = nullptr;  // nullptr = no fallback
  Eigen::Vector3d from_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d to_m = Eigen::Vector3d::Zero();
};

// ---------------------------------------------------------------- frontier embeddings

// A frontier's pool from earlier cycles (cache evidence only).
struct PreviousEmbedding {
  std::vector<float> e;  // unit length
  double supported = 0;  // supported voxel lookups (weight of e), > 0
  double total = 0;      // voxel lookups, >= supported
};

struct FrontierEmbedding {
  // e_F: unit length, or all zero (dim entries; empty while no dimension is known).
  std::vector<float> e;
  double c = 0.0;              // c_F in [0, 1]
  bool from_cache = false;     // this cycle's cache lookups had support
  bool from_previous = false;  // a previous pool was merged in
  bool from_objects = false;   // object fallback (c = object_fallback_confidence)
  // The merged pool (cache evidence only; zero when from_objects or without support).
  double pool_supported = 0.0;
  double pool_total = 0.0;
  // This cycle's lookups.
  int64_t voxels = 0;         // frontier voxels looked up
  int64_t direct_voxels = 0;  // ... with their own entry
  int64_t fused_voxels = 0;   // ... supported by neighbour fusion only
  int64_t object_count = 0;   // object embeddings pooled by the fallback

  bool has_embedding() const { return c > 0.0; }
};

struct TemporalCacheConfig {
  int pixel_stride = 8;          // use every n-th depth pixel in u and v
  double min_range_m = 0.1;      // rays shorter than this are skipped
  double max_range_m = 5.0;      // rays are shortened to this length
  int max_frames = 64;           // frames held between resets; the oldest is dropped beyond
  bool neighbour_fusion = true;  // 26-neighbour fusion for voxels without an entry
  double object_fallback_radius_m = 1.0;    // corridor radius of the object fallback
  double object_fallback_confidence = 0.5;  // c_F of the object fallback (paper: 0.5)
};

void declare_config(TemporalCacheConfig& c, common::ConfigDeclarer& d);

struct AddFrameStats {
  int64_t pixels = 0;          // pixels examined (the stride lattice)
  int64_t no_depth = 0;        // ... without a return, or closer than min_range_m
  int64_t no_patch = 0;        // ... whose point is outside the patch grid
  int64_t rays = 0;            // rays traced
  int64_t clipped_rays = 0;    // ... shortened to max_range_m
  int64_t voxel_writes = 0;    // entries written (including replacements)
  int64_t entries = 0;         // table entries after the frame
  bool dropped_frame = false;  // the oldest frame was released to make room
};

class TemporalCache {
 public:
  static constexpr uint32_t kPatchBits = 12;
  static constexpr uint32_t kMaxPatches = 1u << kPatchBits;  // grid cells
  static constexpr uint32_t kMaxFramesPerReset = (1u << (32 - kPatchBits)) - 1;

  static common::Result<TemporalCache> create(const TemporalCacheConfig& config);

  // Traces the frame into the cache (see the header comment). Errors, with the cache
  // unchanged: null or invalid patches (PatchEmbeddings::validate, > kMaxPatches cells, not
  // matching frame.color_K), an invalid frame (DepthFrame::validate: encoding, size,
  // intrinsics, non-finite / non-rigid poses), a model_id / dim or map layout different from
  // the frames since reset(), kMaxFramesPerReset frames since reset().
  common::Result<AddFrameStats> add_frame(std::shared_ptr<const clip::PatchEmbeddings> patches,
                                          const DepthFrame& frame, const mapping::VoxelMap& map);

  // Drops every entry and frame, the layout and the model identity.
  void reset();

  // e_F / c_F of `f` (see the header comment). `previous` is ignored when invalid (dim
  // different from the cache's, non-finite, supported <= 0 or total < supported); `fallback`
  // may be nullptr. Voxels outside the cache's layout have no entry.
  FrontierEmbedding frontier_embedding(const planning::Frontier& f,
                                       const std::optional<PreviousEmbedding>& previous,
                                       const ObjectFallback* fallback = nullptr) const;

  // ---- queries
  // The patch embedding that voxel refers to; empty if none (or its frame was dropped).
  std::span<const float> embedding_at(const Eigen::Vector3i& voxel) const;
  struct Ref {
    uint32_t frame_seq;  // 0-based frame number since reset()
    uint32_t patch;      // row * cols + col
  };
  std::optional<Ref> ref_at(const Eigen::Vector3i& voxel) const;

  size_t entry_count() const { return table_.size(); }  // incl. entries of dropped frames
  size_t frame_count() const;                           // frames held
  uint32_t frames_since_reset() const { return next_seq_; }
  uint32_t dim() const { return dim_; }  // 0 until the first frame
  const std::string& model_id() const { return model_id_; }
  const std::optional<VoxelGrid>& layout() const { return layout_; }
  const TemporalCacheConfig& config() const { return config_; }

  // Hash table + frame ring + the payload of the held frames (counted in full even when
  // shared with other owners).
  size_t footprint_bytes() const;
  size_t table_bytes() const { return table_.bytes(); }

 private:
  // Open addressing, linear probing, load <= 1/2; key = voxel linear index (< 2^31).
  class RefTable {
   public:
    static constexpr uint32_t kEmpty = 0xFFFFFFFFu;
    void assign(uint32_t key, uint32_t value);
    const uint32_t* find(uint32_t key) const;
    void clear();  // keeps a capacity sized for the last contents
    size_t size() const { return size_; }
    size_t bytes() const { return slots_.capacity() * sizeof(Slot); }

   private:
    struct Slot {
      uint32_t key;
      uint32_t value;
    };
    void rehash(size_t capacity);
    size_t home(uint32_t key) const {
      uint32_t h = key;  // murmur3 finaliser: linear indices are highly structured
      h ^= h >> 16;
      h *= 0x85ebca6bu;
      h ^= h >> 13;
      h *= 0xc2b2ae35u;
      h ^= h >> 16;
      return static_cast<size_t>(h) & mask_;
    }
    std::vector<Slot> slots_;
    size_t size_ = 0;
    size_t mask_ = 0;
  };

  explicit TemporalCache(const TemporalCacheConfig& config) : config_(config) {}
  // The frame of a live entry value; nullptr when the frame was dropped.
  const clip::PatchEmbeddings* frame_of(uint32_t value) const;
  const float* lookup(size_t linear_index) const;

  TemporalCacheConfig config_;
  RefTable table_;
  std::vector<std::shared_ptr<const clip::PatchEmbeddings>> ring_;  // seq % max_frames
  uint32_t next_seq_ = 0;
  uint32_t dim_ = 0;
  std::string model_id_;
  std::optional<VoxelGrid> layout_;
};

// ---------------------------------------------------------------- persistence across replans

struct FrontierEmbeddingStoreConfig {
  // A previous pool is dropped when more than this fraction of its voxels left the frontier
  // since the previous update (the id now names mostly different space).
  double max_changed_fraction = 0.5;
  // Weight of the previous pool per update (1 = the plain merged pool of the paper); the
  // pool is also scaled by the fraction of its voxels still in the frontier.
  double pool_decay = 1.0;
};

void declare_config(FrontierEmbeddingStoreConfig& c, common::ConfigDeclarer& d);

struct FrontierInput {
  const planning::Frontier* frontier = nullptr;
  Eigen::Vector3d fallback_from_m = Eigen::Vector3d::Zero();  // robot
  Eigen::Vector3d fallback_to_m = Eigen::Vector3d::Zero();    // frontier viewpoint
};

struct StoreUpdateReport {
  int64_t frontiers = 0;
  int64_t from_cache = 0;  // this cycle's cache support
  int64_t carried = 0;     // no support this cycle, previous pool carried over
  int64_t from_objects = 0;
  int64_t zero = 0;
  int64_t merged = 0;         // previous pool merged with this cycle's support
  int64_t pools_dropped = 0;  // previous pools dropped (changed_fraction, model change)
  int64_t forgotten = 0;      // ids no longer present
};

// Frontier id -> {pool, voxel set at the last update, last embedding}. Per update and
// frontier: changed = 1 - |voxels now ∩ voxels at the previous update| / |voxels at the
// previous update| (computed here, not taken from Frontier::changed_fraction, which covers
// only the last FrontierMap update while several may run between replans). changed >
// max_changed_fraction drops the pool; otherwise it is weighted by pool_decay x (1 -
// changed) and merged by TemporalCache::frontier_embedding. Ids absent from an update are
// forgotten. When the cache's model_id changes, every pool is dropped. Zero embeddings are
// padded to the last known dimension.
class FrontierEmbeddingStore {
 public:
  static common::Result<FrontierEmbeddingStore> create(const FrontierEmbeddingStoreConfig& config);

  // Every regular frontier of `fm` (tiny ones are never planned on); the fallback segment
  // runs from robot_m to fm.best_viewpoint(f, robot_m), or to f.mean_m for a dormant
  // frontier. `objects` may be nullptr. Error (store unchanged): non-finite robot_m.
  common::Result<StoreUpdateReport> update(const planning::FrontierMap& fm,
                                           const TemporalCache& cache,
                                           const Eigen::Vector3d& robot_m,
                                           const ObjectEmbeddingSource* objects);
  // The same for explicit frontiers (any order). Error (store unchanged): a null frontier,
  // duplicate ids, non-finite fallback points.
  common::Result<StoreUpdateReport> update(std::span<const FrontierInput> inputs,
                                           const TemporalCache& cache,
                                           const ObjectEmbeddingSource* objects);

  // The embedding of the last update; nullptr for an id not in it.
  const FrontierEmbedding* get(planning::FrontierId id) const;
  std::vector<planning::FrontierId> ids() const;  // ascending
  size_t size() const { return records_.size(); }
  uint64_t update_count() const { return update_count_; }
  void clear();
  size_t footprint_bytes() const;

 private:
  struct Record {
    planning::FrontierId id = planning::kNoFrontier;
    FrontierEmbedding result;
    std::vector<Eigen::Vector3i> voxels;  // at the last update, in (z, y, x) order
    uint64_t last_support_update = 0;     // update_count_ when the pool last got support
  };
  explicit FrontierEmbeddingStore(const FrontierEmbeddingStoreConfig& config) : config_(config) {}
  const Record* find(planning::FrontierId id) const;

  FrontierEmbeddingStoreConfig config_;
  std::vector<Record> records_;  // by id
  std::string model_id_;
  uint32_t dim_ = 0;
  uint64_t update_count_ = 0;
};

}  // namespace sage::semantics
