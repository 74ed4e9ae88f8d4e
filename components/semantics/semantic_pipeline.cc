#include "components/semantics/semantic_pipeline.h"

#include <algorithm>
#include <span>
#include <utility>

#include "components/common/config.h"

namespace sage::semantics {

using common::Error;

void declare_config(SemanticPipelineConfig& c, common::ConfigDeclarer& d) {
  d.name("SemanticPipelineConfig");
  d.nested("memory", c.memory);
  d.nested("cache", c.cache);
  d.nested("frontier_store", c.frontier_store);
  d.nested("object_frontiers", c.object_frontiers);
  d.field("region_radius_m", c.region_radius_m, "m").in_range(0.1, 50.0);
  d.field("object_visit_radius_m", c.object_visit_radius_m, "m").in_range(0.0, 10.0);
  d.field("object_reach_m", c.object_reach_m, "m").in_range(0.0, 10.0);
}

SemanticPipelineConfig paper_faithful(SemanticPipelineConfig c) {
  c.memory = paper_faithful(c.memory);
  c.object_frontiers = paper_faithful(c.object_frontiers);
  c.object_reach_m = 0.0;
  return c;
}

namespace {
bool all_zero(std::span<const float> v) {
  return std::all_of(v.begin(), v.end(), [](float x) { return x == 0.0f; });
}

// The memory as the cache's object fallback.
class MemoryObjects final : public ObjectEmbeddingSource {
 public:
  explicit MemoryObjects(const SemanticMemory& m) : m_(m) {}
  std::vector<std::span<const float>> embeddings_near_segment(const Eigen::Vector3d& a,
                                                              const Eigen::Vector3d& b,
                                                              double r) const override {
    return m_.embeddings_near_segment(a, b, r);
  }

 private:
  const SemanticMemory& m_;
};
}  // namespace

common::Result<std::shared_ptr<SemanticPipeline>> SemanticPipeline::create(
    const SemanticPipelineConfig& config) {
  if (auto s = common::validate(config); !s.ok()) return Error{s.error().message};
  auto m = SemanticMemory::create(config.memory);
  if (!m.ok()) return Error{"semantic memory: " + m.error().message};
  auto t = TemporalCache::create(config.cache);
  if (!t.ok()) return Error{"temporal cache: " + t.error().message};
  auto s = FrontierEmbeddingStore::create(config.frontier_store);
  if (!s.ok()) return Error{"frontier store: " + s.error().message};
  auto o = ObjectFrontiers::create(config.object_frontiers);
  if (!o.ok()) return Error{"object frontiers: " + o.error().message};
  return std::shared_ptr<SemanticPipeline>(
      new SemanticPipeline(config, std::move(*m), std::move(*t), std::move(*s), std::move(*o)));
}

common::Status SemanticPipeline::set_query(const clip::TextEmbedding& query) {
  visited_instances_.clear();  // a new query makes every instance a candidate again
  if (memory_.has_query() && !memory_.instances().empty() && query.model_id != memory_.model_id()) {
    return Error{"query model '" + query.model_id + "' differs from the memory's '" +
                 memory_.model_id() + "'"};
  }
  return memory_.set_query(query.embedding, query.model_id);
}

common::Status SemanticPipeline::add_query(const clip::TextEmbedding& query, double weight) {
  if (query.text.empty()) return Error{"add_query: a query needs its text"};
  return memory_.add_query(query.text, query.embedding, query.model_id, weight);
}

common::Status SemanticPipeline::remove_query(std::string_view text) {
  return memory_.remove_query(text);
}

common::Status SemanticPipeline::observe(std::shared_ptr<const clip::PatchEmbeddings> patches,
                                         const DepthFrame& frame, const mapping::VoxelMap& map,
                                         common::Time stamp) {
  if (!patches) return Error{"no patches"};
  if (!memory_.has_query()) return Error{"no query embedding yet"};
  if (patches->model_id != memory_.model_id()) {
    return Error{"patches of model '" + patches->model_id + "', query of '" + memory_.model_id() +
                 "'"};
  }
  // Both steps validate the frame the same way (depth_frame.h); the memory first, so that a
  // rejected frame reaches neither.
  auto m = memory_.integrate(*patches, frame, map, stamp);
  if (!m.ok()) return Error{"semantic memory: " + m.error().message};
  auto c = cache_.add_frame(std::move(patches), frame, map);
  if (!c.ok()) return Error{"temporal cache: " + c.error().message};
  ++frames_;
  return common::ok_status();
}

void SemanticPipeline::on_cycle_begin(const planning::PolicyContext& context) {
  region_s_.clear();
  frontier_s_.clear();
  stats_ = {};
  if (context.decomposition != nullptr && memory_.has_query()) {
    for (const auto& cell : context.decomposition->cells()) {
      for (const auto& zone : cell.zones) {
        if (zone.kind != planning::ZoneKind::kFree) continue;  // unknown zones: e_R = 0
        ++stats_.free_zones;
        const Eigen::Vector3d c = zone.active ? zone.active_centre_m : zone.centre_m;
        const std::vector<float> e = memory_.region_embedding(c, config_.region_radius_m);
        if (all_zero(e)) continue;
        ++stats_.zones_with_objects;
        region_s_[zone.id] = memory_.combined(e);
      }
    }
  }
  if (context.frontiers != nullptr && memory_.has_query()) {
    const MemoryObjects objects(memory_);
    auto r = store_.update(*context.frontiers, cache_, context.robot_m, &objects);
    if (r.ok()) {
      for (planning::FrontierId id : store_.ids()) {
        const FrontierEmbedding* fe = store_.get(id);
        if (fe == nullptr) continue;
        ++stats_.frontiers;
        if (fe->from_cache) ++stats_.frontiers_from_cache;
        if (fe->from_objects) ++stats_.frontiers_from_objects;
        FrontierSemantics s;
        s.confidence = fe->c;
        s.similarity = all_zero(fe->e) ? 0.0 : static_cast<double>(memory_.combined(fe->e));
        frontier_s_[id] = s;
      }
    }
  }
}

void SemanticPipeline::on_sop_done() { cache_.reset(); }

std::optional<double> SemanticPipeline::region_similarity(planning::ZoneId zone) const {
  auto it = region_s_.find(zone);
  if (it == region_s_.end()) return std::nullopt;
  return it->second;
}

FrontierSemantics SemanticPipeline::frontier_semantics(planning::FrontierId frontier) const {
  auto it = frontier_s_.find(frontier);
  return it == frontier_s_.end() ? FrontierSemantics{} : it->second;
}

std::vector<planning::ExtraViewpoint> SemanticPipeline::object_viewpoints(
    const planning::PolicyContext& context) {
  if (context.map == nullptr || context.decomposition == nullptr || !memory_.has_query()) {
    return {};
  }
  std::vector<planning::ExtraViewpoint> out;
  std::set<uint64_t> deferred;
  for (auto it = deferred_.begin(); it != deferred_.end();) {
    deferred.insert(it->first);
    it = --it->second <= 0 ? deferred_.erase(it) : std::next(it);
  }
  const auto& instances = memory_.instances();
  std::vector<float> running_maxes;
  for (size_t q = 0; q < memory_.queries().size(); ++q) {
    running_maxes.push_back(memory_.running_max(q));
  }
  std::vector<Withheld> why;
  for (const ObjectViewpoint& ov :
       objects_.compute(instances, running_maxes, *context.map, *context.decomposition,
                        context.coverage_path, context.robot_m, &why)) {
    const planning::ExtraViewpoint& v = ov.viewpoint;
    if (visited_instances_.count(v.tag) != 0 || deferred.count(v.tag) != 0) continue;
    if ((v.position_m - context.robot_m).norm() < config_.object_visit_radius_m) {
      visited_instances_.insert(v.tag);
      continue;
    }
    out.push_back(v);
  }
  withheld_.clear();
  for (size_t i = 0; i < instances.size(); ++i) {
    if (strongest_normalized(instances[i]) < static_cast<float>(config_.memory.gate_fraction)) {
      continue;
    }
    Withheld w = why[i];
    if (w == Withheld::kOffered && deferred.count(instances[i].id) != 0) w = Withheld::kDeferred;
    if (visited_instances_.count(instances[i].id) != 0) w = Withheld::kVisited;
    if (w != Withheld::kOffered) withheld_.push_back({instances[i].id, w});
  }
  return out;
}

void SemanticPipeline::on_vehicle_position(const Eigen::Vector3d& p) {
  if (!(config_.object_reach_m > 0.0) || !p.allFinite()) return;
  for (const ObjectInstance& inst : memory_.instances()) {
    if (inst.box_m.is_empty()) continue;
    const Eigen::Vector3d q = p.cwiseMax(inst.box_m.min).cwiseMin(inst.box_m.max);
    if ((p - q).norm() <= config_.object_reach_m) visited_instances_.insert(inst.id);
  }
}

std::optional<double> SemanticPipeline::object_similarity(uint64_t tag) const {
  const ObjectInstance* i = memory_.find(tag);
  if (i == nullptr) return std::nullopt;
  return i->normalized_similarity;
}

size_t SemanticPipeline::footprint_bytes() const {
  return memory_.footprint_bytes() + cache_.footprint_bytes() + store_.footprint_bytes();
}

}  // namespace sage::semantics
