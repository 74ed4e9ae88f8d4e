#include "components/planning/space_decomposition.h"

#include "components/common/config.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace sage::planning {

using common::Error;
using common::Result;
using common::Status;
using Eigen::Vector3d;
using Eigen::Vector3i;
using mapping::VoxelBox;
using mapping::VoxelMap;
using mapping::VoxelState;

namespace {

constexpr uint8_t kNoZone = 0xFF;
constexpr uint8_t kKindNone = 0;
constexpr uint8_t kKindFree = 1;
constexpr uint8_t kKindUnknown = 2;

bool boxes_intersect(const VoxelBox& a, const VoxelBox& b) {
  if (a.empty() || b.empty()) return false;
  return (a.min.array() <= b.max.array()).all() && (b.min.array() <= a.max.array()).all();
}

int ceil_div(int a, int b) { return a >= 0 ? (a + b - 1) / b : -((-a) / b); }

int cell_voxels_for(const SpaceDecompositionConfig& c, double res) {
  return std::max(1, static_cast<int>(std::lround(c.cell_size_m / res)));
}

// z layers: 1 (2-D); 3-D: 2 (< 5 m), 3 (< 10 m), 4 (< 20 m), else floor(height / 5); never
// more than the voxel layers.
int layer_count(const SpaceDecompositionConfig& c, const VoxelMap& layout) {
  if (c.two_d) return 1;
  const double h = layout.dims().z() * layout.resolution_m();
  const int layers = h < 5.0    ? 2
                     : h < 10.0 ? 3
                     : h < 20.0 ? 4
                                : static_cast<int>(std::floor(h / 5.0));
  return std::clamp(layers, 1, layout.dims().z());
}

}  // namespace

std::string_view to_string(ZoneKind k) {
  switch (k) {
    case ZoneKind::kFree:
      return "FREE";
    case ZoneKind::kUnknown:
      return "UNKNOWN";
  }
  return "?";
}

void declare_config(SpaceDecompositionConfig& c, common::ConfigDeclarer& d) {
  d.name("SpaceDecompositionConfig");
  d.field("cell_size_m", c.cell_size_m, "m").in_range(0.5, 100.0);
  d.field("two_d", c.two_d);
  d.field("slice_height_m", c.slice_height_m, "m");
  d.field("sample_stride_voxels", c.sample_stride_voxels, "voxels").in_range(1, 16);
  d.field("free_clearance_m", c.free_clearance_m, "m").at_least(0.0);
  d.field("min_zone_samples", c.min_zone_samples, "samples").at_least(1);
  d.field("min_unknown_zone_fraction", c.min_unknown_zone_fraction, "1").in_range(0.0, 1.0);
  d.field("max_zones_per_cell", c.max_zones_per_cell, "zones")
      .in_range(1, static_cast<int>(kZoneIdsPerCell));
  d.field("unreachable_cost_s", c.unreachable_cost_s, "s").greater_than(0.0);
  d.nested("astar", c.astar);
  d.nested("cost", c.cost);
}

SpaceDecomposition::SpaceDecomposition(const SpaceDecompositionConfig& config,
                                       const VoxelMap& layout, VoxelAstar astar, PathCostModel cost)
    : config_(config),
      dims_(layout.dims()),
      origin_(layout.origin_m()),
      res_(layout.resolution_m()),
      astar_(std::move(astar)),
      cost_(cost) {
  const int s = config_.sample_stride_voxels;
  cell_voxels_ = cell_voxels_for(config_, res_);
  grid_.x() = ceil_div(dims_.x(), cell_voxels_);
  grid_.y() = ceil_div(dims_.y(), cell_voxels_);
  const int layers = layer_count(config_, layout);
  grid_.z() = layers;
  slice_k_ =
      std::clamp(layout.voxel_of(Vector3d(origin_.x(), origin_.y(), config_.slice_height_m)).z(), 0,
                 dims_.z() - 1);
  for (int a = 0; a < 3; ++a) lattice_[a] = (dims_[a] - 1) / s + 1;
  if (config_.two_d) lattice_.z() = 1;
  labels_.assign(static_cast<size_t>(lattice_.x()) * static_cast<size_t>(lattice_.y()) *
                     static_cast<size_t>(lattice_.z()),
                 kNoZone);

  const int ncells = grid_.x() * grid_.y() * grid_.z();
  cells_.resize(static_cast<size_t>(ncells));
  for (int iz = 0; iz < grid_.z(); ++iz) {
    for (int iy = 0; iy < grid_.y(); ++iy) {
      for (int ix = 0; ix < grid_.x(); ++ix) {
        const CellId id = static_cast<CellId>(ix + grid_.x() * (iy + grid_.y() * iz));
        Cell& c = cells_[id];
        c.id = id;
        c.index = Vector3i(ix, iy, iz);
        c.layer = iz;
        c.box.min = Vector3i(ix * cell_voxels_, iy * cell_voxels_, iz * dims_.z() / layers);
        c.box.max = Vector3i(std::min((ix + 1) * cell_voxels_, dims_.x()) - 1,
                             std::min((iy + 1) * cell_voxels_, dims_.y()) - 1,
                             (iz + 1) * dims_.z() / layers - 1);
        const auto add = [&](int jx, int jy, int jz) {
          if (jx < 0 || jy < 0 || jz < 0 || jx >= grid_.x() || jy >= grid_.y() || jz >= grid_.z()) {
            return;
          }
          c.neighbours.push_back(static_cast<CellId>(jx + grid_.x() * (jy + grid_.y() * jz)));
        };
        add(ix, iy, iz - 1);
        add(ix, iy - 1, iz);
        add(ix - 1, iy, iz);
        add(ix + 1, iy, iz);
        add(ix, iy + 1, iz);
        add(ix, iy, iz + 1);
        std::sort(c.neighbours.begin(), c.neighbours.end());
        Vector3i lo, hi;
        lattice_range(c, lo, hi);
        const Vector3i m = (hi - lo + Vector3i::Ones()).cwiseMax(0);
        c.sample_count = static_cast<uint32_t>(m.x() * m.y() * m.z());
      }
    }
  }
}

Result<SpaceDecomposition> SpaceDecomposition::create(const SpaceDecompositionConfig& config,
                                                      const VoxelMap& layout) {
  if (Status s = common::validate(config); !s.ok()) {
    return Error{"SpaceDecompositionConfig: " + s.error().message};
  }
  if (config.two_d && (config.slice_height_m < layout.config().box_min_m.z() ||
                       config.slice_height_m >=
                           layout.origin_m().z() + layout.dims().z() * layout.resolution_m())) {
    return Error{"SpaceDecompositionConfig: slice_height_m " +
                 std::to_string(config.slice_height_m) + " is outside the task box"};
  }
  Result<VoxelAstar> astar = VoxelAstar::create(config.astar);
  if (!astar.ok()) return Error{"SpaceDecompositionConfig.astar: " + astar.error().message};
  Result<PathCostModel> cost = PathCostModel::create(config.cost);
  if (!cost.ok()) return cost.error();
  const int cv = cell_voxels_for(config, layout.resolution_m());
  const int64_t cells = static_cast<int64_t>(ceil_div(layout.dims().x(), cv)) *
                        ceil_div(layout.dims().y(), cv) * layer_count(config, layout);
  if (cells * kZoneIdsPerCell >= static_cast<int64_t>(UINT32_MAX)) {
    return Error{"SpaceDecomposition: too many cells for 32-bit zone ids"};
  }
  return SpaceDecomposition(config, layout, std::move(astar).value(), cost.value());
}

void SpaceDecomposition::lattice_range(const Cell& c, Vector3i& lo, Vector3i& hi) const {
  const int s = config_.sample_stride_voxels;
  for (int a = 0; a < 3; ++a) {
    lo[a] = ceil_div(c.box.min[a], s);
    hi[a] = c.box.max[a] / s;
  }
  if (config_.two_d) {
    lo.z() = 0;
    hi.z() = 0;
  }
}

size_t SpaceDecomposition::label_index(const Vector3i& l) const {
  return static_cast<size_t>(l.x()) +
         static_cast<size_t>(lattice_.x()) *
             (static_cast<size_t>(l.y()) +
              static_cast<size_t>(lattice_.y()) * static_cast<size_t>(l.z()));
}

Status SpaceDecomposition::check_map(const VoxelMap& map) const {
  if (map.dims() != dims_ || map.origin_m() != origin_ || map.resolution_m() != res_) {
    return Error{"SpaceDecomposition: the map's grid differs from the layout it was created for"};
  }
  if (!map.esdf_pending_box().empty()) {
    return Error{"SpaceDecomposition: the map's ESDF is not up to date; call update_esdf() first"};
  }
  return common::ok_status();
}

bool SpaceDecomposition::is_free_sample(const VoxelMap& map, const Vector3i& v) const {
  if (!map.is_in_box(v)) return false;
  const size_t i = map.linear_index(v);
  return map.state_data()[i] == static_cast<uint8_t>(VoxelState::kFree) &&
         static_cast<double>(map.esdf_data()[i]) > config_.free_clearance_m;
}

bool SpaceDecomposition::is_unknown_sample(const VoxelMap& map, const Vector3i& v) const {
  return map.is_in_box(v) &&
         map.state_data()[map.linear_index(v)] == static_cast<uint8_t>(VoxelState::kUnknown);
}

Result<std::vector<CellId>> SpaceDecomposition::rebuild(const VoxelMap& map) {
  VoxelBox all;
  all.min = Vector3i::Zero();
  all.max = dims_ - Vector3i::Ones();
  return update(map, all);
}

Result<std::vector<CellId>> SpaceDecomposition::update(const VoxelMap& map,
                                                       const VoxelBox& update_box) {
  if (Status s = check_map(map); !s.ok()) return s.error();
  std::vector<CellId> out;
  if (update_box.empty()) return out;
  const int margin = static_cast<int>(std::ceil(config_.free_clearance_m / res_)) + 1;
  VoxelBox grown;
  grown.min = update_box.min.array() - margin;
  grown.max = update_box.max.array() + margin;
  for (Cell& c : cells_) {
    if (!boxes_intersect(c.box, grown)) continue;
    label_cell(map, c);
    out.push_back(c.id);
  }
  return out;
}

void SpaceDecomposition::label_cell(const VoxelMap& map, Cell& cell) {
  const int s = config_.sample_stride_voxels;
  const bool planar = config_.two_d;
  Vector3i lo, hi;
  lattice_range(cell, lo, hi);
  cell.zones.clear();
  cell.free_zone_count = 0;
  const Vector3i m = (hi - lo + Vector3i::Ones()).cwiseMax(0);
  const int count = m.x() * m.y() * m.z();
  if (count == 0) return;
  comp_.assign(static_cast<size_t>(count), -1);
  kind_.assign(static_cast<size_t>(count), kKindNone);

  const uint8_t* states = map.state_data();
  const float* esdf = map.esdf_data();
  const Vector3i dims = dims_;
  const auto vidx = [&](const Vector3i& v) {
    return static_cast<size_t>(v.x()) +
           static_cast<size_t>(dims.x()) *
               (static_cast<size_t>(v.y()) +
                static_cast<size_t>(dims.y()) * static_cast<size_t>(v.z()));
  };
  const auto kind_of_voxel = [&](const Vector3i& v) -> uint8_t {
    const size_t i = vidx(v);
    const uint8_t st = states[i];
    if (st == static_cast<uint8_t>(VoxelState::kFree)) {
      return static_cast<double>(esdf[i]) > config_.free_clearance_m ? kKindFree : kKindNone;
    }
    return st == static_cast<uint8_t>(VoxelState::kUnknown) ? kKindUnknown : kKindNone;
  };
  const auto voxel_of_local = [&](int li) -> Vector3i {
    const int x = li % m.x();
    const int y = (li / m.x()) % m.y();
    const int z = li / (m.x() * m.y());
    const Vector3i l = Vector3i(x, y, z) + lo;
    return Vector3i(l.x() * s, l.y() * s, planar ? slice_k_ : l.z() * s);
  };
  for (int i = 0; i < count; ++i) kind_[static_cast<size_t>(i)] = kind_of_voxel(voxel_of_local(i));

  // Neighbour lattice offsets.
  std::vector<Vector3i> offsets;
  for (int dz = planar ? 0 : -1; dz <= (planar ? 0 : 1); ++dz) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (dx != 0 || dy != 0 || dz != 0) offsets.emplace_back(dx, dy, dz);
      }
    }
  }

  struct Component {
    uint8_t kind;
    std::vector<uint32_t> samples;  // linear voxel indices
  };
  std::vector<Component> comps;
  for (int seed = 0; seed < count; ++seed) {
    const uint8_t k = kind_[static_cast<size_t>(seed)];
    if (k == kKindNone || comp_[static_cast<size_t>(seed)] >= 0) continue;
    const int cid = static_cast<int>(comps.size());
    comps.push_back({k, {}});
    queue_.clear();
    queue_.push_back(seed);
    comp_[static_cast<size_t>(seed)] = cid;
    for (size_t qi = 0; qi < queue_.size(); ++qi) {
      const int cur = queue_[qi];
      const Vector3i a = voxel_of_local(cur);
      comps.back().samples.push_back(static_cast<uint32_t>(vidx(a)));
      const Vector3i la(cur % m.x(), (cur / m.x()) % m.y(), cur / (m.x() * m.y()));
      for (const Vector3i& d : offsets) {
        const Vector3i lb = la + d;
        if ((lb.array() < 0).any() || (lb.array() >= m.array()).any()) continue;
        const int nb = lb.x() + m.x() * (lb.y() + m.y() * lb.z());
        const size_t nu = static_cast<size_t>(nb);
        if (comp_[nu] >= 0 || kind_[nu] != k) continue;
        bool linked = true;
        for (int t = 1; t < s && linked; ++t) linked = kind_of_voxel(a + d * t) == k;
        if (!linked) continue;
        comp_[nu] = cid;
        queue_.push_back(nb);
      }
    }
  }

  // Filter, keep the largest, order free first.
  const double min_unknown = config_.min_unknown_zone_fraction * static_cast<double>(count);
  std::vector<int> keep;
  for (int i = 0; i < static_cast<int>(comps.size()); ++i) {
    Component& c = comps[static_cast<size_t>(i)];
    std::sort(c.samples.begin(), c.samples.end());
    const size_t n = c.samples.size();
    if (n < static_cast<size_t>(config_.min_zone_samples)) continue;
    if (c.kind == kKindUnknown && static_cast<double>(n) < min_unknown) continue;
    keep.push_back(i);
  }
  const auto bigger = [&](int a, int b) {
    const Component& ca = comps[static_cast<size_t>(a)];
    const Component& cb = comps[static_cast<size_t>(b)];
    if (ca.samples.size() != cb.samples.size()) return ca.samples.size() > cb.samples.size();
    return ca.samples.front() < cb.samples.front();
  };
  std::sort(keep.begin(), keep.end(), bigger);
  if (keep.size() > static_cast<size_t>(config_.max_zones_per_cell)) {
    keep.resize(static_cast<size_t>(config_.max_zones_per_cell));
  }
  std::stable_partition(keep.begin(), keep.end(),
                        [&](int i) { return comps[static_cast<size_t>(i)].kind == kKindFree; });

  // Clear this cell's labels, then write the kept zones.
  for (int i = 0; i < count; ++i) {
    const Vector3i l(i % m.x() + lo.x(), (i / m.x()) % m.y() + lo.y(),
                     i / (m.x() * m.y()) + lo.z());
    labels_[label_index(l)] = kNoZone;
  }
  for (size_t zi = 0; zi < keep.size(); ++zi) {
    Component& c = comps[static_cast<size_t>(keep[zi])];
    Zone z;
    z.cell = cell.id;
    z.index = static_cast<uint8_t>(zi);
    z.id = cell.id * kZoneIdsPerCell + static_cast<ZoneId>(zi);
    z.kind = c.kind == kKindFree ? ZoneKind::kFree : ZoneKind::kUnknown;
    if (z.kind == ZoneKind::kFree) ++cell.free_zone_count;
    Vector3d sum = Vector3d::Zero();
    for (uint32_t vi : c.samples) sum += map.center_of(map.voxel_of_index(vi));
    const Vector3d centroid = sum / static_cast<double>(c.samples.size());
    double best = std::numeric_limits<double>::infinity();
    for (uint32_t vi : c.samples) {
      const Vector3i v = map.voxel_of_index(vi);
      const double d2 = (map.center_of(v) - centroid).squaredNorm();
      if (d2 < best) {
        best = d2;
        z.centre_voxel = v;
      }
      const Vector3i l(v.x() / s, v.y() / s, planar ? 0 : v.z() / s);
      labels_[label_index(l)] = z.index;
    }
    z.centre_m = map.center_of(z.centre_voxel);
    z.active_centre_m = z.centre_m;
    z.samples = std::move(c.samples);
    cell.zones.push_back(std::move(z));
  }
}

const Zone* SpaceDecomposition::zone(ZoneId id) const {
  const CellId c = cell_of_zone(id);
  if (c >= cells_.size()) return nullptr;
  const uint32_t idx = id % kZoneIdsPerCell;
  const Cell& cell = cells_[c];
  return idx < cell.zones.size() ? &cell.zones[idx] : nullptr;
}

size_t SpaceDecomposition::zone_count() const {
  size_t n = 0;
  for (const Cell& c : cells_) n += c.zones.size();
  return n;
}

std::optional<CellId> SpaceDecomposition::cell_of(const Vector3d& p) const {
  if (!p.allFinite()) return std::nullopt;
  Vector3i v;
  for (int a = 0; a < 3; ++a) v[a] = static_cast<int>(std::floor((p[a] - origin_[a]) / res_));
  if ((v.array() < 0).any() || (v.array() >= dims_.array()).any()) return std::nullopt;
  const int ix = v.x() / cell_voxels_;
  const int iy = v.y() / cell_voxels_;
  int iz = 0;
  while (iz + 1 < grid_.z() &&
         v.z() > cells_[static_cast<size_t>(ix + grid_.x() * (iy + grid_.y() * iz))].box.max.z()) {
    ++iz;
  }
  return static_cast<CellId>(ix + grid_.x() * (iy + grid_.y() * iz));
}

std::optional<ZoneId> SpaceDecomposition::zone_of(const Vector3d& p) const {
  const std::optional<CellId> c = cell_of(p);
  if (!c) return std::nullopt;
  const Cell& cell = cells_[*c];
  Vector3i lo, hi;
  lattice_range(cell, lo, hi);
  if ((lo.array() > hi.array()).any()) return std::nullopt;
  const int s = config_.sample_stride_voxels;
  Vector3i l;
  for (int a = 0; a < 3; ++a) {
    const double x = (p[a] - origin_[a]) / res_ - 0.5;  // voxel-centre coordinates
    l[a] = std::clamp(static_cast<int>(std::lround(x / s)), lo[a], hi[a]);
  }
  if (config_.two_d) l.z() = 0;
  const uint8_t z = labels_[label_index(l)];
  if (z == kNoZone) return std::nullopt;
  return cell.id * kZoneIdsPerCell + z;
}

Result<ActivationResult> SpaceDecomposition::activate(const VoxelMap& map,
                                                      const std::vector<ViewpointRef>& viewpoints,
                                                      const std::vector<ZoneId>& hole_zones) {
  if (map.dims() != dims_ || map.origin_m() != origin_ || map.resolution_m() != res_) {
    return Error{"SpaceDecomposition: the map's grid differs from the layout it was created for"};
  }
  std::vector<ZoneId> holes = hole_zones;
  std::sort(holes.begin(), holes.end());
  for (Cell& c : cells_) {
    for (Zone& z : c.zones) {
      z.frontier_ids.clear();
      z.active_centre_m = z.centre_m;
      z.active =
          z.kind == ZoneKind::kUnknown && !std::binary_search(holes.begin(), holes.end(), z.id);
    }
  }
  ActivationResult out;
  out.assignments.resize(viewpoints.size());
  // Viewpoints by cell (cells with several free zones need searches).
  std::vector<std::optional<CellId>> cell_ids(viewpoints.size());
  std::vector<std::pair<CellId, size_t>> by_cell;
  for (size_t vi = 0; vi < viewpoints.size(); ++vi) {
    cell_ids[vi] = cell_of(viewpoints[vi].position_m);
    if (cell_ids[vi] && cells_[*cell_ids[vi]].free_zone_count > 1) {
      by_cell.emplace_back(*cell_ids[vi], vi);
    }
  }
  std::sort(by_cell.begin(), by_cell.end());
  // cost[vi * kZoneIdsPerCell + zi]: PathCostModel time viewpoint -> free zone zi (inf: none).
  std::vector<double> cost(viewpoints.size() * kZoneIdsPerCell,
                           std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < by_cell.size();) {
    size_t j = i;
    while (j < by_cell.size() && by_cell[j].first == by_cell[i].first) ++j;
    const Cell& cell = cells_[by_cell[i].first];
    // One search per free zone, from its centre to every viewpoint of the cell.
    MultiGoalRequest req;
    req.mode = Traversable::kFree;
    req.bounds = cell.box;
    for (size_t k = i; k < j; ++k) req.goals_m.push_back(viewpoints[by_cell[k].second].position_m);
    for (int zi = 0; zi < cell.free_zone_count; ++zi) {
      const Zone& z = cell.zones[static_cast<size_t>(zi)];
      req.start_m = z.centre_m;
      Result<MultiGoalResult> r = astar_.search_many(map, req);
      if (!r.ok()) return Error{"activation: " + r.error().message};
      out.astar_expansions += r->expansions;
      out.reach_visits += r->reach_visits;
      out.searches += r->searches;
      for (size_t k = i; k < j; ++k) {
        const AstarResult& a = r->results[k - i];
        if (!a.found()) continue;
        // Costed from the viewpoint to the centre (the path reversed).
        std::vector<Vector3d> path(a.path.rbegin(), a.path.rend());
        AstarRequest rule = req.request_for(k - i);
        std::swap(rule.start_m, rule.goal_m);
        Result<PathCost> c = cost_.evaluate(shorten_path(map, path, rule));
        if (!c.ok()) return c.error();
        cost[by_cell[k].second * kZoneIdsPerCell + static_cast<size_t>(zi)] = c->total_s;
      }
    }
    i = j;
  }
  // Sum of owned viewpoint positions per zone (for the active centre).
  std::vector<std::pair<ZoneId, Vector3d>> owned;
  for (size_t vi = 0; vi < viewpoints.size(); ++vi) {
    const ViewpointRef& vp = viewpoints[vi];
    const std::optional<CellId> cid = cell_ids[vi];
    if (!cid || cells_[*cid].free_zone_count == 0) {
      ++out.unassigned;
      continue;
    }
    Cell& cell = cells_[*cid];
    double best = std::numeric_limits<double>::infinity();
    int best_zone = -1;
    // With one free zone there is nothing to choose: reachable or not (the "every zone"
    // rule), the viewpoint goes to that zone, so no search is needed (and it is not counted
    // as unreachable).
    if (cell.free_zone_count == 1) {
      best = 0.0;
      best_zone = 0;
    }
    for (int zi = 0; zi < cell.free_zone_count && cell.free_zone_count > 1; ++zi) {
      const double c = cost[vi * kZoneIdsPerCell + static_cast<size_t>(zi)];
      if (c < best) {
        best = c;
        best_zone = zi;
      }
    }
    std::vector<ZoneId>& assigned = out.assignments[vi];
    if (best_zone < 0 || best > config_.unreachable_cost_s) {
      ++out.unreachable;
      for (int zi = 0; zi < cell.free_zone_count; ++zi) {
        assigned.push_back(cell.zones[static_cast<size_t>(zi)].id);
      }
    } else {
      assigned.push_back(cell.zones[static_cast<size_t>(best_zone)].id);
    }
    for (ZoneId id : assigned) {
      Zone& z = cell.zones[id % kZoneIdsPerCell];
      z.frontier_ids.push_back(vp.frontier_id);
      z.active = true;
      owned.emplace_back(id, vp.position_m);
    }
  }
  // Active centres: mean of the owned viewpoints, snapped to the nearest sample.
  std::stable_sort(owned.begin(), owned.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (size_t i = 0; i < owned.size();) {
    size_t j = i;
    Vector3d sum = Vector3d::Zero();
    while (j < owned.size() && owned[j].first == owned[i].first) sum += owned[j++].second;
    Zone& z = cells_[cell_of_zone(owned[i].first)].zones[owned[i].first % kZoneIdsPerCell];
    const Vector3d mean = sum / static_cast<double>(j - i);
    double best = std::numeric_limits<double>::infinity();
    for (uint32_t v : z.samples) {
      const Vector3d c = map.center_of(map.voxel_of_index(v));
      const double d2 = (c - mean).squaredNorm();
      if (d2 < best) {
        best = d2;
        z.active_centre_m = c;
      }
    }
    i = j;
  }
  return out;
}

}  // namespace sage::planning
