// Object-based semantic memory on the TSDF (paper §3.2): language-grounded object instances
// on observed surfaces instead of a dense per-voxel CLIP field.
//
//   Result<SemanticMemory> mem = SemanticMemory::create(config);
//   mem->set_query(text.embedding, text.model_id);     // re-scores every instance
//   mem->add_query("door", door.embedding, door.model_id, 2.0);  // a second query, weight 2
//   Result<IntegrationStats> s = mem->integrate(patches, frame, map, stamp);
//   std::vector<float> e_R = mem->region_embedding(zone.centre_m, r_m);
//
// One frame (integrate):
//  1. Projection. Every pixel_stride-th depth pixel (u, v) in both directions with a return
//     (DepthFrame::depth_at) in [min_depth_m, max_depth_m] gets its patch from
//     DepthFrame::pixel_to_patch (back-project with depth_K, T_color_depth, project with
//     color_K, locate (u_c + 0.5, v_c + 0.5) in the crop grid; depth_frame.h, shared with the
//     temporal cache); points outside the crop or behind the colour camera are dropped. The
//     point in the world (T_world_depth) gives its voxel; only voxels the map says are
//     OCCUPIED are kept. Result: sorted unique (patch, voxel) pairs (project()).
//  2. Running max. s_p = <p, q> for every patch p of the frame and every query q; each query's
//     running max of s_p (since the query was set or added) absorbs all of them (before gating).
//  3. Gate. Only patches with s_p >= gate_fraction x running max of q for at least one query q
//     feed memory (a query whose running max is <= 0 passes none).
//  4. Components. The OCCUPIED voxels of a gated patch are split into 26-connected components
//     (connected_components()); components smaller than min_component_voxels are dropped.
//     Patches go in row-major order, the components of a patch by their smallest voxel index.
//  5. Association. Candidates are the instances whose voxel box, inflated by
//     association_margin_voxels, intersects the component's box, whose z-extents overlap by at
//     least min_vertical_overlap x the LARGER of the two extents (vertical_overlap_fraction(),
//     inclusive voxel layers; a flat slab such as the floor overlaps an object by a small
//     fraction of the object's height, so neither absorbs the other), and with <p, e> >=
//     association_cosine. The candidate with the best cosine (ties: lower id) is fused:
//         alpha = clamp(alpha_max * ref / (ref + n), alpha_min, alpha_max)   (n = voxel count
//         before fusion, ref = alpha_ref_voxels)
//         e <- normalize((1 - alpha) e + alpha p)
//     the voxel set becomes the union (capped at max_voxels_per_instance: new voxels beyond
//     the cap, in ascending index order, are not stored), the voxel box is the union of the
//     boxes of every fused component (also beyond the cap), the centroid is the mean of the
//     stored voxel centres. No candidate: a new instance with e = p, id = previous id + 1
//     (ids start at 1). Instances created earlier in the same frame are candidates too.
//  6. Scores. Every instance's similarity <e, q> to every query (updated for fused / new ones)
//     and its normalised similarity n_q = clamp(<e, q> / running max of q, -1, 1) (0 while q
//     has no positive running max) are refreshed, and the combination the costs read (below).
//
// Several queries (docs/missions.md "Several queries"). Each query q has its own embedding,
// weight w_q > 0 and running max; its relative weight is v_q = w_q / max_k w_k (1 for the
// highest-weighted query). What the SAGE costs read, for an instance and for any embedding
// (e_R, e_F: combined()), is the weighted max over the queries that have a positive running max
//     s = max_q v_q n_q        (0 when no query has one)
// and the instance's `similarity` is the raw <e, q*> of the query q* that attains it (ties: the
// first; q* = the first query when none has a running max). Gates are per query and unweighted
// (steps 3, region_gate_fraction, object frontiers): a weight orders what the vehicle goes to
// first, it does not hide a match. With one query v = 1 and every figure is exactly the
// single-query one (tested).
// Voxels once stored are not re-checked when the map later frees them; instances are never
// merged or deleted (clear() drops everything).
//
// Errors leave the memory unchanged (including the running max): no query, a patch grid that
// fails PatchEmbeddings::validate(), a model id or dim other than the query's, a frame that
// fails DepthFrame::validate() (encoding other than 16UC1/32FC1, image size != depth_K,
// invalid intrinsics, non-finite or non-rigid transforms) or DepthFrame::check_patches()
// (patch source image size != color_K, crop outside the image), and a map whose layout
// (dims, origin, resolution) differs from the one the memory was first integrated with.
//
// Deterministic (no clock, no randomness, fixed iteration orders). Not thread-safe.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "components/clip/encoder.h"
#include "components/common/bytes.h"
#include "components/common/config_fwd.h"
#include "components/common/frames.h"
#include "components/common/geometry.h"
#include "components/common/image.h"
#include "components/common/result.h"
#include "components/common/time.h"
#include "components/mapping/voxel_map.h"
#include "components/semantics/depth_frame.h"

namespace sage::semantics {

struct SemanticMemoryConfig {
  int pixel_stride = 2;                // use every n-th depth pixel in u and v
  double min_depth_m = 0.1;            // depth (optical z) below this is ignored
  double max_depth_m = 5.0;            // ... and above this (the map's default ray length)
  double gate_fraction = 0.5;          // paper: patches >= half the running max feed memory
  int min_component_voxels = 3;        // smaller components are dropped
  int association_margin_voxels = 1;   // instance box inflation for the intersection test
  double min_vertical_overlap = 0.3;   // z overlap / larger z-extent (voxel layers)
  double association_cosine = 0.8;     // <p, e> needed to fuse into an instance
  double alpha_max = 0.5;              // EMA step of a new (empty) instance
  double alpha_min = 0.05;             // EMA step floor for very large instances
  double alpha_ref_voxels = 100.0;     // voxel count at which alpha = alpha_max / 2
  int max_voxels_per_instance = 8192;  // stored voxel-set cap per instance
  double region_epsilon_m = 0.1;       // epsilon of w_i = 1 / (d_i + epsilon)
  // Beyond the paper (docs/sage.md, "Changes"; paper_faithful() turns them off):
  // Only the largest component of a gated patch (most voxels; ties: the first) takes the
  // patch's embedding; the others (the floor, a wall, furniture beside the object the patch
  // is about) are left out. false: every component >= min_component_voxels (the paper).
  bool largest_component_only = true;
  // The gate where instances are used: e_R pooling (region_embedding) and the temporal
  // cache's object fallback (embeddings_near_segment) take only instances whose similarity is
  // >= this x the current running max. 0: every instance (the paper gates at creation only).
  double region_gate_fraction = 0.5;
};

void declare_config(SemanticMemoryConfig& c, common::ConfigDeclarer& d);
// `c` with every rule beyond the paper off (every component, the gate at creation only).
SemanticMemoryConfig paper_faithful(SemanticMemoryConfig c);

// An OCCUPIED voxel seen by a patch: patch = row * cols + col, voxel = map linear index.
struct PatchVoxel {
  uint32_t patch = 0;
  uint32_t voxel = 0;
  auto operator<=>(const PatchVoxel&) const = default;
};

struct ObjectInstance {
  uint64_t id = 0;
  mapping::VoxelBox box_voxels;  // union of the fused components' voxel boxes
  common::AxisAlignedBox box_m;  // the same box in metres (outer voxel faces)
  Eigen::Vector3d centroid_m = Eigen::Vector3d::Zero();  // mean of the stored voxel centres
  std::vector<float> embedding;                          // dim values, L2-normalised
  // Per query (the memory's queries() order): <embedding, q> and clamp(<embedding, q> /
  // running max of q, -1, 1) (0 while q has no positive running max).
  std::vector<float> similarities;
  std::vector<float> normalized_similarities;
  // The combination (header comment): max_q v_q n_q, and the raw similarity of that query.
  // One query: <embedding, query> and its normalised value.
  float similarity = 0.0f;
  float normalized_similarity = 0.0f;
  uint32_t best_query = 0;  // q*, the index of the query behind `similarity`
  common::Time first_seen;
  common::Time last_seen;
  uint32_t observations = 0;     // components fused into it (creation included)
  std::vector<uint32_t> voxels;  // stored voxel set: map linear indices, ascending
  // Bookkeeping for the centroid: sum of the stored voxels' (i, j, k).
  Eigen::Matrix<int64_t, 3, 1> voxel_index_sum = Eigen::Matrix<int64_t, 3, 1>::Zero();

  size_t voxel_count() const { return voxels.size(); }
};

struct IntegrationStats {
  uint32_t patches = 0;           // rows * cols
  uint32_t gated_patches = 0;     // patches that passed the gate
  size_t pixels_used = 0;         // depth pixels on an OCCUPIED voxel of a gated patch
                                  // (integrate_patch_voxels: kept pairs)
  size_t patch_voxels = 0;        // (patch, voxel) pairs of gated patches
  uint32_t components = 0;        // components considered (>= min_component_voxels)
  uint32_t small_components = 0;  // dropped (< min_component_voxels)
  uint32_t minor_components = 0;  // left out by largest_component_only
  uint32_t created = 0;
  uint32_t fused = 0;
  float frame_max_similarity = 0.0f;
};

// ---- the rules, as free functions (exact unit tests; used by SemanticMemory)

// 26-connected components of a set of voxels given as ascending unique linear indices of a
// grid with `dims` (x fastest). Each component is ascending; components are ordered by their
// smallest index.
std::vector<std::vector<uint32_t>> connected_components(std::span<const uint32_t> voxels,
                                                        const Eigen::Vector3i& dims);
// Overlapping voxel layers of [a.min.z, a.max.z] and [b.min.z, b.max.z] divided by the
// larger of the two layer counts; 0 for an empty box.
double vertical_overlap_fraction(const mapping::VoxelBox& a, const mapping::VoxelBox& b);
// The EMA step for an instance of n stored voxels (see the header comment).
double fusion_alpha(const SemanticMemoryConfig& c, size_t n);
// e <- normalize((1 - alpha) e + alpha p), in double; e unchanged (returns false) if the
// mixture has zero norm.
bool fuse_embedding(std::span<float> e, std::span<const float> p, double alpha);

// One query of the memory.
struct MemoryQuery {
  std::string text;              // a label (may be empty: set_query())
  std::vector<float> embedding;  // L2-normalised
  double weight = 1.0;           // > 0; relative weight v = weight / the largest weight
  std::optional<float> running_max;
};

// The largest of an instance's per-query normalised similarities (unweighted): what the
// per-query gates compare; 0 without queries.
float strongest_normalized(const ObjectInstance& inst);

class SemanticMemory {
 public:
  static common::Result<SemanticMemory> create(const SemanticMemoryConfig& config);

  // Sets / changes the query (any non-zero finite vector; stored L2-normalised): every query
  // is replaced by this one (text "", weight 1). The running max restarts; every instance is
  // re-scored (normalised similarity 0 until the next patch). Errors: empty, non-finite or
  // zero vector, empty model id, or a model id / dim other than those of the stored instances
  // and queries (clear() first).
  common::Status set_query(std::span<const float> query_embedding, std::string model_id);
  // Adds a query with its text and weight (> 0, finite); a query of the same text is replaced
  // (its embedding and weight; its running max restarts). The other queries keep theirs.
  // Every instance is re-scored. Errors as set_query() plus a bad weight and more than
  // kMaxQueries queries.
  common::Status add_query(std::string text, std::span<const float> query_embedding,
                           std::string model_id, double weight = 1.0);
  // Removes the query of that text (error when there is none); instances are re-scored.
  common::Status remove_query(std::string_view text);
  // Changes the weight of the query of that text (> 0, finite).
  common::Status set_weight(std::string_view text, double weight);
  static constexpr size_t kMaxQueries = 16;

  // See the header comment. `stamp` is the colour frame's stamp (first/last seen).
  common::Result<IntegrationStats> integrate(const clip::PatchEmbeddings& patches,
                                             const DepthFrame& frame, const mapping::VoxelMap& map,
                                             common::Time stamp);
  // Steps 2-6 on given (patch, voxel) pairs (any order, duplicates allowed); pairs whose voxel
  // is not OCCUPIED are ignored. Errors as integrate() plus out-of-range patch / voxel.
  common::Result<IntegrationStats> integrate_patch_voxels(const clip::PatchEmbeddings& patches,
                                                          std::span<const PatchVoxel> pairs,
                                                          const mapping::VoxelMap& map,
                                                          common::Time stamp);
  // Step 1 only (stateless apart from the config): sorted unique pairs. `patch_mask`
  // (rows*cols bytes, non-zero = wanted) restricts it to some patches; empty = all.
  common::Result<std::vector<PatchVoxel>> project(const clip::PatchEmbeddings& patches,
                                                  const DepthFrame& frame,
                                                  const mapping::VoxelMap& map,
                                                  std::span<const uint8_t> patch_mask = {},
                                                  size_t* pixels_used = nullptr) const;

  // e_R (paper eq. 2): w_i = 1 / (d_i + epsilon) over the instances whose centroid is within
  // r_m of center_m (d_i = distance to the centroid), v = sum w e / sum w, e_R = v / |v|.
  // The zero vector (dim values; empty before any query / instance) when none is in range or
  // |v| = 0. With region_gate_fraction > 0 only the instances passing that gate count (here
  // and in embeddings_near_segment).
  std::vector<float> region_embedding(const Eigen::Vector3d& center_m, double r_m) const;
  // The embeddings of the instances whose centroid is within radius_m of the segment
  // a_m -> b_m (a point when a = b), by id; the spans stay valid until the memory changes.
  // The signature of the temporal cache's ObjectEmbeddingSource (object fallback).
  std::vector<std::span<const float>> embeddings_near_segment(const Eigen::Vector3d& a_m,
                                                              const Eigen::Vector3d& b_m,
                                                              double radius_m) const;
  // <e, q> for query index q (0 without that query or for a vector of another size).
  float similarity_to_query(std::span<const float> embedding, size_t q = 0) const;
  // clamp(raw / running max of q, -1, 1); 0 while q has no positive running max.
  float normalized(float raw_similarity, size_t q = 0) const;
  // max_q v_q clamp(<e, q> / running max of q, -1, 1) over the queries with a positive running
  // max; 0 when none has one or for a vector of another size. One query:
  // normalized(similarity_to_query(e)).
  float combined(std::span<const float> embedding) const;

  // Max patch-query similarity of query q since it was set; 0 before the first patch.
  float running_max(size_t q = 0) const {
    return q < queries_.size() ? queries_[q].running_max.value_or(0.0f) : 0.0f;
  }
  bool has_running_max(size_t q = 0) const {
    return q < queries_.size() && queries_[q].running_max.has_value();
  }
  bool has_query() const { return !queries_.empty(); }
  // The first query's embedding (empty without one).
  const std::vector<float>& query() const;
  const std::vector<MemoryQuery>& queries() const { return queries_; }
  // The index of the query of that text; nullopt when there is none.
  std::optional<size_t> query_index(std::string_view text) const;
  // v_q = weight_q / the largest weight (1 for the highest; 0 for an unknown index).
  float relative_weight(size_t q) const;
  const std::string& model_id() const { return model_id_; }
  uint32_t dim() const { return dim_; }

  // Sorted by id (ascending).
  const std::vector<ObjectInstance>& instances() const { return instances_; }
  const ObjectInstance* find(uint64_t id) const;
  // Heap + record bytes of the instances: records, embeddings and voxel sets (capacities).
  size_t footprint_bytes() const;
  // What a dense per-voxel field of `dim` floats over `map` would take.
  static size_t dense_field_bytes(const mapping::VoxelMap& map, uint32_t dim);

  // Drops every instance and the map layout; keeps the query (running max restarts).
  void clear();

  // Save / resume (docs/missions.md): the queries (texts, weights, embeddings, running maxes),
  // the model, every instance and the map layout as bytes, and back. load() replaces the
  // memory's state; errors (a truncated or malformed record, an instance whose embedding is
  // not of the model's dim or not finite, ids not increasing) leave the memory unchanged.
  void save(common::ByteWriter& w) const;
  common::Status load(common::ByteReader& r);

  const SemanticMemoryConfig& config() const { return config_; }

 private:
  explicit SemanticMemory(const SemanticMemoryConfig& config) : config_(config) {}

  common::Status check_patches(const clip::PatchEmbeddings& patches) const;
  common::Status check_layout(const mapping::VoxelMap& map) const;
  // region_gate_fraction: whether an instance may be pooled (e_R, object fallback).
  bool passes_use_gate(const ObjectInstance& inst) const;
  // Patch similarities -> mask of gated patches; returns the would-be running max per query.
  std::vector<float> gate(const clip::PatchEmbeddings& patches, std::vector<uint8_t>& mask,
                          IntegrationStats& stats) const;
  // Steps 2 (commit) to 6 on sorted unique pairs of gated patches and OCCUPIED voxels.
  void commit(const clip::PatchEmbeddings& patches, std::span<const PatchVoxel> pairs,
              const mapping::VoxelMap& map, common::Time stamp, const std::vector<float>& new_max,
              IntegrationStats& stats);
  common::Status check_query(std::span<const float> embedding, const std::string& model_id,
                             std::vector<float>& normalized) const;
  // Raw similarities of an instance to every query, then rescore_all().
  void resimilarize_all();
  void score(ObjectInstance& inst) const;  // the per-query normalised values and the combination
  void rescore_all();
  void add_component(const clip::PatchEmbeddings& patches, uint32_t patch,
                     std::span<const uint32_t> component, const mapping::VoxelMap& map,
                     common::Time stamp, IntegrationStats& stats);
  void refresh_geometry(ObjectInstance& inst, const mapping::VoxelMap& map) const;

  SemanticMemoryConfig config_;
  std::vector<MemoryQuery> queries_;
  std::vector<float> relative_weights_;  // v_q, kept with queries_
  std::string model_id_;
  uint32_t dim_ = 0;
  std::vector<ObjectInstance> instances_;
  uint64_t next_id_ = 1;
  // Map layout fixed by the first integration (linear indices depend on it).
  std::optional<Eigen::Vector3i> layout_dims_;
  Eigen::Vector3d layout_origin_ = Eigen::Vector3d::Zero();
  double layout_resolution_m_ = 0.0;
  // Scratch (reused across frames).
  std::vector<PatchVoxel> pairs_;
  std::vector<uint32_t> merge_;
};

}  // namespace sage::semantics
