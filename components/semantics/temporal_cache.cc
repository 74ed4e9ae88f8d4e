#include "components/semantics/temporal_cache.h"

#include "components/common/config.h"

#include <bit>
#include <cstring>
#include <utility>

namespace sage::semantics {

using common::Error;
using common::Result;
using common::Status;

void declare_config(TemporalCacheConfig& c, common::ConfigDeclarer& d) {
  d.name("TemporalCacheConfig");
  d.field("pixel_stride", c.pixel_stride, "px").in_range(1, 64);
  d.field("min_range_m", c.min_range_m, "m").at_least(0.0);
  d.field("max_range_m", c.max_range_m, "m").in_range(0.05, 100.0);
  d.field("max_frames", c.max_frames, "frames")
      .in_range(1, static_cast<int>(TemporalCache::kMaxFramesPerReset));
  d.field("neighbour_fusion", c.neighbour_fusion);
  d.field("object_fallback_radius_m", c.object_fallback_radius_m, "m").in_range(0.0, 100.0);
  d.field("object_fallback_confidence", c.object_fallback_confidence, "1").in_range(0.0, 1.0);
  d.check(c.min_range_m < c.max_range_m, "min_range_m must be < max_range_m");
}

void declare_config(FrontierEmbeddingStoreConfig& c, common::ConfigDeclarer& d) {
  d.name("FrontierEmbeddingStoreConfig");
  d.field("max_changed_fraction", c.max_changed_fraction, "1").in_range(0.0, 1.0);
  d.field("pool_decay", c.pool_decay, "1").in_range(0.0, 1.0);
}

// ---------------------------------------------------------------- RefTable

namespace {
constexpr size_t kMinTableCapacity = 1024;
}  // namespace

void TemporalCache::RefTable::rehash(size_t capacity) {
  std::vector<Slot> old = std::move(slots_);
  slots_.assign(capacity, Slot{kEmpty, 0});
  mask_ = capacity - 1;
  for (const Slot& s : old) {
    if (s.key == kEmpty) continue;
    size_t i = home(s.key);
    while (slots_[i].key != kEmpty) i = (i + 1) & mask_;
    slots_[i] = s;
  }
}

void TemporalCache::RefTable::assign(uint32_t key, uint32_t value) {
  if ((size_ + 1) * 2 > slots_.size()) rehash(std::max(kMinTableCapacity, slots_.size() * 2));
  size_t i = home(key);
  for (;;) {
    Slot& s = slots_[i];
    if (s.key == key) {
      s.value = value;
      return;
    }
    if (s.key == kEmpty) {
      s = Slot{key, value};
      ++size_;
      return;
    }
    i = (i + 1) & mask_;
  }
}

const uint32_t* TemporalCache::RefTable::find(uint32_t key) const {
  if (size_ == 0) return nullptr;
  size_t i = home(key);
  for (;;) {
    const Slot& s = slots_[i];
    if (s.key == key) return &s.value;
    if (s.key == kEmpty) return nullptr;
    i = (i + 1) & mask_;
  }
}

void TemporalCache::RefTable::clear() {
  // Keep room for as many entries as the last cycle had (no regrowth next cycle), but give
  // back a table that once grew far larger.
  const size_t want = std::max(kMinTableCapacity, std::bit_ceil(std::max<size_t>(1, size_ * 2)));
  if (slots_.empty() || slots_.size() > 2 * want) {
    slots_.clear();
    slots_.shrink_to_fit();
    size_ = 0;
    rehash(want);
    return;
  }
  if (size_ > 0) std::fill(slots_.begin(), slots_.end(), Slot{kEmpty, 0});
  size_ = 0;
}

// ---------------------------------------------------------------- TemporalCache

Result<TemporalCache> TemporalCache::create(const TemporalCacheConfig& config) {
  if (Status s = common::validate(config); !s.ok()) {
    return Error{"TemporalCacheConfig: " + s.error().message};
  }
  return TemporalCache(config);
}

void TemporalCache::reset() {
  table_.clear();
  ring_.clear();
  next_seq_ = 0;
  dim_ = 0;
  model_id_.clear();
  layout_.reset();
}

size_t TemporalCache::frame_count() const {
  size_t n = 0;
  for (const auto& f : ring_) n += f ? 1 : 0;
  return n;
}

const clip::PatchEmbeddings* TemporalCache::frame_of(uint32_t value) const {
  const uint32_t seq = value >> kPatchBits;
  const auto max_frames = static_cast<uint32_t>(config_.max_frames);
  if (seq >= next_seq_ || next_seq_ - seq > max_frames) return nullptr;  // dropped
  return ring_[seq % max_frames].get();
}

const float* TemporalCache::lookup(size_t linear_index) const {
  const uint32_t* v = table_.find(static_cast<uint32_t>(linear_index));
  if (v == nullptr) return nullptr;
  const clip::PatchEmbeddings* f = frame_of(*v);
  if (f == nullptr) return nullptr;
  const uint32_t patch = *v & (kMaxPatches - 1);
  return f->patches.data() + static_cast<size_t>(patch) * f->dim;
}

std::span<const float> TemporalCache::embedding_at(const Eigen::Vector3i& voxel) const {
  if (!layout_ || !layout_->contains(voxel)) return {};
  const float* p = lookup(layout_->linear_index(voxel));
  if (p == nullptr) return {};
  return {p, dim_};
}

std::optional<TemporalCache::Ref> TemporalCache::ref_at(const Eigen::Vector3i& voxel) const {
  if (!layout_ || !layout_->contains(voxel)) return std::nullopt;
  const uint32_t* v = table_.find(static_cast<uint32_t>(layout_->linear_index(voxel)));
  if (v == nullptr || frame_of(*v) == nullptr) return std::nullopt;
  return Ref{*v >> kPatchBits, *v & (kMaxPatches - 1)};
}

size_t TemporalCache::footprint_bytes() const {
  size_t bytes = sizeof(*this) + table_.bytes() +
                 ring_.capacity() * sizeof(std::shared_ptr<const clip::PatchEmbeddings>);
  for (const auto& f : ring_) {
    if (!f) continue;
    bytes += sizeof(clip::PatchEmbeddings) + f->patches.capacity() * sizeof(float) +
             f->global.capacity() * sizeof(float) + f->model_id.capacity() +
             f->feature_type.capacity();
  }
  return bytes;
}

Result<AddFrameStats> TemporalCache::add_frame(std::shared_ptr<const clip::PatchEmbeddings> patches,
                                               const DepthFrame& frame,
                                               const mapping::VoxelMap& map) {
  // ---- validate everything before writing anything
  if (!patches) return Error{"temporal cache: null patch embeddings"};
  const clip::PatchEmbeddings& P = *patches;
  if (Status s = frame.validate(); !s.ok()) return Error{"temporal cache: " + s.error().message};
  if (Status s = frame.check_patches(P); !s.ok()) {
    return Error{"temporal cache: " + s.error().message};
  }
  if (static_cast<uint64_t>(P.rows) * P.cols > kMaxPatches) {
    return Error{"temporal cache: grid " + std::to_string(P.rows) + "x" + std::to_string(P.cols) +
                 " has more than " + std::to_string(kMaxPatches) + " patches"};
  }
  if (Status s = P.validate(); !s.ok()) {
    return Error{"temporal cache: patches: " + s.error().message};
  }
  const VoxelGrid grid = VoxelGrid::of(map);
  if (next_seq_ > 0) {
    if (P.model_id != model_id_ || P.dim != dim_) {
      return Error{"temporal cache: patches of model '" + P.model_id + "' (dim " +
                   std::to_string(P.dim) + ") after frames of '" + model_id_ + "' (dim " +
                   std::to_string(dim_) + ") since reset()"};
    }
    if (layout_ && !(*layout_ == grid)) {
      return Error{"temporal cache: the map layout differs from the one since reset()"};
    }
  }
  if (next_seq_ >= kMaxFramesPerReset) {
    return Error{"temporal cache: " + std::to_string(kMaxFramesPerReset) +
                 " frames since reset(); call reset() after each SOP"};
  }

  // ---- the frame slot
  AddFrameStats st;
  const auto max_frames = static_cast<uint32_t>(config_.max_frames);
  if (ring_.size() != max_frames) ring_.resize(max_frames);
  const uint32_t seq = next_seq_++;
  std::shared_ptr<const clip::PatchEmbeddings>& slot = ring_[seq % max_frames];
  st.dropped_frame = static_cast<bool>(slot);
  slot = patches;
  model_id_ = P.model_id;
  dim_ = P.dim;
  layout_ = grid;
  const uint32_t seq_bits = seq << kPatchBits;

  // ---- rays
  const Eigen::Vector3d cam = frame.T_world_depth.translation();
  const Eigen::Matrix3d R = frame.T_world_depth.linear();
  const double max_range = config_.max_range_m;
  const double min_range = config_.min_range_m;
  const auto stride = static_cast<uint32_t>(config_.pixel_stride);
  const bool is16 = frame.depth.encoding == common::Encoding::kDepth16UC1;
  for (uint32_t v = 0; v < frame.depth.height; v += stride) {
    const uint8_t* row = frame.depth.row_bytes(v).data();
    for (uint32_t u = 0; u < frame.depth.width; u += stride) {
      ++st.pixels;
      double z;
      if (is16) {
        uint16_t mm;
        std::memcpy(&mm, row + 2 * static_cast<size_t>(u), sizeof(mm));
        z = 1e-3 * mm;
      } else {
        float m;
        std::memcpy(&m, row + 4 * static_cast<size_t>(u), sizeof(m));
        z = static_cast<double>(m);
      }
      if (!std::isfinite(z) || z <= 0.0) {
        ++st.no_depth;
        continue;
      }
      Eigen::Vector3d p = frame.point_depth(u, v, z);
      const double range = p.norm();
      if (range < min_range) {
        ++st.no_depth;
        continue;
      }
      const std::optional<uint32_t> patch = frame.pixel_to_patch(u, v, z, P);
      if (!patch) {
        ++st.no_patch;
        continue;
      }
      if (range > max_range) {
        p *= max_range / range;
        ++st.clipped_rays;
      }
      ++st.rays;
      const uint32_t value = seq_bits | *patch;
      st.voxel_writes += static_cast<int64_t>(
          for_each_segment_voxel(grid, cam, cam + R * p, [&](const Eigen::Vector3i&, size_t index) {
            table_.assign(static_cast<uint32_t>(index), value);
          }));
    }
  }
  st.entries = static_cast<int64_t>(table_.size());
  return st;
}

// ---------------------------------------------------------------- frontier embedding

namespace {

// In place; false when the norm is zero or not finite (v untouched).
bool normalize(std::vector<double>& v) {
  double n2 = 0.0;
  for (double x : v) n2 += x * x;
  if (!(n2 > 0.0) || !std::isfinite(n2)) return false;
  const double inv = 1.0 / std::sqrt(n2);
  for (double& x : v) x *= inv;
  return true;
}

bool finite_span(std::span<const float> v) {
  for (float x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

}  // namespace

FrontierEmbedding TemporalCache::frontier_embedding(
    const planning::Frontier& f, const std::optional<PreviousEmbedding>& previous,
    const ObjectFallback* fallback) const {
  FrontierEmbedding out;
  out.voxels = static_cast<int64_t>(f.voxels.size());

  // ---- previous pool (validated)
  const PreviousEmbedding* prev = nullptr;
  if (previous && !previous->e.empty() && (dim_ == 0 || previous->e.size() == dim_) &&
      std::isfinite(previous->supported) && std::isfinite(previous->total) &&
      previous->supported > 0.0 && previous->total >= previous->supported &&
      finite_span(previous->e)) {
    prev = &*previous;
  }
  const size_t dim = dim_ != 0 ? dim_ : (prev != nullptr ? prev->e.size() : 0);

  // ---- this cycle's lookups
  std::vector<double> sum(dim, 0.0);
  int64_t supported = 0;
  if (dim_ != 0 && layout_ && table_.size() > 0) {
    const VoxelGrid& g = *layout_;
    std::vector<double> nb(dim_);
    for (const Eigen::Vector3i& v : f.voxels) {
      if (!g.contains(v)) continue;
      if (const float* e = lookup(g.linear_index(v))) {
        for (size_t i = 0; i < dim_; ++i) sum[i] += static_cast<double>(e[i]);
        ++supported;
        ++out.direct_voxels;
        continue;
      }
      if (!config_.neighbour_fusion) continue;
      std::fill(nb.begin(), nb.end(), 0.0);
      int found = 0;
      for (int dz = -1; dz <= 1; ++dz) {
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            if (dx == 0 && dy == 0 && dz == 0) continue;
            const Eigen::Vector3i w = v + Eigen::Vector3i(dx, dy, dz);
            if (!g.contains(w)) continue;
            const float* e = lookup(g.linear_index(w));
            if (e == nullptr) continue;
            for (size_t i = 0; i < dim_; ++i) nb[i] += static_cast<double>(e[i]);
            ++found;
          }
        }
      }
      if (found == 0 || !normalize(nb)) continue;  // opposite neighbours cancel: no support
      for (size_t i = 0; i < dim_; ++i) sum[i] += nb[i];
      ++supported;
      ++out.fused_voxels;
    }
  }
  std::vector<double> cur = sum;
  if (supported > 0 && !normalize(cur)) supported = 0;  // cancelled exactly: no direction
  out.from_cache = supported > 0;

  // ---- merge
  double pool_s = 0.0, pool_t = 0.0;
  std::vector<double> pooled(dim, 0.0);
  if (prev != nullptr) {
    out.from_previous = true;
    for (size_t i = 0; i < dim; ++i) pooled[i] = prev->supported * static_cast<double>(prev->e[i]);
    pool_s = prev->supported;
    pool_t = prev->total;
  }
  if (supported > 0) {
    const auto n = static_cast<double>(supported);
    for (size_t i = 0; i < dim; ++i) pooled[i] += n * cur[i];
    pool_s += n;
    pool_t += static_cast<double>(out.voxels);
  }
  if (pool_s > 0.0 && normalize(pooled)) {
    out.e.assign(pooled.begin(), pooled.end());
    out.pool_supported = pool_s;
    out.pool_total = pool_t;
    out.c = std::clamp(pool_s / pool_t, 0.0, 1.0);
    return out;
  }
  out.from_previous = false;

  // ---- object fallback
  if (fallback != nullptr && fallback->source != nullptr && fallback->from_m.allFinite() &&
      fallback->to_m.allFinite()) {
    const std::vector<std::span<const float>> objs = fallback->source->embeddings_near_segment(
        fallback->from_m, fallback->to_m, config_.object_fallback_radius_m);
    size_t odim = dim;
    std::vector<double> acc;
    for (std::span<const float> o : objs) {
      if (o.empty() || !finite_span(o)) continue;
      if (odim == 0) odim = o.size();
      if (o.size() != odim) continue;  // another model's embedding
      if (acc.empty()) acc.assign(odim, 0.0);
      for (size_t i = 0; i < odim; ++i) acc[i] += static_cast<double>(o[i]);
      ++out.object_count;
    }
    if (out.object_count > 0 && normalize(acc)) {
      out.e.assign(acc.begin(), acc.end());
      out.c = config_.object_fallback_confidence;
      out.from_objects = true;
      return out;
    }
    out.object_count = 0;
  }

  // ---- nothing
  out.e.assign(dim, 0.0f);
  out.c = 0.0;
  return out;
}

// ---------------------------------------------------------------- FrontierEmbeddingStore

namespace {

// Linear-index order of voxels inside one grid = lexicographic (z, y, x).
bool zyx_less(const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
  if (a.z() != b.z()) return a.z() < b.z();
  if (a.y() != b.y()) return a.y() < b.y();
  return a.x() < b.x();
}

// |a ∩ b| for two zyx-sorted voxel lists.
int64_t overlap(const std::vector<Eigen::Vector3i>& a, const std::vector<Eigen::Vector3i>& b) {
  int64_t n = 0;
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (zyx_less(a[i], b[j])) {
      ++i;
    } else if (zyx_less(b[j], a[i])) {
      ++j;
    } else {
      ++n;
      ++i;
      ++j;
    }
  }
  return n;
}

}  // namespace

Result<FrontierEmbeddingStore> FrontierEmbeddingStore::create(
    const FrontierEmbeddingStoreConfig& config) {
  if (Status s = common::validate(config); !s.ok()) {
    return Error{"FrontierEmbeddingStoreConfig: " + s.error().message};
  }
  return FrontierEmbeddingStore(config);
}

const FrontierEmbeddingStore::Record* FrontierEmbeddingStore::find(planning::FrontierId id) const {
  auto it = std::lower_bound(records_.begin(), records_.end(), id,
                             [](const Record& r, planning::FrontierId x) { return r.id < x; });
  return it != records_.end() && it->id == id ? &*it : nullptr;
}

const FrontierEmbedding* FrontierEmbeddingStore::get(planning::FrontierId id) const {
  const Record* r = find(id);
  return r != nullptr ? &r->result : nullptr;
}

std::vector<planning::FrontierId> FrontierEmbeddingStore::ids() const {
  std::vector<planning::FrontierId> out;
  out.reserve(records_.size());
  for (const Record& r : records_) out.push_back(r.id);
  return out;
}

void FrontierEmbeddingStore::clear() {
  records_.clear();
  model_id_.clear();
  dim_ = 0;
}

size_t FrontierEmbeddingStore::footprint_bytes() const {
  size_t bytes = sizeof(*this) + records_.capacity() * sizeof(Record);
  for (const Record& r : records_) {
    bytes += r.result.e.capacity() * sizeof(float) + r.voxels.capacity() * sizeof(Eigen::Vector3i);
  }
  return bytes;
}

Result<StoreUpdateReport> FrontierEmbeddingStore::update(const planning::FrontierMap& fm,
                                                         const TemporalCache& cache,
                                                         const Eigen::Vector3d& robot_m,
                                                         const ObjectEmbeddingSource* objects) {
  if (!robot_m.allFinite()) return Error{"frontier embeddings: robot position is not finite"};
  std::vector<FrontierInput> inputs;
  inputs.reserve(fm.frontiers().size());
  for (const planning::Frontier* f : fm.frontiers()) {
    const planning::Viewpoint* vp = fm.best_viewpoint(*f, robot_m);
    inputs.push_back({f, robot_m, vp != nullptr ? vp->position_m : f->mean_m});
  }
  return update(inputs, cache, objects);
}

Result<StoreUpdateReport> FrontierEmbeddingStore::update(std::span<const FrontierInput> inputs,
                                                         const TemporalCache& cache,
                                                         const ObjectEmbeddingSource* objects) {
  // ---- validate
  std::vector<const FrontierInput*> order;
  order.reserve(inputs.size());
  for (const FrontierInput& in : inputs) {
    if (in.frontier == nullptr) return Error{"frontier embeddings: null frontier"};
    if (!in.fallback_from_m.allFinite() || !in.fallback_to_m.allFinite()) {
      return Error{"frontier embeddings: frontier " + std::to_string(in.frontier->id) +
                   ": non-finite fallback segment"};
    }
    order.push_back(&in);
  }
  std::sort(order.begin(), order.end(), [](const FrontierInput* a, const FrontierInput* b) {
    return a->frontier->id < b->frontier->id;
  });
  for (size_t i = 1; i < order.size(); ++i) {
    if (order[i]->frontier->id == order[i - 1]->frontier->id) {
      return Error{"frontier embeddings: duplicate frontier id " +
                   std::to_string(order[i]->frontier->id)};
    }
  }

  // ---- update
  StoreUpdateReport report;
  ++update_count_;
  bool drop_all = false;
  if (!cache.model_id().empty() && cache.model_id() != model_id_) {
    drop_all = !model_id_.empty();
    model_id_ = cache.model_id();
  }
  if (cache.dim() != 0) dim_ = cache.dim();

  std::vector<Record> next;
  next.reserve(order.size());
  size_t kept_old = 0;
  for (const FrontierInput* in : order) {
    const planning::Frontier& f = *in->frontier;
    ++report.frontiers;
    Record rec;
    rec.id = f.id;
    rec.voxels = f.voxels;
    if (!std::is_sorted(rec.voxels.begin(), rec.voxels.end(), zyx_less)) {
      std::sort(rec.voxels.begin(), rec.voxels.end(), zyx_less);
    }
    std::optional<PreviousEmbedding> prev;
    if (const Record* old = find(f.id)) {
      ++kept_old;
      rec.last_support_update = old->last_support_update;
      const FrontierEmbedding& r = old->result;
      if (r.pool_supported > 0.0 && !r.from_objects) {
        const double changed = old->voxels.empty()
                                   ? 1.0
                                   : 1.0 - static_cast<double>(overlap(old->voxels, rec.voxels)) /
                                               static_cast<double>(old->voxels.size());
        if (drop_all || changed > config_.max_changed_fraction) {
          ++report.pools_dropped;
        } else {
          const double w = config_.pool_decay * (1.0 - changed);
          if (w > 0.0) prev = PreviousEmbedding{r.e, r.pool_supported * w, r.pool_total * w};
        }
      }
    }
    const ObjectFallback fb{objects, in->fallback_from_m, in->fallback_to_m};
    rec.result = cache.frontier_embedding(f, prev, objects != nullptr ? &fb : nullptr);
    FrontierEmbedding& e = rec.result;
    if (e.from_cache) {
      rec.last_support_update = update_count_;
      ++report.from_cache;
      if (e.from_previous) ++report.merged;
    } else if (e.from_previous) {
      ++report.carried;
    } else if (e.from_objects) {
      ++report.from_objects;
    } else {
      ++report.zero;
    }
    if (dim_ == 0 && !e.e.empty() && e.has_embedding()) dim_ = static_cast<uint32_t>(e.e.size());
    if (e.e.empty() && dim_ != 0) e.e.assign(dim_, 0.0f);
    next.push_back(std::move(rec));
  }
  report.forgotten = static_cast<int64_t>(records_.size() - kept_old);
  records_ = std::move(next);
  return report;
}

}  // namespace sage::semantics
