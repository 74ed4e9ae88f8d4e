#include "components/planning/voxel_astar.h"

#include "components/common/config.h"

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
  d.field("conservative_coarse_nodes", c.conservative_coarse_nodes);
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

namespace {

// The node grid of one search: node box, step, traversability rule.
struct Grid {
  VoxelBox box;  // clipped bounds (voxels)
  int s = 1;
  double step_m = 0.0;
  Vector3i nlo, n;
  int32_t nxy = 0;
  const uint8_t* states = nullptr;
  const float* esdf = nullptr;
  int64_t dimx = 0, dimxy = 0;
  int64_t base = 0;  // linear voxel index of node nlo (s == 1)
  Traversable mode = Traversable::kFree;
  bool use_clearance = false;
  float clearance = 0.0f;
  double clearance_d = 0.0;
  bool all_voxels = false;

  int32_t local_of(const Vector3i& node) const {
    const Vector3i l = node - nlo;
    return static_cast<int32_t>(l.x() + n.x() * (l.y() + n.y() * l.z()));
  }
  Vector3i node_of(int32_t idx) const {
    return Vector3i(idx % n.x(), (idx / n.x()) % n.y(), idx / nxy) + nlo;
  }
  Vector3i node_of_voxel(const Vector3i& v) const {
    return Vector3i(floor_div(v.x(), s), floor_div(v.y(), s), floor_div(v.z(), s));
  }
  // Representative voxel of a node: its centre voxel clamped into the bounds.
  Vector3i centre_voxel(const Vector3i& node) const {
    const Vector3i c = (node * s).array() + s / 2;
    return c.cwiseMax(box.min).cwiseMin(box.max);
  }
  bool voxel_ok(size_t vi) const {
    if (!state_ok(states[vi], mode)) return false;
    // Compare in double (the float threshold is only a cheap pre-filter).
    return !(use_clearance && esdf[vi] <= clearance && static_cast<double>(esdf[vi]) < clearance_d);
  }
  // Local node coordinates.
  bool traversable(int x, int y, int z) const {
    if (s == 1) return voxel_ok(static_cast<size_t>(base + x + dimx * y + dimxy * z));
    const Vector3i node = Vector3i(x, y, z) + nlo;
    if (!all_voxels) {
      const Vector3i c = centre_voxel(node);
      return voxel_ok(static_cast<size_t>(c.x() + dimx * c.y() + dimxy * c.z()));
    }
    const Vector3i lo = (node * s).cwiseMax(box.min);
    const Vector3i hi = ((node * s).array() + (s - 1)).matrix().cwiseMin(box.max);
    for (int vz = lo.z(); vz <= hi.z(); ++vz) {
      for (int vy = lo.y(); vy <= hi.y(); ++vy) {
        const int64_t row = dimx * vy + dimxy * vz;
        for (int vx = lo.x(); vx <= hi.x(); ++vx) {
          if (!voxel_ok(static_cast<size_t>(row + vx))) return false;
        }
      }
    }
    return true;
  }
};

struct Move {
  int dx, dy, dz;
  int32_t dl;
  double cost;
};

std::array<Move, 26> make_moves(const Grid& g) {
  std::array<Move, 26> moves;
  size_t m = 0;
  for (int dz = -1; dz <= 1; ++dz) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const int k = std::abs(dx) + std::abs(dy) + std::abs(dz);
        if (k == 0) continue;
        moves[m++] = {dx, dy, dz, dx + g.n.x() * dy + g.nxy * dz,
                      g.step_m * (k == 1 ? 1.0 : (k == 2 ? kSqrt2 : kSqrt3))};
      }
    }
  }
  return moves;
}

}  // namespace

uint32_t VoxelAstar::next_generation() {
  // Marks are generation * 4 + flag; on wrap-around invalidate everything once.
  if (++generation_ >= (1u << 30)) {
    std::fill(stamp_.begin(), stamp_.end(), 0u);
    generation_ = 1;
  }
  return generation_;
}

namespace {

// Validates the common inputs and builds the grid (no goal checks).
Result<Grid> make_grid(const VoxelMap& map, int s, bool all_voxels, const Vector3d& start_m,
                       Traversable mode, const std::optional<double>& min_clearance_m,
                       const std::optional<VoxelBox>& bounds) {
  if (!finite(start_m)) return Error{"A*: non-finite start or goal"};
  if (min_clearance_m && !std::isfinite(*min_clearance_m)) {
    return Error{"A*: non-finite min_clearance_m"};
  }
  Grid g;
  g.box = clip_to_map(map, bounds);
  if (g.box.empty()) return Error{"A*: search bounds are empty or outside the map"};
  if (!g.box.contains(map.voxel_of(start_m))) {
    return Error{"A*: start " + common::to_string(start_m) + " outside the search bounds"};
  }
  g.s = s;
  g.step_m = s * map.resolution_m();
  Vector3i nhi;
  for (int a = 0; a < 3; ++a) {
    g.nlo[a] = floor_div(g.box.min[a], s);
    nhi[a] = floor_div(g.box.max[a], s);
  }
  g.n = nhi - g.nlo + Vector3i::Ones();
  const int64_t total = static_cast<int64_t>(g.n.x()) * g.n.y() * g.n.z();
  if (total >= INT32_MAX) return Error{"A*: search box has too many nodes"};
  g.nxy = g.n.x() * g.n.y();
  g.states = map.state_data();
  g.esdf = map.esdf_data();
  g.dimx = map.dims().x();
  g.dimxy = static_cast<int64_t>(map.dims().x()) * map.dims().y();
  g.base = static_cast<int64_t>(g.nlo.x()) + g.dimx * g.nlo.y() + g.dimxy * g.nlo.z();
  g.mode = mode;
  g.use_clearance = min_clearance_m.has_value();
  g.clearance = g.use_clearance ? static_cast<float>(*min_clearance_m) : 0.0f;
  g.clearance_d = g.use_clearance ? *min_clearance_m : 0.0;
  g.all_voxels = all_voxels;
  return g;
}

Result<Vector3i> goal_node(const VoxelMap& map, const Grid& g, const Vector3d& goal_m) {
  if (!finite(goal_m)) return Error{"A*: non-finite start or goal"};
  const Vector3i vg = map.voxel_of(goal_m);
  if (!g.box.contains(vg)) {
    return Error{"A*: goal " + common::to_string(goal_m) + " outside the search bounds"};
  }
  return g.node_of_voxel(vg);
}

}  // namespace

Result<AstarResult> VoxelAstar::search(const VoxelMap& map, const AstarRequest& req) {
  if (!finite(req.goal_m)) return Error{"A*: non-finite start or goal"};
  Result<Grid> grid = make_grid(map, step_voxels(map), config_.conservative_coarse_nodes,
                                req.start_m, req.mode, req.min_clearance_m, req.bounds);
  if (!grid.ok()) return grid.error();
  const Grid& G = grid.value();
  Result<Vector3i> gn = goal_node(map, G, req.goal_m);
  if (!gn.ok()) return gn.error();

  const size_t count = static_cast<size_t>(G.nxy) * static_cast<size_t>(G.n.z());
  if (stamp_.size() < count) {
    g_.resize(count);
    parent_.resize(count);
    stamp_.resize(count, 0u);
  }
  const uint32_t gen = next_generation();

  const Vector3i start_node = G.node_of_voxel(map.voxel_of(req.start_m));
  const Vector3i goal_node_v = gn.value();
  const int32_t start_idx = G.local_of(start_node);
  const int32_t goal_idx = G.local_of(goal_node_v);

  AstarResult out;
  const double euclid = (req.goal_m - req.start_m).norm();
  // Conservative coarse nodes: the segments start -> first node centre and last node
  // centre -> goal must be clear too (the endpoints' own nodes are not tested).
  const bool check = G.all_voxels && G.s > 1;
  AstarRequest rule = req;
  const auto clear = [&](const Vector3d& a, const Vector3d& b) {
    rule.start_m = a;
    rule.goal_m = b;
    return segment_is_clear(map, a, b, rule);
  };
  if (start_idx == goal_idx && check && !clear(req.start_m, req.goal_m)) {
    out.status = AstarStatus::kNoPath;
    out.length_m = out.grid_cost_m = std::numeric_limits<double>::infinity();
    return out;
  }
  if (start_idx == goal_idx) {
    out.status = AstarStatus::kFound;
    out.path = {req.start_m, req.goal_m};
    out.length_m = euclid;
    out.grid_cost_m = 0.0;
    return out;
  }

  const int nx = G.n.x();
  const int ny = G.n.y();
  const int nz = G.n.z();
  const int32_t nxy = G.nxy;
  const std::array<Move, 26> moves = make_moves(G);
  const double step_m = G.step_m;
  const Vector3i gl = goal_node_v - G.nlo;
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
    const Vector3i sl = start_node - G.nlo;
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
        out.path.push_back(map.center_of(G.centre_voxel(G.node_of(*it))));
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
        if (ni != goal_idx && !G.traversable(x, y, z)) {
          stamp_[nu] = mark_base + kBlocked;
          continue;
        }
        stamp_[nu] = mark_base + kOpen;
        g_[nu] = std::numeric_limits<double>::infinity();
      }
      const double ng = top.g + mv.cost;
      if (check && ng < g_[nu] && (top.node == start_idx || ni == goal_idx)) {
        const Vector3d a = top.node == start_idx
                               ? req.start_m
                               : map.center_of(G.centre_voxel(G.node_of(top.node)));
        const Vector3d b =
            ni == goal_idx ? req.goal_m : map.center_of(G.centre_voxel(G.node_of(ni)));
        if (!clear(a, b)) continue;
      }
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

AstarRequest MultiGoalRequest::request_for(size_t i) const {
  AstarRequest r;
  r.start_m = start_m;
  r.goal_m = i < goals_m.size() ? goals_m[i] : start_m;
  r.mode = mode;
  r.min_clearance_m = min_clearance_m;
  r.bounds = bounds;
  return r;
}

Result<MultiGoalResult> VoxelAstar::search_many(const VoxelMap& map, const MultiGoalRequest& req) {
  Result<Grid> grid = make_grid(map, step_voxels(map), config_.conservative_coarse_nodes,
                                req.start_m, req.mode, req.min_clearance_m, req.bounds);
  if (!grid.ok()) return grid.error();
  const Grid& G = grid.value();
  const size_t ngoals = req.goals_m.size();
  std::vector<int32_t> goal_idx(ngoals);
  for (size_t i = 0; i < ngoals; ++i) {
    Result<Vector3i> gn = goal_node(map, G, req.goals_m[i]);
    if (!gn.ok()) return gn.error();
    goal_idx[i] = G.local_of(gn.value());
  }
  const Vector3i start_node = G.node_of_voxel(map.voxel_of(req.start_m));
  const int32_t start_idx = G.local_of(start_node);
  const bool check = G.all_voxels && G.s > 1;  // endpoint segments must be clear
  AstarRequest rule = req.request_for(0);
  const auto clear = [&](const Vector3d& a, const Vector3d& b) {
    rule.start_m = a;
    rule.goal_m = b;
    return segment_is_clear(map, a, b, rule);
  };
  const auto centre_m = [&](int32_t i) { return map.center_of(G.centre_voxel(G.node_of(i))); };

  MultiGoalResult out;
  out.results.resize(ngoals);
  // Targets: goals outside the start node, as (node, goal index), sorted.
  std::vector<std::pair<int32_t, int32_t>> targets;
  for (size_t i = 0; i < ngoals; ++i) {
    AstarResult& r = out.results[i];
    r.status = AstarStatus::kNoPath;
    r.length_m = r.grid_cost_m = std::numeric_limits<double>::infinity();
    if (goal_idx[i] != start_idx) {
      targets.emplace_back(goal_idx[i], static_cast<int32_t>(i));
    } else if (!check || clear(req.start_m, req.goals_m[i])) {
      r.status = AstarStatus::kFound;
      r.path = {req.start_m, req.goals_m[i]};
      r.length_m = (req.goals_m[i] - req.start_m).norm();
      r.grid_cost_m = 0.0;
    }
  }
  std::sort(targets.begin(), targets.end());
  if (targets.empty()) return out;
  const size_t ntargets = targets.size();

  const size_t count = static_cast<size_t>(G.nxy) * static_cast<size_t>(G.n.z());
  if (stamp_.size() < count + ntargets) {
    g_.resize(count + ntargets);
    parent_.resize(count + ntargets);
    stamp_.resize(count + ntargets, 0u);
  }
  if (tcache_.size() < count) {
    tcache_.resize(count, 0u);
    goal_mark_.resize(count, 0u);
  }
  if (++tgen_ >= (1u << 30)) {
    std::fill(tcache_.begin(), tcache_.end(), 0u);
    std::fill(goal_mark_.begin(), goal_mark_.end(), 0u);
    tgen_ = 1;
  }
  const uint32_t tbase = tgen_ * 4u;
  for (const auto& t : targets) goal_mark_[static_cast<size_t>(t.first)] = tgen_;
  const auto is_goal = [&](size_t i) { return goal_mark_[i] == tgen_; };
  // Targets (indices into `targets`) at node v.
  const auto targets_at = [&](int32_t v) {
    const auto lo =
        std::lower_bound(targets.begin(), targets.end(), std::pair<int32_t, int32_t>{v, -1});
    size_t k = static_cast<size_t>(lo - targets.begin());
    size_t e = k;
    while (e < ntargets && targets[e].first == v) ++e;
    return std::pair<size_t, size_t>{k, e};
  };
  const int nx = G.n.x();
  const int ny = G.n.y();
  const int nz = G.n.z();
  const int32_t nxy = G.nxy;
  // Cached traversability of a (non-start) node.
  const auto trav = [&](int32_t i, int x, int y, int z) {
    const size_t u = static_cast<size_t>(i);
    if (tcache_[u] >= tbase) return tcache_[u] == tbase + 1u;
    const bool t = G.traversable(x, y, z);
    tcache_[u] = tbase + (t ? 1u : 2u);
    return t;
  };
  // Point of node u on a path (the start position for the start node).
  const auto point_of = [&](int32_t u) { return u == start_idx ? req.start_m : centre_m(u); };
  const std::array<Move, 26> moves = make_moves(G);

  // 1. Reachability (BFS over traversable nodes; goals are entered, never expanded as goals).
  std::vector<uint8_t> reached(ntargets, 0);
  size_t nreached = 0;
  {
    const uint32_t mark = next_generation() * 4u + kClosed;
    queue_.clear();
    queue_.push_back(start_idx);
    stamp_[static_cast<size_t>(start_idx)] = mark;
    bool capped = false;
    for (size_t qi = 0; qi < queue_.size() && nreached < ntargets; ++qi) {
      if (qi >= config_.max_expansions) {
        capped = true;
        break;
      }
      const int32_t u = queue_[qi];
      ++out.reach_visits;
      const int lx = u % nx;
      const int ly = (u / nx) % ny;
      const int lz = u / nxy;
      for (const Move& mv : moves) {
        const int x = lx + mv.dx;
        const int y = ly + mv.dy;
        const int z = lz + mv.dz;
        if (x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz) continue;
        const int32_t v = u + mv.dl;
        const size_t vu = static_cast<size_t>(v);
        if (is_goal(vu)) {
          const auto [k0, k1] = targets_at(v);
          for (size_t k = k0; k < k1; ++k) {
            if (reached[k]) continue;
            const Vector3d& gm = req.goals_m[static_cast<size_t>(targets[k].second)];
            if (!check || clear(point_of(u), gm)) {
              reached[k] = 1;
              ++nreached;
            }
          }
        }
        if (stamp_[vu] == mark || !trav(v, x, y, z)) continue;
        if (check && u == start_idx && !clear(req.start_m, centre_m(v))) continue;
        stamp_[vu] = mark;
        queue_.push_back(v);
      }
    }
    if (capped) std::fill(reached.begin(), reached.end(), 1);  // unknown: search them all
    nreached = static_cast<size_t>(std::count(reached.begin(), reached.end(), 1));
  }

  // 2. Search: one A* for a single reachable goal, else one Dijkstra.
  if (nreached == 0) return out;
  out.searches = 1;
  if (nreached == 1) {
    const size_t k =
        static_cast<size_t>(std::find(reached.begin(), reached.end(), 1) - reached.begin());
    const size_t gi = static_cast<size_t>(targets[k].second);
    Result<AstarResult> r = search(map, req.request_for(gi));
    if (!r.ok()) return r.error();
    out.expansions = r->expansions;
    out.results[gi] = std::move(r).value();
    out.results[gi].expansions = 0;
    return out;
  }

  const uint32_t mark_base = next_generation() * 4u;
  const auto flag_of = [&](size_t i) -> uint32_t {
    const uint32_t m = stamp_[i];
    return m >= mark_base ? m - mark_base : 0u;
  };
  const int32_t virt0 = static_cast<int32_t>(count);  // virtual goal state of target k
  for (size_t k = 0; k < ntargets; ++k) {
    stamp_[count + k] = mark_base + kOpen;
    g_[count + k] = std::numeric_limits<double>::infinity();
  }
  heap_.clear();
  stamp_[static_cast<size_t>(start_idx)] = mark_base + kOpen;
  g_[static_cast<size_t>(start_idx)] = 0.0;
  parent_[static_cast<size_t>(start_idx)] = -1;
  heap_.push_back({0.0, 0.0, start_idx});
  std::optional<common::Time> deadline;
  if (config_.time_budget_s && clock_ != nullptr) {
    deadline = clock_->now() + common::Duration::from_seconds(*config_.time_budget_s);
  }
  const auto relax = [&](size_t i, double ng, int32_t from) {
    if (ng < g_[i]) {
      g_[i] = ng;
      parent_[i] = from;
      heap_.push_back({ng, ng, static_cast<int32_t>(i)});
      std::push_heap(heap_.begin(), heap_.end(), HeapLess{});
    }
  };
  size_t settled = 0;
  uint64_t expansions = 0;
  AstarStatus stop = AstarStatus::kNoPath;
  double bound = 0.0;  // smallest g on the open list when a cap stopped the search
  while (!heap_.empty()) {
    std::pop_heap(heap_.begin(), heap_.end(), HeapLess{});
    const HeapEntry top = heap_.back();
    heap_.pop_back();
    const size_t ti = static_cast<size_t>(top.node);
    if (flag_of(ti) == kClosed || top.g > g_[ti]) continue;  // stale entry
    stamp_[ti] = mark_base + kClosed;
    if (top.node >= virt0) {
      if (reached[ti - count] && ++settled == nreached) break;
      continue;
    }
    const bool cap = expansions >= config_.max_expansions;
    bool timeout = false;
    if (!cap && deadline && expansions % config_.clock_check_interval == 0 && expansions > 0) {
      timeout = clock_->now() >= *deadline;
    }
    if (cap || timeout) {
      stop = cap ? AstarStatus::kExpansionCap : AstarStatus::kTimeout;
      bound = top.g;
      break;
    }
    ++expansions;
    const int32_t u = top.node;
    const int lx = u % nx;
    const int ly = (u / nx) % ny;
    const int lz = u / nxy;
    for (const Move& mv : moves) {
      const int x = lx + mv.dx;
      const int y = ly + mv.dy;
      const int z = lz + mv.dz;
      if (x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz) continue;
      const int32_t ni = u + mv.dl;
      const size_t nu = static_cast<size_t>(ni);
      const double ng = top.g + mv.cost;
      if (is_goal(nu)) {
        const auto [k0, k1] = targets_at(ni);
        for (size_t k = k0; k < k1; ++k) {
          if (!reached[k] || flag_of(count + k) == kClosed || !(ng < g_[count + k])) continue;
          const Vector3d& gm = req.goals_m[static_cast<size_t>(targets[k].second)];
          if (!check || clear(point_of(u), gm)) relax(count + k, ng, u);
        }
      }
      const uint32_t f = flag_of(nu);
      if (f == kClosed || f == kBlocked) continue;
      if (f == 0) {
        if (!trav(ni, x, y, z)) {
          stamp_[nu] = mark_base + kBlocked;
          continue;
        }
        stamp_[nu] = mark_base + kOpen;
        g_[nu] = std::numeric_limits<double>::infinity();
      }
      if (!(ng < g_[nu])) continue;
      if (check && u == start_idx && !clear(req.start_m, centre_m(ni))) continue;
      relax(nu, ng, u);
    }
  }
  out.expansions = expansions;
  std::vector<int32_t> chain;
  for (size_t k = 0; k < ntargets; ++k) {
    if (!reached[k]) continue;
    const size_t gi = static_cast<size_t>(targets[k].second);
    AstarResult& r = out.results[gi];
    if (flag_of(count + k) == kClosed) {
      r.status = AstarStatus::kFound;
      r.grid_cost_m = g_[count + k];
      chain.clear();
      for (int32_t c = parent_[count + k]; c != -1 && c != start_idx;
           c = parent_[static_cast<size_t>(c)]) {
        chain.push_back(c);
      }
      r.path.clear();
      r.path.reserve(chain.size() + 2);
      r.path.push_back(req.start_m);
      for (auto it = chain.rbegin(); it != chain.rend(); ++it) r.path.push_back(centre_m(*it));
      r.path.push_back(req.goals_m[gi]);
      r.length_m = polyline_length_m(r.path);
    } else if (stop != AstarStatus::kNoPath) {
      r.status = stop;
      r.fallback = true;
      r.path = {req.start_m, req.goals_m[gi]};
      r.grid_cost_m = std::max((req.goals_m[gi] - req.start_m).norm(), bound);
      r.length_m = r.grid_cost_m;
    }
  }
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
