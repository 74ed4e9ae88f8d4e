// SemanticPipeline: the semantic half of SAGE as one object (paper §3; docs/sage.md), the
// SemanticField the SAGE / Semantics cost policies read.
//
//   auto p = SemanticPipeline::create(config);
//   p->set_query(text_embedding);                    // START / SET_QUERY (one query)
//   p->add_query(door_embedding, 2.0);               // several: by text, with a weight
//   p->observe(patches, depth_frame, map, stamp);     // every PatchEmbeddings_ with its depth
//   auto policy = SagePolicy::create(p);              // planning reads it each cycle
//
// observe() feeds both the object memory (§3.2) and the temporal cache (§3.3). At the start
// of each replanning cycle on_cycle_begin() computes e_R -> s_R for every FREE zone (region
// radius r around the zone centre; unknown zones have e_R = 0) and e_F / c_F -> s_F for
// every frontier (the frontier store merges persisting frontiers, falls back to the objects
// along the robot -> viewpoint ray); then on_sop_done() resets the cache. Similarities are
// normalised by the memory's running max of patch-query similarity, per query, and combined
// over the queries as the memory's weighted max (semantic_memory.h).
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <set>

#include "components/clip/encoder.h"
#include "components/semantics/depth_frame.h"
#include "components/semantics/object_frontiers.h"
#include "components/semantics/sage_cost.h"
#include "components/semantics/semantic_memory.h"
#include "components/semantics/temporal_cache.h"

namespace sage::semantics {

struct SemanticPipelineConfig {
  SemanticMemoryConfig memory;
  TemporalCacheConfig cache;
  FrontierEmbeddingStoreConfig frontier_store;
  ObjectFrontierConfig object_frontiers;
  // m, r of e_R (paper §3.2): instances within this distance of a free-zone centre pool into
  // its embedding. About the size of a zone (FALCON's cells are ~3-4 m) so that a zone is
  // scored by the objects in and right around it.
  double region_radius_m = 2.5;
  // m: an object-frontier viewpoint closer than this to the robot counts as visited, and its
  // instance gets no object viewpoint again (the paper is silent; without it the SOP keeps
  // choosing the viewpoint the vehicle is already at and the vehicle stalls).
  double object_visit_radius_m = 0.5;
  // Beyond the paper (docs/sage.md, "Changes"): an instance also counts as visited (no object
  // viewpoint again) once the vehicle came within this of its box, tracked at every vehicle
  // position (on_vehicle_position); 0: only by reaching its viewpoint.
  double object_reach_m = 1.0;
};
void declare_config(SemanticPipelineConfig& c, common::ConfigDeclarer& d);

// `c` with every rule this project added to the parts the paper leaves open set back to the
// first, paper-faithful implementation (planner "sage-paper", docs/sage.md "Changes"); the
// constants the paper fixes and the geometric ones are left as configured.
SemanticPipelineConfig paper_faithful(SemanticPipelineConfig c);

// A strong instance (normalised similarity >= the memory's gate fraction) that got no object
// viewpoint in the last cycle, and why.
struct WithheldInstance {
  uint64_t instance_id = 0;
  Withheld reason = Withheld::kOutOfRange;
};

struct PipelineCycleStats {
  size_t free_zones = 0;
  size_t zones_with_objects = 0;  // e_R != 0
  size_t frontiers = 0;
  size_t frontiers_from_cache = 0;
  size_t frontiers_from_objects = 0;
};

class SemanticPipeline final : public SemanticField {
 public:
  static common::Result<std::shared_ptr<SemanticPipeline>> create(
      const SemanticPipelineConfig& config);

  // A new or changed query: every query is replaced by this one; the memory re-scores its
  // instances, the running max restarts, every instance is a candidate again.
  common::Status set_query(const clip::TextEmbedding& query);
  // Several queries (semantic_memory.h): adds one by its text with its weight (> 0), or
  // replaces the embedding and weight of the query of that text; the others keep their running
  // max; instances the vehicle already reached stay visited.
  common::Status add_query(const clip::TextEmbedding& query, double weight);
  common::Status remove_query(std::string_view text);
  common::Status set_weight(std::string_view text, double weight) {
    return memory_.set_weight(text, weight);
  }
  bool has_query() const { return memory_.has_query(); }

  // One PatchEmbeddings_ with the depth frame of its stamp. Errors (bad frame, model / dim
  // mismatch, ...) leave memory and cache unchanged.
  common::Status observe(std::shared_ptr<const clip::PatchEmbeddings> patches,
                         const DepthFrame& frame, const mapping::VoxelMap& map, common::Time stamp);

  // SemanticField
  void on_cycle_begin(const planning::PolicyContext& context) override;
  void on_sop_done() override;
  std::optional<double> region_similarity(planning::ZoneId zone) const override;
  FrontierSemantics frontier_semantics(planning::FrontierId frontier) const override;
  std::vector<planning::ExtraViewpoint> object_viewpoints(
      const planning::PolicyContext& context) override;
  std::optional<double> object_similarity(uint64_t tag) const override;

  const SemanticMemory& memory() const { return memory_; }
  const TemporalCache& cache() const { return cache_; }
  const PipelineCycleStats& last_cycle() const { return stats_; }
  uint64_t frames_observed() const { return frames_; }
  // Instances whose object viewpoint the vehicle has reached (no object viewpoint again).
  const std::set<uint64_t>& visited_instances() const { return visited_instances_; }
  // The strong instances the last object_viewpoints() call gave no viewpoint, by id.
  const std::vector<WithheldInstance>& withheld() const { return withheld_; }
  // A saved memory (SemanticMemory::load; resume): the cache starts empty.
  common::Status restore_memory(common::ByteReader& r) { return memory_.load(r); }
  // Every instance a candidate again (SET_QUERY: a new search).
  void forget_visits() { visited_instances_.clear(); }
  // An instance whose object viewpoint cannot be flown to (the explorer's trajectory planner
  // failed on it twice in a row): treated as visited, no object viewpoint again this query.
  void drop_object(uint64_t instance_id) { visited_instances_.insert(instance_id); }
  // An instance that gets no object viewpoint for the next `cycles` object_viewpoints() calls
  // (its approach ends in unknown space now; withheld as "deferred").
  void defer_object(uint64_t instance_id, int cycles) {
    if (cycles > 0) deferred_[instance_id] = cycles;
  }
  // The vehicle's position (every odometry): with object_reach_m > 0, instances whose box is
  // within that distance count as visited.
  void on_vehicle_position(const Eigen::Vector3d& position_m);
  // Memory + cache + frontier store.
  size_t footprint_bytes() const;

 private:
  SemanticPipeline(const SemanticPipelineConfig& c, SemanticMemory m, TemporalCache t,
                   FrontierEmbeddingStore s, ObjectFrontiers o)
      : config_(c),
        memory_(std::move(m)),
        cache_(std::move(t)),
        store_(std::move(s)),
        objects_(std::move(o)) {}

  SemanticPipelineConfig config_;
  SemanticMemory memory_;
  TemporalCache cache_;
  FrontierEmbeddingStore store_;
  ObjectFrontiers objects_;
  std::map<planning::ZoneId, double> region_s_;  // free zones with e_R != 0
  std::map<planning::FrontierId, FrontierSemantics> frontier_s_;
  std::set<uint64_t> visited_instances_;
  std::map<uint64_t, int> deferred_;  // instance -> object_viewpoints() calls left
  std::vector<WithheldInstance> withheld_;
  PipelineCycleStats stats_;
  uint64_t frames_ = 0;
};

}  // namespace sage::semantics
