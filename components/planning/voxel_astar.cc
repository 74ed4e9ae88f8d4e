#include "components/planning/voxel_astar.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>

namespace sage::planning {

using common::Error;
using common::Result;
using Eigen::Vector3d;
using Eigen::Vector3i;
using mapping::VoxelBox;
using mapping::VoxelMap;
using mapping::VoxelState;

namespace {

constexpr uint8_t kOpen = 1;
constexpr uint8_t kClosed = 2;
constexpr uint8_t kBlocked = 3;
constexpr double kSqrt2 = 1.41421356237309504880;
constexpr double kSqrt3 = 1.73205080756887729353;

// Floor division for possibly negative numerators.
int floor_div(int a, int b) {
  const int q = a / b;
  return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}

// Octile distance on a 26-connected grid with unit steps, from |d| per axis.
double octile(int dx, int dy, int dz) {
  int a = std::abs(dx);
  int b = std::abs(dy);
  int c = std::abs(dz);
  if (a < b) std::swap(a, b);
  if (b < c) std::swap(b, c);
  if (a < b) std::swap(a, b);
  // a >= b >= c
  return kSqrt3 * c + kSqrt2 * (b - c) + static_cast<double>(a - b);
}

bool state_ok(uint8_t s, Traversable mode) {
  switch (mode) {
    case Traversable::kFree:
      return s == static_cast<uint8_t>(VoxelState::kFree);
    case Traversable::kFreeOrUnknown:
      return s != static_cast<uint8_t>(VoxelState::kOccupied);
    case Traversable::kUnknown:
      return s == static_cast<uint8_t>(VoxelState::kUnknown);
  }
  return false;
}

VoxelBox clip_to_map(const VoxelMap& map, const std::optional<VoxelBox>& bounds) {
  VoxelBox b;
  b.min = Vector3i::Zero();
  b.max = map.dims() - Vector3i::Ones();
  if (bounds) {
    if (bounds->empty()) return VoxelBox{};
    b.min = b.min.cwiseMax(bounds->min);
    b.max = b.max.cwiseMin(bounds->max);
  }
  return b;
}

bool finite(const Vector3d& v) { return v.allFinite(); }

}  // namespace

std::string_view to_string(Traversable t) {
  switch (t) {
    case Traversable::kFree:
      return "FREE";
    case Traversable::kFreeOrUnknown:
      return "FREE_OR_UNKNOWN";
    case Traversable::kUnknown:
      return "UNKNOWN";
  }
  return "?";
}

std::string_view to_string(AstarStatus s) {
  switch (s) {
    case AstarStatus::kFound:
      return "FOUND";
    case AstarStatus::kNoPath:
      return "NO_PATH";
    case AstarStatus::kExpansionCap:
      return "EXPANSION_CAP";
    case AstarStatus::kTimeout:
      return "TIMEOUT";
  }
  return "?";
}

void declare_config(VoxelAstarConfig& c, common::ConfigDeclarer& d) {
  d.name("VoxelAstarConfig");
  d.field("grid_step_m", c.grid_step_m, "m").in_range(0.01, 10.0);
  d.field("max_expansions", c.max_expansions, "nodes").at_least(1);
  d.field("time_budget_s", c.time_budget_s, "s").greater_than(0.0);
  d.field("clock_check_interval", c.clock_check_interval, "expansions").at_least(1);
}

Result<VoxelAstar> VoxelAstar::create(const VoxelAstarConfig& config, const common::Clock* clock) {
  if (common::Status s = common::validate(config); !s.ok()) {
    return Error{"VoxelAstarConfig: " + s.error().message};
  }
  if (config.time_budget_s && clock == nullptr) {
    return Error{"VoxelAstarConfig: time_budget_s is set but no clock was given"};
  }
  return VoxelAstar(config, clock);
}

int VoxelAstar::step_voxels(const VoxelMap& map) const {
  if (!config_.grid_step_m) return 1;
  return std::max(1, static_cast<int>(std::lround(*config_.grid_step_m / map.resolution_m())));
}

bool is_traversable(const VoxelMap& map, const Vector3i& voxel, Traversable mode,
                    const std::optional<double>& min_clearance_m) {
  if (!map.is_in_box(voxel)) return false;
  const size_t idx = map.linear_index(voxel);
  if (!state_ok(map.state_data()[idx], mode)) return false;
  if (min_clearance_m && static_cast<double>(map.esdf_data()[idx]) < *min_clearance_m) {
    return false;
  }
  return true;
}

Result<AstarResult> VoxelAstar::search(const VoxelMap& map, const AstarRequest& req) {
  if (!finite(req.start_m) || !finite(req.goal_m)) {
    return Error{"A*: non-finite start or goal"};
  }
  if (req.min_clearance_m && !std::isfinite(*req.min_clearance_m)) {
    return Error{"A*: non-finite min_clearance_m"};
  }
  const VoxelBox box = clip_to_map(map, req.bounds);
  if (box.empty()) return Error{"A*: search bounds are empty or outside the map"};
  const Vector3i vs = map.voxel_of(req.start_m);
  const Vector3i vg = map.voxel_of(req.goal_m);
  if (!box.contains(vs)) {
    return Error{"A*: start " + common::to_string(req.start_m) + " outside the search bounds"};
  }
  if (!box.contains(vg)) {
    return Error{"A*: goal " + common::to_string(req.goal_m) + " outside the search bounds"};
  }

  const int s = step_voxels(map);
  const double step_m = s * map.resolution_m();
  Vector3i nlo, nhi;
  for (int a = 0; a < 3; ++a) {
    nlo[a] = floor_div(box.min[a], s);
    nhi[a] = floor_div(box.max[a], s);
  }
  const Vector3i n = nhi - nlo + Vector3i::Ones();
  const int64_t total = static_cast<int64_t>(n.x()) * n.y() * n.z();
  if (total >= INT32_MAX) return Error{"A*: search box has too many nodes"};
  const size_t count = static_cast<size_t>(total);
  if (stamp_.size() < count) {
    g_.resize(count);
    parent_.resize(count);
    stamp_.resize(count, 0u);
  }
  // Marks are generation * 4 + flag; on wrap-around invalidate everything once.
  if (++generation_ >= (1u << 30)) {
    std::fill(stamp_.begin(), stamp_.end(), 0u);
    generation_ = 1;
  }
  const uint32_t gen = generation_;

  const auto local_of = [&](const Vector3i& node) {
    const Vector3i l = node - nlo;
    return static_cast<int32_t>(l.x() + n.x() * (l.y() + n.y() * l.z()));
  };
  const auto node_of = [&](int32_t idx) -> Vector3i {
    const int x = idx % n.x();
    const int y = (idx / n.x()) % n.y();
    const int z = idx / (n.x() * n.y());
    return Vector3i(x, y, z) + nlo;
  };
  // Representative voxel of a node: its centre voxel clamped into the bounds.
  const auto centre_voxel = [&](const Vector3i& node) -> Vector3i {
    const Vector3i c = (node * s).array() + s / 2;
    return c.cwiseMax(box.min).cwiseMin(box.max);
  };

  Vector3i start_node, goal_node;
  for (int a = 0; a < 3; ++a) {
    start_node[a] = floor_div(vs[a], s);
    goal_node[a] = floor_div(vg[a], s);
  }
  const int32_t start_idx = local_of(start_node);
  const int32_t goal_idx = local_of(goal_node);

  AstarResult out;
  const double euclid = (req.goal_m - req.start_m).norm();
  if (start_idx == goal_idx) {
    out.status = AstarStatus::kFound;
    out.path = {req.start_m, req.goal_m};
    out.length_m = euclid;
    out.grid_cost_m = 0.0;
    return out;
  }

  // Neighbour moves: lattice offset, local index delta, cost.
  const int nx = n.x();
  const int ny = n.y();
  const int nz = n.z();
  const int32_t nxy = nx * ny;
  struct Move {
    int dx, dy, dz;
    int32_t dl;
    double cost;
  };
  std::array<Move, 26> moves;
  {
    size_t m = 0;
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int k = std::abs(dx) + std::abs(dy) + std::abs(dz);
          if (k == 0) continue;
          moves[m++] = {dx, dy, dz, dx + nx * dy + nxy * dz,
                        step_m * (k == 1 ? 1.0 : (k == 2 ? kSqrt2 : kSqrt3))};
        }
      }
    }
  }

  const uint8_t* states = map.state_data();
  const float* esdf = map.esdf_data();
  const Vector3i dims = map.dims();
  const int64_t dimx = dims.x();
  const int64_t dimxy = static_cast<int64_t>(dims.x()) * dims.y();
  const bool unit = s == 1;  // node == voxel, always inside the bounds
  const int64_t base = static_cast<int64_t>(nlo.x()) + dimx * nlo.y() + dimxy * nlo.z();
  const Traversable mode = req.mode;
  const bool use_clearance = req.min_clearance_m.has_value();
  const float clearance = use_clearance ? static_cast<float>(*req.min_clearance_m) : 0.0f;
  const double clearance_d = use_clearance ? *req.min_clearance_m : 0.0;
  const auto traversable = [&](int x, int y, int z) {
    size_t vi;
    if (unit) {
      vi = static_cast<size_t>(base + x + dimx * y + dimxy * z);
    } else {
      const Vector3i c = centre_voxel(Vector3i(x, y, z) + nlo);
      vi = static_cast<size_t>(c.x() + dimx * c.y() + dimxy * c.z());
    }
    if (!state_ok(states[vi], mode)) return false;
    // Compare in double (the float threshold is only a cheap pre-filter).
    if (use_clearance && esdf[vi] <= clearance && static_cast<double>(esdf[vi]) < clearance_d) {
      return false;
    }
    return true;
  };
  const Vector3i gl = goal_node - nlo;
  const auto h = [&](int x, int y, int z) {
    return step_m * octile(gl.x() - x, gl.y() - y, gl.z() - z);
  };

  // mark_ >= mark_base: seen in this search, flag = mark_ - mark_base.
  const uint32_t mark_base = gen * 4u;
  const auto flag_of = [&](size_t i) -> uint32_t {
    const uint32_t m = stamp_[i];
    return m >= mark_base ? m - mark_base : 0u;
  };
  heap_.clear();
  stamp_[static_cast<size_t>(start_idx)] = mark_base + kOpen;
  g_[static_cast<size_t>(start_idx)] = 0.0;
  parent_[static_cast<size_t>(start_idx)] = -1;
  {
    const Vector3i sl = start_node - nlo;
    heap_.push_back({h(sl.x(), sl.y(), sl.z()), 0.0, start_idx});
  }

  std::optional<common::Time> deadline;
  if (config_.time_budget_s && clock_ != nullptr) {
    deadline = clock_->now() + common::Duration::from_seconds(*config_.time_budget_s);
  }

  uint64_t expansions = 0;
  while (!heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), HeapLess{});
    const HeapEntry top = heap_.back();
    heap_.pop_back();
    const size_t ti = static_cast<size_t>(top.node);
    if (flag_of(ti) == kClosed || top.g > g_[ti]) continue;  // stale entry

    if (top.node == goal_idx) {
      out.status = AstarStatus::kFound;
      out.grid_cost_m = top.g;
      out.expansions = expansions;
      std::vector<int32_t> chain;
      for (int32_t c = parent_[ti]; c != -1 && c != start_idx;
           c = parent_[static_cast<size_t>(c)]) {
        chain.push_back(c);
      }
      out.path.reserve(chain.size() + 2);
      out.path.push_back(req.start_m);
      for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
        out.path.push_back(map.center_of(centre_voxel(node_of(*it))));
      }
      out.path.push_back(req.goal_m);
      out.length_m = polyline_length_m(out.path);
      return out;
    }

    const bool cap = expansions >= config_.max_expansions;
    bool timeout = false;
    if (!cap && deadline && expansions % config_.clock_check_interval == 0 && expansions > 0) {
      timeout = clock_->now() >= *deadline;
    }
    if (cap || timeout) {
      out.status = cap ? AstarStatus::kExpansionCap : AstarStatus::kTimeout;
      out.fallback = true;
      out.expansions = expansions;
      out.path = {req.start_m, req.goal_m};
      out.grid_cost_m = std::max(euclid, top.f);
      out.length_m = out.grid_cost_m;
      return out;
    }

    stamp_[ti] = mark_base + kClosed;
    ++expansions;
    const int lx = top.node % nx;
    const int ly = (top.node / nx) % ny;
    const int lz = top.node / nxy;
    for (const Move& mv : moves) {
      const int x = lx + mv.dx;
      const int y = ly + mv.dy;
      const int z = lz + mv.dz;
      if (x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz) continue;
      const int32_t ni = top.node + mv.dl;
      const size_t nu = static_cast<size_t>(ni);
      const uint32_t f = flag_of(nu);
      if (f == kClosed || f == kBlocked) continue;
      if (f == 0) {
        if (ni != goal_idx && !traversable(x, y, z)) {
          stamp_[nu] = mark_base + kBlocked;
          continue;
        }
        stamp_[nu] = mark_base + kOpen;
        g_[nu] = std::numeric_limits<double>::infinity();
      }
      const double ng = top.g + mv.cost;
      if (ng < g_[nu]) {
        g_[nu] = ng;
        parent_[nu] = top.node;
        heap_.push_back({ng + h(x, y, z), ng, ni});
        std::push_heap(heap_.begin(), heap_.end(), HeapLess{});
      }
    }
  }
  out.status = AstarStatus::kNoPath;
  out.expansions = expansions;
  out.length_m = std::numeric_limits<double>::infinity();
  out.grid_cost_m = std::numeric_limits<double>::infinity();
  return out;
}

bool segment_is_clear(const VoxelMap& map, const Vector3d& a, const Vector3d& b,
                      const AstarRequest& rule) {
  if (!finite(a) || !finite(b)) return false;
  const VoxelBox box = clip_to_map(map, rule.bounds);
  if (box.empty()) return false;
  const Vector3i ex_a = map.voxel_of(rule.start_m);
  const Vector3i ex_b = map.voxel_of(rule.goal_m);
  const auto ok = [&](const Vector3i& v) {
    if (v == ex_a || v == ex_b) return true;
    return box.contains(v) && is_traversable(map, v, rule.mode, rule.min_clearance_m);
  };
  const double res = map.resolution_m();
  const Vector3d pa = (a - map.origin_m()) / res;  // voxel units
  const Vector3d pb = (b - map.origin_m()) / res;
  Vector3i v = map.voxel_of(a);
  const Vector3i end = map.voxel_of(b);
  const Vector3d d = pb - pa;
  Vector3i step = Vector3i::Zero();
  Vector3d t_max = Vector3d::Constant(std::numeric_limits<double>::infinity());
  Vector3d t_delta = Vector3d::Constant(std::numeric_limits<double>::infinity());
  for (int k = 0; k < 3; ++k) {
    if (d[k] > 0.0) {
      step[k] = 1;
      t_max[k] = (v[k] + 1 - pa[k]) / d[k];
      t_delta[k] = 1.0 / d[k];
    } else if (d[k] < 0.0) {
      step[k] = -1;
      t_max[k] = (pa[k] - v[k]) / -d[k];
      t_delta[k] = -1.0 / d[k];
    }
  }
  const int max_steps = (end - v).cwiseAbs().sum() + 3;
  for (int it = 0; it <= max_steps; ++it) {
    if (!ok(v)) return false;
    if (v == end) return true;
    const double t = t_max.minCoeff();
    if (t > 1.0) break;  // numerical safety: rounding left the end voxel unreached
    constexpr double kTie = 1e-9;
    for (int k = 0; k < 3; ++k) {
      if (step[k] != 0 && t_max[k] <= t + kTie) {
        v[k] += step[k];
        t_max[k] += t_delta[k];
      }
    }
  }
  return ok(end);
}

std::vector<Vector3d> shorten_path(const VoxelMap& map, const std::vector<Vector3d>& path,
                                   const AstarRequest& rule) {
  if (path.size() < 3) return path;
  AstarRequest r = rule;
  r.start_m = path.front();
  r.goal_m = path.back();
  std::vector<Vector3d> out{path.front()};
  size_t anchor = 0;
  while (anchor + 1 < path.size()) {
    size_t j = anchor + 1;
    while (j + 1 < path.size() && segment_is_clear(map, path[anchor], path[j + 1], r)) ++j;
    out.push_back(path[j]);
    anchor = j;
  }
  return out;
}

double polyline_length_m(const std::vector<Vector3d>& path) {
  double len = 0.0;
  for (size_t i = 1; i < path.size(); ++i) len += (path[i] - path[i - 1]).norm();
  return len;
}

}  // namespace sage::planning
