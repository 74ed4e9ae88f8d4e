#include "components/semantics/semantic_memory.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iterator>
#include <limits>
#include <string>
#include <utility>

#include "components/common/config.h"

namespace sage::semantics {

using common::Error;
using common::Result;
using common::Status;
using Eigen::Vector3d;
using Eigen::Vector3i;
using mapping::VoxelBox;
using mapping::VoxelMap;
using mapping::VoxelState;

SemanticMemoryConfig paper_faithful(SemanticMemoryConfig c) {
  c.largest_component_only = false;
  c.region_gate_fraction = 0.0;
  return c;
}

void declare_config(SemanticMemoryConfig& c, common::ConfigDeclarer& d) {
  d.name("SemanticMemoryConfig");
  d.field("pixel_stride", c.pixel_stride, "px").in_range(1, 64);
  d.field("min_depth_m", c.min_depth_m, "m").at_least(0.0);
  d.field("max_depth_m", c.max_depth_m, "m").greater_than(0.0);
  d.field("gate_fraction", c.gate_fraction, "1").in_range(0.0, 1.0);
  d.field("min_component_voxels", c.min_component_voxels, "voxels").at_least(1);
  d.field("association_margin_voxels", c.association_margin_voxels, "voxels").in_range(0, 10);
  d.field("min_vertical_overlap", c.min_vertical_overlap, "1").in_range(0.0, 1.0);
  d.field("association_cosine", c.association_cosine, "1").in_range(-1.0, 1.0);
  d.field("alpha_max", c.alpha_max, "1").greater_than(0.0).less_than(1.0);
  d.field("alpha_min", c.alpha_min, "1").greater_than(0.0).less_than(1.0);
  d.field("alpha_ref_voxels", c.alpha_ref_voxels, "voxels").greater_than(0.0);
  d.field("max_voxels_per_instance", c.max_voxels_per_instance, "voxels").at_least(1);
  d.field("region_epsilon_m", c.region_epsilon_m, "m").greater_than(0.0);
  d.field("largest_component_only", c.largest_component_only);
  d.field("region_gate_fraction", c.region_gate_fraction, "1").in_range(0.0, 1.0);
  d.check(c.min_depth_m < c.max_depth_m, "min_depth_m must be < max_depth_m");
  d.check(c.alpha_min <= c.alpha_max, "alpha_min must be <= alpha_max");
}

namespace {

Vector3i coords_of(uint32_t index, const Vector3i& dims) {
  const auto nx = static_cast<uint32_t>(dims.x());
  const auto ny = static_cast<uint32_t>(dims.y());
  const uint32_t x = index % nx;
  const uint32_t rest = index / nx;
  return Vector3i(static_cast<int>(x), static_cast<int>(rest % ny), static_cast<int>(rest / ny));
}

bool boxes_intersect(const VoxelBox& a, const VoxelBox& b) {
  if (a.empty() || b.empty()) return false;
  return (a.min.array() <= b.max.array()).all() && (b.min.array() <= a.max.array()).all();
}

}  // namespace

// ---------------------------------------------------------------- rules

std::vector<std::vector<uint32_t>> connected_components(std::span<const uint32_t> voxels,
                                                        const Vector3i& dims) {
  std::vector<std::vector<uint32_t>> out;
  const size_t n = voxels.size();
  if (n == 0) return out;
  std::vector<uint8_t> seen(n, 0);
  std::vector<size_t> queue;
  queue.reserve(n);
  const auto nx = static_cast<int64_t>(dims.x());
  const auto nxy = nx * static_cast<int64_t>(dims.y());
  for (size_t start = 0; start < n; ++start) {
    if (seen[start]) continue;
    seen[start] = 1;
    queue.clear();
    queue.push_back(start);
    for (size_t head = 0; head < queue.size(); ++head) {
      const uint32_t idx = voxels[queue[head]];
      const Vector3i v = coords_of(idx, dims);
      for (int dz = -1; dz <= 1; ++dz) {
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            if (dx == 0 && dy == 0 && dz == 0) continue;
            const Vector3i w = v + Vector3i(dx, dy, dz);
            if ((w.array() < 0).any() || (w.array() >= dims.array()).any()) continue;
            const int64_t lin = w.x() + nx * w.y() + nxy * w.z();
            const auto it =
                std::lower_bound(voxels.begin(), voxels.end(), static_cast<uint32_t>(lin));
            if (it == voxels.end() || *it != static_cast<uint32_t>(lin)) continue;
            const auto k = static_cast<size_t>(it - voxels.begin());
            if (seen[k]) continue;
            seen[k] = 1;
            queue.push_back(k);
          }
        }
      }
    }
    std::vector<uint32_t> comp;
    comp.reserve(queue.size());
    for (size_t k : queue) comp.push_back(voxels[k]);
    std::sort(comp.begin(), comp.end());
    out.push_back(std::move(comp));
  }
  return out;  // starts ascend, so components are ordered by their smallest index
}

double vertical_overlap_fraction(const VoxelBox& a, const VoxelBox& b) {
  if (a.empty() || b.empty()) return 0.0;
  const int overlap = std::min(a.max.z(), b.max.z()) - std::max(a.min.z(), b.min.z()) + 1;
  if (overlap <= 0) return 0.0;
  const int larger = std::max(a.max.z() - a.min.z() + 1, b.max.z() - b.min.z() + 1);
  return static_cast<double>(overlap) / static_cast<double>(larger);
}

double fusion_alpha(const SemanticMemoryConfig& c, size_t n) {
  const double a = c.alpha_max * c.alpha_ref_voxels / (c.alpha_ref_voxels + static_cast<double>(n));
  return std::clamp(a, c.alpha_min, c.alpha_max);
}

bool fuse_embedding(std::span<float> e, std::span<const float> p, double alpha) {
  if (e.size() != p.size()) return false;
  double n2 = 0.0;
  for (size_t i = 0; i < e.size(); ++i) {
    const double m = (1.0 - alpha) * static_cast<double>(e[i]) + alpha * static_cast<double>(p[i]);
    n2 += m * m;
  }
  const double norm = std::sqrt(n2);
  if (!(norm > 0.0) || !std::isfinite(norm)) return false;
  for (size_t i = 0; i < e.size(); ++i) {
    const double m = (1.0 - alpha) * static_cast<double>(e[i]) + alpha * static_cast<double>(p[i]);
    e[i] = static_cast<float>(m / norm);
  }
  return true;
}

// ---------------------------------------------------------------- SemanticMemory

Result<SemanticMemory> SemanticMemory::create(const SemanticMemoryConfig& config) {
  if (Status s = common::validate(config); !s.ok()) {
    return Error{"SemanticMemoryConfig: " + s.error().message};
  }
  return SemanticMemory(config);
}

Status SemanticMemory::check_query(std::span<const float> embedding, const std::string& model_id,
                                   std::vector<float>& q) const {
  if (embedding.empty()) return Error{"empty embedding"};
  if (model_id.empty()) return Error{"empty model id"};
  q.assign(embedding.begin(), embedding.end());
  for (float x : q) {
    if (!std::isfinite(x)) return Error{"non-finite embedding value"};
  }
  if (!clip::l2_normalize(q)) return Error{"zero embedding"};
  if (!instances_.empty() && (model_id != model_id_ || q.size() != dim_)) {
    return Error{"query model '" + model_id + "' (dim " + std::to_string(q.size()) +
                 ") differs from the stored instances' '" + model_id_ + "' (dim " +
                 std::to_string(dim_) + "); clear() first"};
  }
  return common::ok_status();
}

Status SemanticMemory::set_query(std::span<const float> query_embedding, std::string model_id) {
  std::vector<float> q;
  if (Status s = check_query(query_embedding, model_id, q); !s.ok()) {
    return Error{"set_query: " + s.error().message};
  }
  queries_.clear();
  queries_.push_back(MemoryQuery{"", std::move(q), 1.0, std::nullopt});
  model_id_ = std::move(model_id);
  dim_ = static_cast<uint32_t>(queries_[0].embedding.size());
  resimilarize_all();
  return common::ok_status();
}

Status SemanticMemory::add_query(std::string text, std::span<const float> query_embedding,
                                 std::string model_id, double weight) {
  if (!(weight > 0.0) || !std::isfinite(weight)) {
    return Error{"add_query: weight " + std::to_string(weight) + " (must be > 0 and finite)"};
  }
  std::vector<float> q;
  if (Status s = check_query(query_embedding, model_id, q); !s.ok()) {
    return Error{"add_query: " + s.error().message};
  }
  const std::optional<size_t> at = query_index(text);
  if (!queries_.empty() && (model_id != model_id_ || q.size() != dim_) &&
      !(at && queries_.size() == 1)) {
    return Error{"add_query: query model '" + model_id + "' (dim " + std::to_string(q.size()) +
                 ") differs from the other queries' '" + model_id_ + "' (dim " +
                 std::to_string(dim_) + ")"};
  }
  if (!at && queries_.size() >= kMaxQueries) {
    return Error{"add_query: at most " + std::to_string(kMaxQueries) + " queries"};
  }
  if (at) {
    queries_[*at] = MemoryQuery{std::move(text), std::move(q), weight, std::nullopt};
  } else {
    queries_.push_back(MemoryQuery{std::move(text), std::move(q), weight, std::nullopt});
  }
  model_id_ = std::move(model_id);
  dim_ = static_cast<uint32_t>(queries_.back().embedding.size());
  resimilarize_all();
  return common::ok_status();
}

Status SemanticMemory::remove_query(std::string_view text) {
  const std::optional<size_t> at = query_index(text);
  if (!at) return Error{"remove_query: no query '" + std::string(text) + "'"};
  queries_.erase(queries_.begin() + static_cast<std::ptrdiff_t>(*at));
  resimilarize_all();
  return common::ok_status();
}

Status SemanticMemory::set_weight(std::string_view text, double weight) {
  if (!(weight > 0.0) || !std::isfinite(weight)) {
    return Error{"set_weight: weight " + std::to_string(weight) + " (must be > 0 and finite)"};
  }
  const std::optional<size_t> at = query_index(text);
  if (!at) return Error{"set_weight: no query '" + std::string(text) + "'"};
  queries_[*at].weight = weight;
  resimilarize_all();
  return common::ok_status();
}

std::optional<size_t> SemanticMemory::query_index(std::string_view text) const {
  for (size_t q = 0; q < queries_.size(); ++q) {
    if (queries_[q].text == text) return q;
  }
  return std::nullopt;
}

const std::vector<float>& SemanticMemory::query() const {
  static const std::vector<float> kNone;
  return queries_.empty() ? kNone : queries_[0].embedding;
}

float SemanticMemory::relative_weight(size_t q) const {
  return q < relative_weights_.size() ? relative_weights_[q] : 0.0f;
}

void SemanticMemory::resimilarize_all() {
  double top = 0.0;
  for (const MemoryQuery& q : queries_) top = std::max(top, q.weight);
  relative_weights_.clear();
  for (const MemoryQuery& q : queries_) {
    // The highest weight is exactly 1 (one query: v = 1, every product exact).
    relative_weights_.push_back(q.weight == top ? 1.0f : static_cast<float>(q.weight / top));
  }
  for (ObjectInstance& inst : instances_) {
    inst.similarities.resize(queries_.size());
    for (size_t q = 0; q < queries_.size(); ++q) {
      inst.similarities[q] = clip::dot(inst.embedding, queries_[q].embedding);
    }
  }
  rescore_all();
}

void SemanticMemory::clear() {
  instances_.clear();
  instances_.shrink_to_fit();
  next_id_ = 1;
  layout_dims_.reset();
  for (MemoryQuery& q : queries_) q.running_max.reset();
}

Status SemanticMemory::check_patches(const clip::PatchEmbeddings& patches) const {
  if (queries_.empty()) return Error{"no query set (set_query first)"};
  if (Status s = patches.validate(); !s.ok()) return Error{"patches: " + s.error().message};
  if (patches.model_id != model_id_) {
    return Error{"patches of model '" + patches.model_id + "' but the query is of '" + model_id_ +
                 "'"};
  }
  if (patches.dim != dim_) {
    return Error{"patch dim " + std::to_string(patches.dim) + " != query dim " +
                 std::to_string(dim_)};
  }
  return common::ok_status();
}

Status SemanticMemory::check_layout(const VoxelMap& map) const {
  if (layout_dims_ && (map.dims() != *layout_dims_ || map.origin_m() != layout_origin_ ||
                       map.resolution_m() != layout_resolution_m_)) {
    return Error{
        "the map's layout (dims, origin, resolution) differs from the one the memory "
        "was built on"};
  }
  if (map.voxel_count() > std::numeric_limits<uint32_t>::max()) {
    return Error{"map too large for 32-bit voxel indices"};
  }
  return common::ok_status();
}

Result<std::vector<PatchVoxel>> SemanticMemory::project(const clip::PatchEmbeddings& patches,
                                                        const DepthFrame& frame,
                                                        const VoxelMap& map,
                                                        std::span<const uint8_t> patch_mask,
                                                        size_t* pixels_used) const {
  if (Status s = frame.validate(); !s.ok()) return s.error();
  if (Status s = frame.check_patches(patches); !s.ok()) return s.error();
  const size_t n_patches = static_cast<size_t>(patches.rows) * patches.cols;
  if (!patch_mask.empty() && patch_mask.size() != n_patches) {
    return Error{"patch mask of " + std::to_string(patch_mask.size()) + " entries for " +
                 std::to_string(n_patches) + " patches"};
  }
  const auto stride = static_cast<uint32_t>(config_.pixel_stride);
  const uint8_t* states = map.state_data();
  std::vector<PatchVoxel> out;
  size_t used = 0;
  const bool is16 = frame.depth.encoding == common::Encoding::kDepth16UC1;
  for (uint32_t v = 0; v < frame.depth.height; v += stride) {
    const uint8_t* row = frame.depth.data.data() + static_cast<size_t>(v) * frame.depth.step;
    for (uint32_t u = 0; u < frame.depth.width; u += stride) {
      // The value as DepthFrame::depth_at reads it (validate() checked the encoding and size).
      double z = 0.0;
      if (is16) {
        uint16_t mm = 0;
        std::memcpy(&mm, row + static_cast<size_t>(u) * 2, 2);
        z = 1e-3 * mm;
      } else {
        float m = 0.0f;
        std::memcpy(&m, row + static_cast<size_t>(u) * 4, 4);
        z = static_cast<double>(m);
      }
      if (!std::isfinite(z) || z <= 0.0 || z < config_.min_depth_m || z > config_.max_depth_m) {
        continue;
      }
      const std::optional<uint32_t> patch = frame.pixel_to_patch(u, v, z, patches);
      if (!patch || (!patch_mask.empty() && patch_mask[*patch] == 0)) continue;
      const Vector3i voxel = map.voxel_of(frame.point_world(u, v, z));
      if (!map.is_in_box(voxel)) continue;
      const size_t lin = map.linear_index(voxel);
      if (states[lin] != static_cast<uint8_t>(VoxelState::kOccupied)) continue;
      ++used;
      const PatchVoxel pv{*patch, static_cast<uint32_t>(lin)};
      if (out.empty() || out.back() != pv) out.push_back(pv);  // neighbours often repeat
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  if (pixels_used != nullptr) *pixels_used = used;
  return out;
}

std::vector<float> SemanticMemory::gate(const clip::PatchEmbeddings& patches,
                                        std::vector<uint8_t>& mask, IntegrationStats& stats) const {
  const size_t n = static_cast<size_t>(patches.rows) * patches.cols;
  const size_t nq = queries_.size();
  std::vector<float> sim(n * nq);
  std::vector<float> new_max(nq);
  float frame_max_all = -std::numeric_limits<float>::infinity();
  for (size_t q = 0; q < nq; ++q) {
    float frame_max = -std::numeric_limits<float>::infinity();
    for (size_t p = 0; p < n; ++p) {
      const float s =
          clip::dot(std::span<const float>(patches.patches.data() + p * patches.dim, patches.dim),
                    queries_[q].embedding);
      sim[q * n + p] = s;
      frame_max = std::max(frame_max, s);
    }
    const std::optional<float>& rm = queries_[q].running_max;
    new_max[q] = rm ? std::max(*rm, frame_max) : frame_max;
    frame_max_all = std::max(frame_max_all, frame_max);
  }
  stats.patches = static_cast<uint32_t>(n);
  stats.frame_max_similarity = frame_max_all;
  mask.assign(n, 0);
  for (size_t q = 0; q < nq; ++q) {
    if (!(new_max[q] > 0.0f)) continue;
    const double threshold = config_.gate_fraction * static_cast<double>(new_max[q]);
    for (size_t p = 0; p < n; ++p) {
      if (static_cast<double>(sim[q * n + p]) >= threshold) mask[p] = 1;
    }
  }
  for (size_t p = 0; p < n; ++p) stats.gated_patches += mask[p];
  return new_max;
}

void SemanticMemory::commit(const clip::PatchEmbeddings& patches, std::span<const PatchVoxel> pairs,
                            const VoxelMap& map, common::Time stamp,
                            const std::vector<float>& new_max, IntegrationStats& stats) {
  for (size_t q = 0; q < queries_.size(); ++q) queries_[q].running_max = new_max[q];
  if (!layout_dims_) {
    layout_dims_ = map.dims();
    layout_origin_ = map.origin_m();
    layout_resolution_m_ = map.resolution_m();
  }
  stats.patch_voxels = pairs.size();
  std::vector<uint32_t> voxels;
  for (size_t i = 0; i < pairs.size();) {
    size_t j = i;
    voxels.clear();
    while (j < pairs.size() && pairs[j].patch == pairs[i].patch) voxels.push_back(pairs[j++].voxel);
    const std::vector<std::vector<uint32_t>> comps = connected_components(voxels, map.dims());
    size_t largest = 0;  // index of the component with the most voxels (ties: the first)
    for (size_t c = 1; c < comps.size(); ++c) {
      if (comps[c].size() > comps[largest].size()) largest = c;
    }
    for (size_t c = 0; c < comps.size(); ++c) {
      const std::vector<uint32_t>& comp = comps[c];
      if (comp.size() < static_cast<size_t>(config_.min_component_voxels)) {
        ++stats.small_components;
        continue;
      }
      if (config_.largest_component_only && c != largest) {
        ++stats.minor_components;
        continue;
      }
      ++stats.components;
      add_component(patches, pairs[i].patch, comp, map, stamp, stats);
    }
    i = j;
  }
  rescore_all();
}

Result<IntegrationStats> SemanticMemory::integrate(const clip::PatchEmbeddings& patches,
                                                   const DepthFrame& frame, const VoxelMap& map,
                                                   common::Time stamp) {
  if (Status s = check_patches(patches); !s.ok()) return Error{"integrate: " + s.error().message};
  if (Status s = check_layout(map); !s.ok()) return Error{"integrate: " + s.error().message};
  IntegrationStats stats;
  std::vector<uint8_t> mask;
  const std::vector<float> new_max = gate(patches, mask, stats);  // nothing committed yet
  Result<std::vector<PatchVoxel>> pairs = project(patches, frame, map, mask, &stats.pixels_used);
  if (!pairs.ok()) return Error{"integrate: " + pairs.error().message};
  commit(patches, pairs.value(), map, stamp, new_max, stats);
  return stats;
}

Result<IntegrationStats> SemanticMemory::integrate_patch_voxels(
    const clip::PatchEmbeddings& patches, std::span<const PatchVoxel> pairs, const VoxelMap& map,
    common::Time stamp) {
  if (Status s = check_patches(patches); !s.ok()) {
    return Error{"integrate_patch_voxels: " + s.error().message};
  }
  if (Status s = check_layout(map); !s.ok()) {
    return Error{"integrate_patch_voxels: " + s.error().message};
  }
  const size_t n = static_cast<size_t>(patches.rows) * patches.cols;
  for (const PatchVoxel& p : pairs) {
    if (p.patch >= n || p.voxel >= map.voxel_count()) {
      return Error{"integrate_patch_voxels: pair (patch " + std::to_string(p.patch) + ", voxel " +
                   std::to_string(p.voxel) + ") out of range"};
    }
  }
  IntegrationStats stats;
  std::vector<uint8_t> mask;
  const std::vector<float> new_max = gate(patches, mask, stats);
  pairs_.clear();
  const uint8_t* states = map.state_data();
  for (const PatchVoxel& p : pairs) {
    if (mask[p.patch] && states[p.voxel] == static_cast<uint8_t>(VoxelState::kOccupied)) {
      pairs_.push_back(p);
    }
  }
  std::sort(pairs_.begin(), pairs_.end());
  pairs_.erase(std::unique(pairs_.begin(), pairs_.end()), pairs_.end());
  stats.pixels_used = pairs_.size();
  commit(patches, pairs_, map, stamp, new_max, stats);
  return stats;
}

void SemanticMemory::refresh_geometry(ObjectInstance& inst, const VoxelMap& map) const {
  const double res = map.resolution_m();
  const Vector3d& o = map.origin_m();
  inst.box_m = common::AxisAlignedBox{};
  inst.box_m.min = o + inst.box_voxels.min.cast<double>() * res;
  inst.box_m.max = o + (inst.box_voxels.max.cast<double>().array() + 1.0).matrix() * res;
  const double count = static_cast<double>(inst.voxels.size());
  if (count > 0.0) {
    inst.centroid_m =
        o + ((inst.voxel_index_sum.cast<double>() / count).array() + 0.5).matrix() * res;
  }
}

void SemanticMemory::add_component(const clip::PatchEmbeddings& patches, uint32_t patch,
                                   std::span<const uint32_t> component, const VoxelMap& map,
                                   common::Time stamp, IntegrationStats& stats) {
  const std::span<const float> p(patches.patches.data() + static_cast<size_t>(patch) * dim_, dim_);
  VoxelBox box;
  for (uint32_t idx : component) box.expand(coords_of(idx, map.dims()));
  // Association: best cosine among the geometric candidates (ties: lower id, the first).
  ObjectInstance* best = nullptr;
  double best_cos = -std::numeric_limits<double>::infinity();
  const int m = config_.association_margin_voxels;
  for (ObjectInstance& inst : instances_) {
    VoxelBox inflated = inst.box_voxels;
    inflated.min.array() -= m;
    inflated.max.array() += m;
    if (!boxes_intersect(inflated, box)) continue;
    if (vertical_overlap_fraction(inst.box_voxels, box) < config_.min_vertical_overlap) continue;
    const auto cos = static_cast<double>(clip::dot(p, inst.embedding));
    if (cos < config_.association_cosine) continue;
    if (cos > best_cos) {
      best_cos = cos;
      best = &inst;
    }
  }
  const size_t cap = static_cast<size_t>(config_.max_voxels_per_instance);
  ObjectInstance* target = best;
  if (best != nullptr) {
    const double alpha = fusion_alpha(config_, best->voxels.size());
    fuse_embedding(best->embedding, p, alpha);  // unit vectors with alpha < 1: never zero
    merge_.clear();
    std::set_difference(component.begin(), component.end(), best->voxels.begin(),
                        best->voxels.end(), std::back_inserter(merge_));
    const size_t room = cap > best->voxels.size() ? cap - best->voxels.size() : 0;
    if (merge_.size() > room) merge_.resize(room);
    const auto mid = static_cast<std::ptrdiff_t>(best->voxels.size());
    best->voxels.insert(best->voxels.end(), merge_.begin(), merge_.end());
    std::inplace_merge(best->voxels.begin(), best->voxels.begin() + mid, best->voxels.end());
    for (uint32_t idx : merge_) best->voxel_index_sum += coords_of(idx, map.dims()).cast<int64_t>();
    best->box_voxels.expand(box);
    best->last_seen = stamp;
    ++best->observations;
    ++stats.fused;
  } else {
    ObjectInstance inst;
    inst.id = next_id_++;
    inst.box_voxels = box;
    inst.embedding.assign(p.begin(), p.end());
    clip::l2_normalize(inst.embedding);  // p is unit to 1e-3 (validate); make it exact
    const size_t keep = std::min(cap, component.size());
    inst.voxels.assign(component.begin(), component.begin() + static_cast<std::ptrdiff_t>(keep));
    for (uint32_t idx : inst.voxels)
      inst.voxel_index_sum += coords_of(idx, map.dims()).cast<int64_t>();
    inst.first_seen = stamp;
    inst.last_seen = stamp;
    inst.observations = 1;
    instances_.push_back(std::move(inst));
    target = &instances_.back();
    ++stats.created;
  }
  refresh_geometry(*target, map);
  target->similarities.resize(queries_.size());
  for (size_t q = 0; q < queries_.size(); ++q) {
    target->similarities[q] = clip::dot(target->embedding, queries_[q].embedding);
  }
}

void SemanticMemory::score(ObjectInstance& inst) const {
  const size_t nq = queries_.size();
  inst.normalized_similarities.resize(nq);
  inst.best_query = 0;
  inst.normalized_similarity = 0.0f;
  bool any = false;
  for (size_t q = 0; q < nq; ++q) {
    const float n = normalized(inst.similarities[q], q);
    inst.normalized_similarities[q] = n;
    if (!(queries_[q].running_max && *queries_[q].running_max > 0.0f)) continue;
    const float v = relative_weights_[q] * n;
    if (!any || v > inst.normalized_similarity) {
      inst.normalized_similarity = v;
      inst.best_query = static_cast<uint32_t>(q);
      any = true;
    }
  }
  inst.similarity = nq > 0 ? inst.similarities[inst.best_query] : 0.0f;
}

void SemanticMemory::rescore_all() {
  for (ObjectInstance& inst : instances_) score(inst);
}

float SemanticMemory::normalized(float raw, size_t q) const {
  if (q >= queries_.size()) return 0.0f;
  const std::optional<float>& rm = queries_[q].running_max;
  if (!rm || !(*rm > 0.0f)) return 0.0f;
  return std::clamp(raw / *rm, -1.0f, 1.0f);
}

float SemanticMemory::combined(std::span<const float> e) const {
  float best = 0.0f;
  bool any = false;
  for (size_t q = 0; q < queries_.size(); ++q) {
    const std::optional<float>& rm = queries_[q].running_max;
    if (!(rm && *rm > 0.0f) || e.size() != queries_[q].embedding.size()) continue;
    const float v = relative_weights_[q] * normalized(clip::dot(e, queries_[q].embedding), q);
    if (!any || v > best) {
      best = v;
      any = true;
    }
  }
  return best;
}

float strongest_normalized(const ObjectInstance& inst) {
  float best = 0.0f;
  for (size_t q = 0; q < inst.normalized_similarities.size(); ++q) {
    best =
        q == 0 ? inst.normalized_similarities[0] : std::max(best, inst.normalized_similarities[q]);
  }
  return best;
}

std::vector<std::span<const float>> SemanticMemory::embeddings_near_segment(const Vector3d& a_m,
                                                                            const Vector3d& b_m,
                                                                            double radius_m) const {
  std::vector<std::span<const float>> out;
  if (!a_m.allFinite() || !b_m.allFinite() || !(radius_m >= 0.0)) return out;
  const Vector3d ab = b_m - a_m;
  const double len2 = ab.squaredNorm();
  for (const ObjectInstance& inst : instances_) {
    if (!passes_use_gate(inst)) continue;
    const double t =
        len2 > 0.0 ? std::clamp((inst.centroid_m - a_m).dot(ab) / len2, 0.0, 1.0) : 0.0;
    if ((inst.centroid_m - (a_m + t * ab)).norm() <= radius_m) out.emplace_back(inst.embedding);
  }
  return out;
}

bool SemanticMemory::passes_use_gate(const ObjectInstance& inst) const {
  if (!(config_.region_gate_fraction > 0.0)) return true;
  for (size_t q = 0; q < queries_.size() && q < inst.similarities.size(); ++q) {
    const std::optional<float>& rm = queries_[q].running_max;
    if (rm && *rm > 0.0f &&
        static_cast<double>(inst.similarities[q]) >=
            config_.region_gate_fraction * static_cast<double>(*rm)) {
      return true;
    }
  }
  return false;
}

float SemanticMemory::similarity_to_query(std::span<const float> embedding, size_t q) const {
  if (q >= queries_.size() || embedding.size() != queries_[q].embedding.size()) return 0.0f;
  return clip::dot(embedding, queries_[q].embedding);
}

std::vector<float> SemanticMemory::region_embedding(const Vector3d& center_m, double r_m) const {
  std::vector<float> out(dim_, 0.0f);
  if (dim_ == 0 || !center_m.allFinite() || !(r_m >= 0.0)) return out;
  std::vector<double> acc(dim_, 0.0);
  double sum_w = 0.0;
  for (const ObjectInstance& inst : instances_) {
    const double d = (inst.centroid_m - center_m).norm();
    if (!(d <= r_m) || !passes_use_gate(inst)) continue;
    const double w = 1.0 / (d + config_.region_epsilon_m);
    sum_w += w;
    for (size_t k = 0; k < dim_; ++k) acc[k] += w * static_cast<double>(inst.embedding[k]);
  }
  if (!(sum_w > 0.0)) return out;
  double n2 = 0.0;
  for (double& a : acc) {
    a /= sum_w;  // v = sum w e / sum w
    n2 += a * a;
  }
  const double norm = std::sqrt(n2);
  if (!(norm > 0.0) || !std::isfinite(norm)) return out;
  for (size_t k = 0; k < dim_; ++k) out[k] = static_cast<float>(acc[k] / norm);
  return out;
}

const ObjectInstance* SemanticMemory::find(uint64_t id) const {
  const auto it = std::lower_bound(instances_.begin(), instances_.end(), id,
                                   [](const ObjectInstance& a, uint64_t v) { return a.id < v; });
  return it != instances_.end() && it->id == id ? &*it : nullptr;
}

size_t SemanticMemory::footprint_bytes() const {
  size_t bytes = instances_.capacity() * sizeof(ObjectInstance);
  for (const ObjectInstance& inst : instances_) {
    bytes += inst.embedding.capacity() * sizeof(float);
    bytes +=
        (inst.similarities.capacity() + inst.normalized_similarities.capacity()) * sizeof(float);
    bytes += inst.voxels.capacity() * sizeof(uint32_t);
  }
  return bytes;
}

size_t SemanticMemory::dense_field_bytes(const VoxelMap& map, uint32_t dim) {
  return map.voxel_count() * static_cast<size_t>(dim) * sizeof(float);
}

void SemanticMemory::save(common::ByteWriter& w) const {
  w.str(model_id_);
  w.u32(dim_);
  w.u64(next_id_);
  w.u64(queries_.size());
  for (const MemoryQuery& q : queries_) {
    w.str(q.text);
    w.array(q.embedding);
    w.f64(q.weight);
    w.u8(q.running_max.has_value() ? 1 : 0);
    w.f32(q.running_max.value_or(0.0f));
  }
  w.u8(layout_dims_.has_value() ? 1 : 0);
  const Eigen::Vector3i d = layout_dims_.value_or(Eigen::Vector3i::Zero());
  for (int a = 0; a < 3; ++a) w.u32(static_cast<uint32_t>(d[a]));
  for (int a = 0; a < 3; ++a) w.f64(layout_origin_[a]);
  w.f64(layout_resolution_m_);
  w.u64(instances_.size());
  for (const ObjectInstance& i : instances_) {
    w.u64(i.id);
    for (int a = 0; a < 3; ++a) w.u32(static_cast<uint32_t>(i.box_voxels.min[a]));
    for (int a = 0; a < 3; ++a) w.u32(static_cast<uint32_t>(i.box_voxels.max[a]));
    for (int a = 0; a < 3; ++a) w.f64(i.box_m.min[a]);
    for (int a = 0; a < 3; ++a) w.f64(i.box_m.max[a]);
    for (int a = 0; a < 3; ++a) w.f64(i.centroid_m[a]);
    w.array(i.embedding);
    w.i64(i.first_seen.nanoseconds());
    w.i64(i.last_seen.nanoseconds());
    w.u32(i.observations);
    w.array(i.voxels);
    for (int a = 0; a < 3; ++a) w.i64(i.voxel_index_sum[a]);
  }
}

common::Status SemanticMemory::load(common::ByteReader& r) {
  using common::Error;
  SemanticMemory m(config_);
  m.model_id_ = r.str();
  m.dim_ = r.u32();
  m.next_id_ = r.u64();
  const uint64_t nq = r.u64();
  if (!r.ok() || nq > kMaxQueries) return Error{"semantic memory: malformed query list"};
  for (uint64_t k = 0; k < nq; ++k) {
    MemoryQuery q;
    q.text = r.str();
    q.embedding = r.array<float>();
    q.weight = r.f64();
    const bool has_max = r.u8() != 0;
    const float rm = r.f32();
    if (has_max) q.running_max = rm;
    if (!r.ok() || q.embedding.size() != m.dim_ || !(q.weight > 0.0) || !std::isfinite(rm)) {
      return Error{"semantic memory: query " + std::to_string(k) + " is malformed"};
    }
    m.queries_.push_back(std::move(q));
  }
  const bool has_layout = r.u8() != 0;
  Eigen::Vector3i d;
  for (int a = 0; a < 3; ++a) d[a] = static_cast<int>(r.u32());
  for (int a = 0; a < 3; ++a) m.layout_origin_[a] = r.f64();
  m.layout_resolution_m_ = r.f64();
  if (has_layout) m.layout_dims_ = d;
  const uint64_t ni = r.u64();
  if (!r.ok()) return Error{"semantic memory: " + r.status().error().message};
  uint64_t last_id = 0;
  for (uint64_t k = 0; k < ni && r.ok(); ++k) {
    ObjectInstance i;
    i.id = r.u64();
    for (int a = 0; a < 3; ++a) i.box_voxels.min[a] = static_cast<int>(r.u32());
    for (int a = 0; a < 3; ++a) i.box_voxels.max[a] = static_cast<int>(r.u32());
    for (int a = 0; a < 3; ++a) i.box_m.min[a] = r.f64();
    for (int a = 0; a < 3; ++a) i.box_m.max[a] = r.f64();
    for (int a = 0; a < 3; ++a) i.centroid_m[a] = r.f64();
    i.embedding = r.array<float>();
    i.first_seen = common::Time::from_nanoseconds(r.i64());
    i.last_seen = common::Time::from_nanoseconds(r.i64());
    i.observations = r.u32();
    i.voxels = r.array<uint32_t>();
    for (int a = 0; a < 3; ++a) i.voxel_index_sum[a] = r.i64();
    bool finite = i.embedding.size() == m.dim_ && i.centroid_m.allFinite();
    for (float x : i.embedding) finite = finite && std::isfinite(x);
    if (!r.ok() || !finite || i.id <= last_id || i.id >= m.next_id_ ||
        !std::is_sorted(i.voxels.begin(), i.voxels.end())) {
      return Error{"semantic memory: instance record " + std::to_string(k) + " is malformed"};
    }
    last_id = i.id;
    m.instances_.push_back(std::move(i));
  }
  if (!r.ok()) return Error{"semantic memory: " + r.status().error().message};
  m.resimilarize_all();
  *this = std::move(m);
  return common::ok_status();
}

}  // namespace sage::semantics
