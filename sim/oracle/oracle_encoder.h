// The simulation ORACLE CLIP encoder. THIS IS SIMULATED PERCEPTION: it does not look at
// the RGB pixels at all. It reads the simulator's instance-id image and ground-truth labels
// and produces CLIP-like patch embeddings whose cosine similarities to its text embeddings
// follow configured levels. The real encoder (LibTorch, components/clip) serves the same
// clip::Encoder interface; consumers cannot tell them apart except by model_id /
// feature_type ("oracle").
//
// Model (docs/clip.md, "Oracle encoder"). An orthonormal set of "semantic" directions is
// built once from Gaussian vectors seeded by a hash of (model_id, kind, name), then
// Gram-Schmidt: a shared offset o, an image-only mean m_i, a text-only mean m_t, one
// direction per related group g (ungrouped categories get a group of their own), one per
// category e, and structure, no-return, far, unknown-object, unknown-query and mixture
// directions. With k = sqrt(1 + dim * noise_sigma^2) (the expected norm gain of the noise):
//   text(query c)      = alpha o + beta g(c) + gamma e(c) + tau m_t
//   image(object of c) = a o + mu m_i + b g(c) + c_ e(c) + nu n(instance)
//   image(structure)   = a_s o + mu m_i + r e_structure      (likewise no-return, far)
// where n(instance) is a per-instance direction orthogonal to every semantic direction,
// alpha*a = k*unrelated, beta*b = k*(related - unrelated), gamma*c_ = k*(same - related),
// alpha*a_s = k*structure, a^2 + mu^2 = image_unrelated, alpha^2 + tau^2 = text_unrelated
// (beta = gamma; a^2 / image_unrelated = alpha^2 / text_unrelated). So a
// full, near patch of c scores `same_category` with query c, of a related category
// `related`, of any other object `unrelated_object`, of walls/floor `structure`.
//
// Patch embedding: pixels are assigned to the patch containing their centre (the grid
// of clip::grid_crop; pixels outside the crop are ignored). A pixel's instance id says what
// it shows: > 0 a ground-truth object, 0 structure, < 0 no return; an id > 0 missing from
// the ground truth is an unrelated "unknown object" (counted in stats()). An object at
// distance d from the camera (to its box; no falloff without
// SimulatedPerception::camera_position_m) has strength s(d) = 1 up to falloff_near_m,
// falling linearly to 0 at falloff_far_m; weight w*s goes to its prototype, w*(1-s) to
// the "far" prototype (which scores `structure`). With pixel fractions w_i:
//   m = sum w_i p_i,   e = m + sqrt(1 - |m|^2) x_mix,   out = normalize(e + eta)
// x_mix is a direction no text reaches, so text-image similarity is exactly the
// pixel-weighted mean of the levels before noise. eta ~ N(0, noise_sigma^2 I), seeded by
// hash(seed, rgb.stamp ns, patch index): the same stamp gives the same noise (lockstep
// runs repeat). The global embedding is the same mix over the whole crop.
//
// Text: relevant_categories(query) of the category table (synonyms, plurals). Several
// targets T (e.g. "table") share alpha, beta, gamma and get the sum of their group and
// category directions with tau shrunk to keep unit length, so every target scores
// `same_category`; if that does not fit (too many targets) the normalised mean of the
// single-target embeddings is used (lower similarities). No target: the unknown-query
// embedding, which scores `unknown_query` with objects and less with structure.
//
// Not thread-safe (encode_image reuses scratch buffers).
#pragma once

#include <cstdint>
#include <memory>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "components/clip/encoder.h"
#include "components/common/config_fwd.h"
#include "components/common/image.h"
#include "components/common/result.h"
#include "sim/scene/categories.h"
#include "sim/scene/scene.h"

namespace sage::sim::oracle {

struct OracleConfig {
  uint32_t dim = 512;      // embedding size (CLIP ViT-B/32: 512)
  uint32_t grid_rows = 7;  // patch grid (ViT-B/32 at 224 px: 7 x 7)
  uint32_t grid_cols = 7;
  std::string crop_mode = "center";  // "center" | "squash", as the real encoder
  // Target cosine similarities (text query vs. a full, near patch), noise-free mean.
  double same_category_similarity = 0.30;     // the queried category
  double related_similarity = 0.20;           // same related group (chair ~ sofa)
  double unrelated_object_similarity = 0.12;  // any other object, unknown ids
  double structure_similarity = 0.08;         // walls, floor, ceiling (id 0); far objects
  double no_return_similarity = 0.05;         // no return (id < 0)
  double unknown_query_similarity = 0.06;     // a query the table does not know, vs objects
  // Modality-gap shape: image-image cosine between unrelated objects, text-text cosine
  // between unrelated queries.
  double image_unrelated_similarity = 0.50;
  double text_unrelated_similarity = 0.75;
  double falloff_near_m = 3.0;  // full strength up to here (camera to object box)
  double falloff_far_m = 10.0;  // structure level from here on; linear in between
  double noise_sigma = 0.01;    // per component; ~ std of each cosine similarity
  // Confusions (instance-level false positives and misses, as a real CLIP makes them): each
  // ground-truth object is, with this probability, confused with another category present in
  // the scene (chosen by a hash of the seed and its instance id, so every planner and trial
  // sees the same confusions): its image prototype mixes the other category's group and
  // category directions with weight confusion_weight into its own (levels for it become
  // approximately unrelated + w (same - unrelated) for the other category's query and
  // related + (1 - w) (same - related) for its own). 0 = none (the default profile).
  double confusion_probability = 0.0;
  double confusion_weight = 0.8;
  uint64_t seed = 0;                   // noise and confusion seed
  std::string model_id = "oracle-v1";  // also salts the prototype directions
};

// The oracle profiles (docs/clip.md, "Oracle profiles"): "default" (the levels above) and
// "pessimistic" (lower contrast between the target and related categories, confusions,
// more noise and a shorter falloff; its own model_id). Error for another name.
common::Result<OracleConfig> oracle_profile(std::string_view name);
void declare_config(OracleConfig& c, common::ConfigDeclarer& d);

// One ground-truth object. The box is axis-aligned in world ENU (an oriented box: use
// its axis-aligned hull, as oracle_objects() does); only its distance to the camera is used.
struct OracleObject {
  int32_t instance_id = 0;  // > 0, as in the instance image
  std::string category;     // canonical category name of the table
  Eigen::Vector3d box_center_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d box_size_m = Eigen::Vector3d::Zero();  // full extents, >= 0
};
// The scene's objects with the axis-aligned hulls of their bounds.
std::vector<OracleObject> oracle_objects(const Scene& scene);

struct OracleStats {
  uint64_t frames = 0;             // successful encode_image calls
  uint64_t unknown_id_pixels = 0;  // pixels (in the crop) with an id > 0 not in the ground truth
  uint64_t unknown_id_frames = 0;  // frames with at least one such pixel
  int32_t last_unknown_id = 0;     // the most recent such id (0 = none yet)
};

class OracleEncoder final : public clip::Encoder {
 public:
  // Validates the config and builds the prototypes. Errors: invalid config, levels that
  // cannot be realised (e.g. noise too large for the similarity levels), dim too small
  // for the table's categories + groups.
  static common::Result<std::unique_ptr<OracleEncoder>> create(const OracleConfig& config,
                                                               const CategoryTable& table);

  // Replaces the ground truth. Errors (the previous ground truth is kept): id <= 0,
  // duplicate id, category not in the table, non-finite box, negative size.
  common::Status set_ground_truth(std::vector<OracleObject> objects);
  size_t object_count() const { return objects_.size(); }

  const std::string& model_id() const override { return config_.model_id; }
  std::string_view backend() const override { return "oracle"; }
  std::string_view feature_type() const override { return "oracle"; }
  uint32_t dim() const override { return config_.dim; }
  bool needs_simulated_perception() const override { return true; }
  // Needs sim->instance: 32SC1, same size as `rgb` (rgb8 / bgr8, content unused). Errors
  // for missing/mismatched side information, a non-finite camera position, or a crop
  // smaller than the grid (fewer pixels than patches along a side).
  common::Result<clip::PatchEmbeddings> encode_image(const common::Image& rgb,
                                                     const clip::SimulatedPerception* sim) override;
  common::Result<clip::TextEmbedding> encode_text(std::string_view text) override;

  const OracleConfig& config() const { return config_; }
  const OracleStats& stats() const { return stats_; }

  // The category an object's prototype is confused with ("" = none), for tests / reports.
  std::string confused_category(int32_t instance_id) const;

  // Noise-free, full-strength unit image prototype of what a pixel with `instance_id`
  // shows (ground-truth object, unknown object, 0 structure, < 0 no return); the "far"
  // prototype; the mixture direction. For tests and diagnostics.
  std::span<const float> image_prototype(int32_t instance_id) const;
  std::span<const float> far_prototype() const { return row(kFarSlot); }
  std::span<const float> mixture_direction() const { return mixture_; }

 private:
  // Fixed image slots; ground-truth objects follow from kFirstObjectSlot.
  static constexpr uint32_t kStructureSlot = 0, kNoReturnSlot = 1, kFarSlot = 2, kUnknownSlot = 3,
                            kFirstObjectSlot = 4;
  struct Coefficients {
    double alpha, beta, gamma, tau;   // text: offset, group, category, text mean
    double a, mu, b, c, nu;           // object image: offset, image mean, group, category, instance
    double a_structure, a_no_return;  // image offsets of structure (and far), no return
    double alpha_unknown;             // text offset of an unknown query
  };
  struct Box {
    Eigen::Vector3d min_m, max_m;
  };

  OracleEncoder() = default;
  std::span<const float> row(uint32_t slot) const {
    return {image_protos_.data() + static_cast<size_t>(slot) * config_.dim, config_.dim};
  }
  uint32_t slot_of(int32_t id) const;
  std::vector<double> text_vector(const std::set<std::string>& targets) const;
  common::Status compose(std::span<const uint32_t> slots, std::span<const uint32_t> counts,
                         uint64_t noise_key, std::span<float> out);

  OracleConfig config_;
  CategoryTable table_;
  clip::CropMode crop_mode_ = clip::CropMode::kCenter;
  Coefficients k_{};
  // Semantic basis (rows of dim doubles).
  std::vector<double> basis_;
  size_t basis_count_ = 0;
  size_t offset_ = 0, image_mean_ = 0, text_mean_ = 0, structure_ = 0, no_return_ = 0, far_ = 0,
         unknown_object_ = 0, unknown_query_ = 0, mixture_index_ = 0;
  std::unordered_map<std::string, size_t> group_dir_;      // group key -> basis row
  std::unordered_map<std::string, size_t> category_dir_;   // category -> basis row
  std::unordered_map<std::string, std::string> group_of_;  // category -> group key
  std::vector<float> mixture_;

  // Ground truth.
  std::vector<OracleObject> objects_;
  std::vector<std::string> confused_;  // per object: the confused category or ""
  std::vector<Box> boxes_;             // per object slot - kFirstObjectSlot
  std::vector<float> image_protos_;    // slot-major, dim floats each
  std::vector<int32_t> dense_slot_;    // id -> slot for ids < dense_slot_.size() (0 = none)
  std::unordered_map<int32_t, uint32_t> sparse_slot_;  // ids beyond the dense table

  // Per-frame scratch (reused; no allocation in steady state).
  std::vector<int32_t> col_of_x_, row_of_y_;
  std::vector<uint32_t> counts_;                // patch-major, slot_count() per patch
  std::vector<std::vector<uint32_t>> touched_;  // per patch (+1 global): touched slots
  std::vector<uint32_t> touched_counts_;
  std::vector<float> strength_;  // per slot, this frame
  std::vector<double> mix_;
  OracleStats stats_;
};

}  // namespace sage::sim::oracle
