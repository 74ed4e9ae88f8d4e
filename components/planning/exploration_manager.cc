#include "components/planning/exploration_manager.h"

#include "components/common/config.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <set>
#include <utility>

namespace sage::planning {

using common::Result;
using common::Status;
using Eigen::Vector3d;
using mapping::VoxelBox;
using mapping::VoxelMap;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kForbidden = 1e7;  // SOP arcs against the coverage order (precedence)

double ms_since(common::Time t0) { return (common::WallClock::steady_now() - t0).milliseconds(); }

// Dijkstra over the zone graph from several sources (zone, initial cost). dist by zone id.
std::vector<double> zone_distances(const std::vector<std::vector<GraphEdge>>& adj,
                                   const std::vector<std::pair<ZoneId, double>>& sources) {
  std::vector<double> dist(adj.size(), kInf);
  using Item = std::pair<double, ZoneId>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> q;
  for (const auto& [z, c] : sources) {
    if (z < adj.size() && c < dist[z]) {
      dist[z] = c;
      q.push({c, z});
    }
  }
  while (!q.empty()) {
    const auto [d, z] = q.top();
    q.pop();
    if (d > dist[z]) continue;
    for (const GraphEdge& e : adj[z]) {
      const double nd = d + e.cost_s;
      if (e.to < adj.size() && nd < dist[e.to]) {
        dist[e.to] = nd;
        q.push({nd, e.to});
      }
    }
  }
  return dist;
}

VoxelBox box_around(const VoxelMap& map, const Vector3d& a, const Vector3d& b, double margin_m) {
  VoxelBox box;
  const Vector3d m = Vector3d::Constant(margin_m);
  box.expand(map.voxel_of(a.cwiseMin(b) - m));
  box.expand(map.voxel_of(a.cwiseMax(b) + m));
  box.min = box.min.cwiseMax(Eigen::Vector3i::Zero());
  box.max = box.max.cwiseMin(map.dims() - Eigen::Vector3i::Ones());
  return box;
}

bool crosses_unknown(const VoxelMap& map, const std::vector<Vector3d>& path) {
  for (size_t i = 1; i < path.size(); ++i) {
    for (const auto& v : traverse_segment(map, path[i - 1], path[i])) {
      if (map.is_in_box(v) && map.state(v) == mapping::VoxelState::kUnknown) return true;
    }
  }
  return false;
}

}  // namespace

std::string_view to_string(CycleOutcome o) {
  switch (o) {
    case CycleOutcome::kGoal:
      return "goal";
    case CycleOutcome::kFinished:
      return "finished";
    case CycleOutcome::kNoReachableGoal:
      return "no reachable goal";
  }
  return "?";
}

void declare_config(ExplorationManagerConfig& c, common::ConfigDeclarer& d) {
  d.name("ExplorationManagerConfig");
  d.nested("frontier", c.frontier);
  d.nested("decomposition", c.decomposition);
  d.nested("graph", c.graph);
  d.nested("cost", c.cost);
  d.nested("atsp", c.atsp);
  d.nested("sop", c.sop);
  d.nested("local_astar", c.local_astar);
  d.nested("goal_astar", c.goal_astar);
  d.field("goal_clearance_m", c.goal_clearance_m, "m").at_least(0.0);
  d.field("goal_min_height_m", c.goal_min_height_m, "m").at_least(0.0);
  d.field("goal_ceiling_margin_m", c.goal_ceiling_margin_m, "m").at_least(0.0);
  d.field("unknown_penalty", c.unknown_penalty).at_least(1.0);
  d.field("robot_unknown_offset_s", c.robot_unknown_offset_s, "s").at_least(0.0);
  d.field("unreachable_offset_s", c.unreachable_offset_s, "s").at_least(0.0);
  d.field("far_pair_distance_m", c.far_pair_distance_m, "m").greater_than(0.0);
  d.field("sop_max_frontiers", c.sop_max_frontiers).in_range(1, 64);
  d.field("sop_coverage_nodes", c.sop_coverage_nodes).in_range(1, 16);
  d.field("refine_max_frontiers", c.refine_max_frontiers).in_range(1, 32);
  d.field("refine_distance_m", c.refine_distance_m, "m").at_least(0.0);
  d.field("refine_min_frontiers", c.refine_min_frontiers).in_range(1, 32);
  d.field("robot_zone_searches", c.robot_zone_searches).in_range(1, 100);
}

ExplorationManager::ExplorationManager(const ExplorationManagerConfig& config, FrontierMap f,
                                       SpaceDecomposition d, ConnectivityGraph g, AtspSolver atsp,
                                       SopSolver sop, PathCostModel cost, VoxelAstar local,
                                       VoxelAstar goal, const common::Clock& clock)
    : config_(config),
      frontiers_(std::move(f)),
      decomposition_(std::move(d)),
      graph_(std::move(g)),
      atsp_(std::move(atsp)),
      sop_(std::move(sop)),
      cost_(cost),
      local_astar_(std::move(local)),
      goal_astar_(std::move(goal)),
      clock_(&clock) {}

Result<ExplorationManager> ExplorationManager::create(const ExplorationManagerConfig& config,
                                                      const VoxelMap& layout,
                                                      const common::Clock& clock) {
  if (common::Status s = common::validate(config); !s.ok()) {
    return common::Error{"exploration manager config: " + s.error().message};
  }
  auto d = SpaceDecomposition::create(config.decomposition, layout);
  if (!d.ok()) return d.error();
  // FALCON skips frontier voxels near cell-layer boundaries: with a 3-D decomposition the
  // boundaries come from it (unless configured explicitly).
  FrontierConfig fc = config.frontier;
  if (!config.decomposition.two_d && fc.layer_boundaries_m.empty()) {
    std::set<double> z;
    for (const Cell& c : d->cells()) {
      if (c.layer > 0) z.insert(layout.origin_m().z() + c.box.min.z() * layout.resolution_m());
    }
    fc.layer_boundaries_m.assign(z.begin(), z.end());
  }
  auto f = FrontierMap::create(fc, layout);
  if (!f.ok()) return f.error();
  auto g = ConnectivityGraph::create(config.graph);
  if (!g.ok()) return g.error();
  auto atsp = AtspSolver::create(config.atsp);
  if (!atsp.ok()) return atsp.error();
  auto sop = SopSolver::create(config.sop);
  if (!sop.ok()) return sop.error();
  auto cost = PathCostModel::create(config.cost);
  if (!cost.ok()) return cost.error();
  auto local = VoxelAstar::create(config.local_astar, &clock);
  if (!local.ok()) return local.error();
  auto goal = VoxelAstar::create(config.goal_astar, &clock);
  if (!goal.ok()) return goal.error();
  return ExplorationManager(config, std::move(*f), std::move(*d), std::move(*g), std::move(*atsp),
                            std::move(*sop), *cost, std::move(*local), std::move(*goal), clock);
}

Result<MapUpdateReport> ExplorationManager::update_map(VoxelMap& map) {
  MapUpdateReport rep;
  const VoxelBox box = map.accumulated_update_box();
  auto t = common::WallClock::steady_now();
  map.update_esdf();
  rep.timings.push_back({"esdf", ms_since(t)});
  if (initialised_ && box.empty()) {
    rep.empty_box = true;
    return rep;
  }
  t = common::WallClock::steady_now();
  auto fr = initialised_ ? frontiers_.update(map, box) : frontiers_.rebuild(map);
  if (!fr.ok()) return fr.error();
  rep.frontiers = *fr;
  rep.timings.push_back({"frontiers", ms_since(t)});
  t = common::WallClock::steady_now();
  auto cells = initialised_ ? decomposition_.update(map, box) : decomposition_.rebuild(map);
  if (!cells.ok()) return cells.error();
  rep.updated_cells = static_cast<int>(cells->size());
  rep.timings.push_back({"decomposition", ms_since(t)});
  t = common::WallClock::steady_now();
  if (auto g = graph_.update(map, decomposition_, *cells); !g.ok()) return g.error();
  rep.timings.push_back({"graph", ms_since(t)});
  map.clear_accumulated_update_box();
  initialised_ = true;
  return rep;
}

void ExplorationManager::clear_blacklist() { blacklist_.clear(); }

void ExplorationManager::blacklist(FrontierId id) {
  if (const Frontier* f = frontiers_.find(id)) blacklist_[id] = f->last_changed_update;
}

bool ExplorationManager::is_blacklisted(const Frontier& f) const {
  auto it = blacklist_.find(f.id);
  return it != blacklist_.end() && it->second == f.last_changed_update;
}

// ---------------------------------------------------------------------------------------------
// One cycle.

struct ExplorationManager::Cycle {
  ExplorationManager& m;
  const VoxelMap& map;
  const RobotState& robot;
  CostPolicy& policy;
  CycleResult& out;
  double v_max = 2.0;

  double straight_time(const Vector3d& a, const Vector3d& b, std::optional<double> yaw_a,
                       std::optional<double> yaw_b, std::optional<Vector3d> v0 = {}) const {
    PathCostOptions o;
    o.start_velocity_m_s = v0;
    if (yaw_a && yaw_b) {
      o.start_yaw_rad = yaw_a;
      o.end_yaw_rad = yaw_b;
    }
    auto c = m.cost_.evaluate({a, b}, o);
    return c.ok() ? c->total_s : kInf;
  }

  double path_time(const std::vector<Vector3d>& path, std::optional<double> yaw_a,
                   std::optional<double> yaw_b, std::optional<Vector3d> v0 = {}) const {
    PathCostOptions o;
    o.start_velocity_m_s = v0;
    if (yaw_a && yaw_b) {
      o.start_yaw_rad = yaw_a;
      o.end_yaw_rad = yaw_b;
    }
    auto c = m.cost_.evaluate(path, o);
    return c.ok() ? c->total_s : kInf;
  }

  // Straight segment when clear, else a bounded local A*; nullopt when neither finds a way.
  std::optional<std::vector<Vector3d>> local_path(const Vector3d& a, const Vector3d& b,
                                                  Traversable mode,
                                                  std::optional<VoxelBox> bounds = {}) {
    AstarRequest rq;
    rq.start_m = a;
    rq.goal_m = b;
    rq.mode = mode;
    rq.bounds = bounds ? bounds : std::optional<VoxelBox>(box_around(map, a, b, 1.5));
    if (segment_is_clear(map, a, b, rq)) return std::vector<Vector3d>{a, b};
    ++out.searches;
    auto r = m.local_astar_.search(map, rq);
    if (!r.ok() || !r->found()) return std::nullopt;
    return shorten_path(map, r->path, rq);
  }

  double unreachable(const Vector3d& a, const Vector3d& b) const {
    return m.config_.unreachable_offset_s + (a - b).norm() / v_max;
  }
};

Result<CycleResult> ExplorationManager::plan(const VoxelMap& map, const RobotState& robot,
                                             CostPolicy& policy) {
  CycleResult out;
  if (!robot.position_m.allFinite() || !robot.velocity_m_s.allFinite() ||
      !std::isfinite(robot.yaw_rad)) {
    return common::Error{"plan: non-finite robot state"};
  }
  if (!initialised_) return common::Error{"plan: update_map() has not run yet"};
  if (!map.is_in_box(robot.position_m)) {
    return common::Error{"plan: the robot is outside the task box"};
  }
  Cycle cy{*this, map, robot, policy, out, config_.cost.v_max_m_s};
  const auto& cfg = config_;
  const double v = cfg.cost.v_max_m_s;

  // ---- 1. activation
  auto t = common::WallClock::steady_now();
  std::vector<const Frontier*> valid;
  std::vector<ViewpointRef> refs;
  for (const Frontier* f : frontiers_.frontiers()) {
    if (f->viewpoints.empty() || is_blacklisted(*f)) continue;
    valid.push_back(f);
    const Viewpoint* best = frontiers_.best_viewpoint(*f, robot.position_m);
    refs.push_back(
        {static_cast<uint64_t>(f->id), best ? best->position_m : f->viewpoints.front().position_m});
  }
  out.frontier_count = static_cast<int>(valid.size());
  if (valid.empty()) {
    if (frontiers_.frontiers().empty()) {
      out.outcome = CycleOutcome::kFinished;
      out.message = "no frontier left";
    } else {
      out.outcome = CycleOutcome::kNoReachableGoal;
      out.unplannable_frontiers = static_cast<int>(frontiers_.frontiers().size());
      out.message = std::to_string(out.unplannable_frontiers) +
                    " frontiers, none with a usable viewpoint (dormant or blacklisted)";
    }
    return out;
  }
  auto act = decomposition_.activate(map, refs, graph_.holes());
  if (!act.ok()) return act.error();
  std::map<FrontierId, ZoneId> owner;  // frontier -> first free zone it was assigned to
  for (size_t i = 0; i < refs.size(); ++i) {
    if (!act->assignments[i].empty()) {
      owner[static_cast<FrontierId>(refs[i].frontier_id)] = act->assignments[i].front();
    }
  }
  out.timings.push_back({"activation", ms_since(t)});

  // ---- 2. coverage path
  t = common::WallClock::steady_now();
  const auto& adj = graph_.adjacency();
  std::vector<CoverageNode> nodes{{CoverageNode::Kind::kRobot, 0, robot.position_m}};
  std::vector<double> offset{0.0};  // straight-line time centre -> active centre
  for (const Cell& cell : decomposition_.cells()) {
    for (const Zone& z : cell.zones) {
      if (!z.active) continue;
      const bool free = z.kind == ZoneKind::kFree;
      nodes.push_back({free ? CoverageNode::Kind::kFreeZone : CoverageNode::Kind::kUnknownZone,
                       z.id, free ? z.active_centre_m : z.centre_m});
      offset.push_back(free ? (z.active_centre_m - z.centre_m).norm() / v : 0.0);
    }
  }
  out.active_zones = static_cast<int>(nodes.size()) - 1;
  // Robot -> graph: free zones of the robot's cell and its neighbours, nearest first.
  std::vector<std::pair<ZoneId, double>> robot_sources;
  if (auto rc = decomposition_.cell_of(robot.position_m)) {
    std::vector<const Zone*> cand;
    std::vector<CellId> cells{*rc};
    for (CellId n : decomposition_.cell(*rc).neighbours) cells.push_back(n);
    for (CellId c : cells) {
      for (const Zone& z : decomposition_.cell(c).zones) {
        if (z.kind == ZoneKind::kFree) cand.push_back(&z);
      }
    }
    std::stable_sort(cand.begin(), cand.end(), [&](const Zone* a, const Zone* b) {
      return (a->centre_m - robot.position_m).squaredNorm() <
             (b->centre_m - robot.position_m).squaredNorm();
    });
    if (cand.size() > static_cast<size_t>(cfg.robot_zone_searches)) {
      cand.resize(static_cast<size_t>(cfg.robot_zone_searches));
    }
    for (const Zone* z : cand) {
      VoxelBox b = decomposition_.cell(*rc).box;
      b.expand(decomposition_.cell(z->cell).box);
      if (auto p = cy.local_path(robot.position_m, z->centre_m, Traversable::kFree, b)) {
        robot_sources.push_back({z->id, cy.path_time(*p, {}, {}, robot.velocity_m_s)});
      }
    }
  }
  const std::vector<double> robot_dist = zone_distances(adj, robot_sources);
  const int N = static_cast<int>(nodes.size());
  std::vector<std::vector<double>> node_dist(static_cast<size_t>(N));
  for (int i = 1; i < N; ++i) {
    node_dist[static_cast<size_t>(i)] =
        zone_distances(adj, {{nodes[static_cast<size_t>(i)].zone, 0.0}});
  }
  CostMatrix geo(N, 0.0);
  for (int i = 0; i < N; ++i) {
    const auto& a = nodes[static_cast<size_t>(i)];
    for (int j = 1; j < N; ++j) {
      if (i == j) continue;
      const auto& b = nodes[static_cast<size_t>(j)];
      const bool unknown_b = b.kind == CoverageNode::Kind::kUnknownZone;
      double c;
      if (i == 0) {
        if (unknown_b) {
          c = (cfg.robot_unknown_offset_s + (a.position_m - b.position_m).norm() / v) *
              cfg.unknown_penalty;
        } else {
          const double d = robot_dist[b.zone];
          c = std::isfinite(d) ? d + offset[static_cast<size_t>(j)]
                               : cy.unreachable(a.position_m, b.position_m);
        }
      } else {
        const double d = node_dist[static_cast<size_t>(i)][b.zone];
        c = std::isfinite(d) ? d + offset[static_cast<size_t>(i)] + offset[static_cast<size_t>(j)]
                             : cy.unreachable(a.position_m, b.position_m);
        if (unknown_b || a.kind == CoverageNode::Kind::kUnknownZone) c *= cfg.unknown_penalty;
      }
      geo.set(i, j, c);
    }
  }
  PolicyContext ctx{&map, &frontiers_, &decomposition_, robot.position_m, {}};
  policy.begin_cycle(ctx);
  CostMatrix atsp_cost(N, 0.0);
  for (int i = 0; i < N; ++i) {
    for (int j = 1; j < N; ++j) {
      if (i != j) {
        atsp_cost.set(i, j,
                      policy.coverage_cost(nodes[static_cast<size_t>(i)],
                                           nodes[static_cast<size_t>(j)], geo(i, j)));
      }
    }
  }
  std::vector<int> tour;
  if (N == 1) {  // no active zone (e.g. every viewpoint in cells without a free zone)
    tour = {0};
  } else if (N == 2) {
    tour = {0, 1};
  } else {
    auto r = atsp_.solve(atsp_cost, *clock_, AtspMode::kOpenPath, 0);
    if (!r.ok()) return r.error();
    tour = r->tour;
  }
  for (size_t k = 0; k < tour.size(); ++k) {
    out.coverage_path.push_back(nodes[static_cast<size_t>(tour[k])]);
    out.coverage_arc_geometric_s.push_back(k == 0 ? 0.0 : geo(tour[k - 1], tour[k]));
    out.coverage_arc_cost.push_back(k == 0 ? 0.0 : atsp_cost(tour[k - 1], tour[k]));
  }
  for (const auto& n : out.coverage_path) {
    if (n.kind != CoverageNode::Kind::kRobot) ctx.coverage_path.push_back(n.zone);
  }
  out.timings.push_back({"coverage", ms_since(t)});

  // ---- 3. local path
  t = common::WallClock::steady_now();
  std::map<ZoneId, std::vector<FrontierId>> zone_frontiers;
  for (const auto& [fid, z] : owner) zone_frontiers[z].push_back(fid);
  // Frontiers whose viewpoint has no free zone (narrow spaces: no sample with the clearance)
  // still need visiting: they join the local path of the cell their viewpoint is in.
  std::map<CellId, std::vector<FrontierId>> unassigned;
  for (size_t i = 0; i < refs.size(); ++i) {
    if (!act->assignments[i].empty()) continue;
    if (auto c = decomposition_.cell_of(refs[i].position_m)) {
      unassigned[*c].push_back(static_cast<FrontierId>(refs[i].frontier_id));
    }
  }
  std::set<FrontierId> chosen_set;
  std::vector<const Frontier*> local;
  auto add_zone = [&](ZoneId z) {
    auto it = zone_frontiers.find(z);
    if (it == zone_frontiers.end()) return;
    for (FrontierId id : it->second) {
      if (chosen_set.insert(id).second) local.push_back(frontiers_.find(id));
    }
  };
  auto add_cell = [&](CellId c) {
    for (const Zone& z : decomposition_.cell(c).zones) {
      if (z.kind == ZoneKind::kFree) add_zone(z.id);
    }
    if (auto it = unassigned.find(c); it != unassigned.end()) {
      for (FrontierId id : it->second) {
        if (chosen_set.insert(id).second) local.push_back(frontiers_.find(id));
      }
    }
  };
  const bool has_c1 = out.coverage_path.size() >= 2;
  const CoverageNode c1 = has_c1 ? out.coverage_path[1] : CoverageNode{};
  if (has_c1 && c1.kind == CoverageNode::Kind::kUnknownZone) {
    add_cell(cell_of_zone(c1.zone));
  } else if (has_c1) {
    add_zone(c1.zone);
  }
  if (auto rc = decomposition_.cell_of(robot.position_m)) add_cell(*rc);
  for (size_t k = 2; local.empty() && k < out.coverage_path.size(); ++k) {
    add_zone(out.coverage_path[k].zone);
  }
  if (local.empty()) local = valid;  // nothing owned along the path: every frontier
  auto vp_of = [&](const Frontier* f) {
    const Viewpoint* b = frontiers_.best_viewpoint(*f, robot.position_m);
    return b ? *b : f->viewpoints.front();
  };
  std::stable_sort(local.begin(), local.end(), [&](const Frontier* a, const Frontier* b) {
    return (vp_of(a).position_m - robot.position_m).squaredNorm() <
           (vp_of(b).position_m - robot.position_m).squaredNorm();
  });
  if (local.size() > static_cast<size_t>(cfg.sop_max_frontiers)) {
    local.resize(static_cast<size_t>(cfg.sop_max_frontiers));
  }
  const std::vector<ExtraViewpoint> extras = policy.extra_viewpoints(ctx);
  std::vector<LocalNode> ln{
      {LocalNode::Kind::kRobot, kNoFrontier, -1, 0, robot.position_m, robot.yaw_rad}};
  for (const Frontier* f : local) {
    const Viewpoint vp = vp_of(f);
    auto it = owner.find(f->id);
    ln.push_back({LocalNode::Kind::kFrontier, f->id, -1, it == owner.end() ? 0 : it->second,
                  vp.position_m, vp.yaw_rad});
  }
  for (size_t e = 0; e < extras.size(); ++e) {
    const auto z = decomposition_.zone_of(extras[e].position_m);
    ln.push_back({LocalNode::Kind::kExtra, kNoFrontier, static_cast<int>(e), z ? *z : 0,
                  extras[e].position_m, extras[e].yaw_rad});
  }
  const int first_cov = static_cast<int>(ln.size());
  const int K = std::min<int>(cfg.sop_coverage_nodes, static_cast<int>(tour.size()) - 1);
  for (int k = 1; k <= K; ++k) {
    const auto& cn = out.coverage_path[static_cast<size_t>(k)];
    ln.push_back({LocalNode::Kind::kCoverage, kNoFrontier, -1, cn.zone, cn.position_m, 0.0});
  }
  if (K == 0) ln.push_back({LocalNode::Kind::kEnd, kNoFrontier, -1, 0, robot.position_m, 0.0});
  const int n = static_cast<int>(ln.size());
  // Graph distance from a viewpoint (through its owning zone) to coverage node k (1-based).
  auto vp_to_cov = [&](const LocalNode& a, int k) {
    const int node = tour[static_cast<size_t>(k)];
    const auto& dist = node_dist[static_cast<size_t>(node)];
    const Zone* oz = decomposition_.zone(a.zone);
    const auto& target = nodes[static_cast<size_t>(node)];
    if (oz == nullptr || oz->kind != ZoneKind::kFree || !std::isfinite(dist[a.zone])) {
      return cy.unreachable(a.position_m, target.position_m);
    }
    double c =
        (a.position_m - oz->centre_m).norm() / v + dist[a.zone] + offset[static_cast<size_t>(node)];
    if (target.kind == CoverageNode::Kind::kUnknownZone) c *= cfg.unknown_penalty;
    return c;
  };
  CostMatrix sop_geo(n, 0.0);
  for (int i = 0; i < n; ++i) {
    const LocalNode& a = ln[static_cast<size_t>(i)];
    for (int j = 1; j < n; ++j) {
      if (i == j) continue;
      const LocalNode& b = ln[static_cast<size_t>(j)];
      double c;
      const bool a_cov = a.kind == LocalNode::Kind::kCoverage;
      const bool b_cov = b.kind == LocalNode::Kind::kCoverage;
      if (a.kind == LocalNode::Kind::kEnd || b.kind == LocalNode::Kind::kEnd) {
        c = 0.0;
      } else if (a_cov && b_cov) {
        const int ka = i - first_cov + 1, kb = j - first_cov + 1;
        if (kb < ka) {
          c = kForbidden;
        } else {
          double sum = 0.0;
          for (int k = ka; k < kb; ++k) {
            sum += geo(tour[static_cast<size_t>(k)], tour[static_cast<size_t>(k + 1)]);
          }
          c = std::min(sum, geo(tour[static_cast<size_t>(ka)], tour[static_cast<size_t>(kb)]));
        }
      } else if (b_cov) {
        c = i == 0 ? geo(0, tour[static_cast<size_t>(j - first_cov + 1)])
                   : vp_to_cov(a, j - first_cov + 1);
      } else if (a_cov) {
        c = vp_to_cov(b, i - first_cov + 1);
      } else if ((a.position_m - b.position_m).norm() > cfg.far_pair_distance_m) {
        c = cy.unreachable(a.position_m, b.position_m);
      } else {
        const bool from_robot = i == 0;
        auto p = cy.local_path(a.position_m, b.position_m,
                               from_robot ? Traversable::kFree : Traversable::kFreeOrUnknown);
        bool penal = false;
        if (!p && from_robot) {  // the robot may have to cross unknown space to get there
          p = cy.local_path(a.position_m, b.position_m, Traversable::kFreeOrUnknown);
          penal = true;
        }
        if (!p) {
          c = cy.unreachable(a.position_m, b.position_m);
        } else {
          c = cy.path_time(*p, a.yaw_rad, b.yaw_rad,
                           from_robot ? std::optional<Vector3d>(robot.velocity_m_s) : std::nullopt);
          if (penal || (!from_robot && crosses_unknown(map, *p))) c *= cfg.unknown_penalty;
        }
      }
      sop_geo.set(i, j, c);
    }
  }
  SopProblem sp{CostMatrix(n, 0.0), {}};
  for (int i = 0; i < n; ++i) {
    for (int j = 1; j < n; ++j) {
      if (i == j) continue;
      double g = sop_geo(i, j);
      if (g < kForbidden) {
        g = policy.local_cost(ln[static_cast<size_t>(i)], ln[static_cast<size_t>(j)], g);
      }
      sp.cost.set(i, j, g);
    }
  }
  for (int k = first_cov; k + 1 < n; ++k) sp.precedences.push_back({k, k + 1});
  // The frontiers the first coverage node stands for are visited before it.
  for (int j = 1; j < first_cov; ++j) {
    const LocalNode& a = ln[static_cast<size_t>(j)];
    const bool in_c1 =
        a.kind == LocalNode::Kind::kFrontier && owner.count(a.frontier) &&
        (c1.kind == CoverageNode::Kind::kUnknownZone ? cell_of_zone(a.zone) == cell_of_zone(c1.zone)
                                                     : a.zone == c1.zone);
    if (has_c1 && in_c1 && first_cov + 1 < n) sp.precedences.push_back({j, first_cov});
  }
  // Extra viewpoints the policy wants first precede every other node (frontiers, the other
  // extras, the coverage nodes, the free end); among themselves the costs decide.
  std::vector<char> first(static_cast<size_t>(n), 0);
  for (int j = 1; j < first_cov; ++j) {
    const LocalNode& a = ln[static_cast<size_t>(j)];
    first[static_cast<size_t>(j)] = a.kind == LocalNode::Kind::kExtra && policy.visit_first(a);
  }
  for (int j = 1; j < first_cov; ++j) {
    if (!first[static_cast<size_t>(j)]) continue;
    for (int k = 1; k < n; ++k) {
      if (!first[static_cast<size_t>(k)]) sp.precedences.push_back({j, k});
    }
  }
  std::vector<int> order;
  if (n == 2) {
    order = {0, 1};
  } else {
    auto r = sop_.solve(sp, *clock_);
    if (!r.ok()) return r.error();
    order = r->order;
  }
  for (size_t k = 0; k < order.size(); ++k) {
    out.local_path.push_back(ln[static_cast<size_t>(order[k])]);
    out.local_arc_geometric_s.push_back(k == 0 ? 0.0 : sop_geo(order[k - 1], order[k]));
    out.local_arc_cost.push_back(k == 0 ? 0.0 : sp.cost(order[k - 1], order[k]));
  }
  out.extras = extras;
  for (int j = 1; j < first_cov; ++j) {
    if (ln[static_cast<size_t>(j)].kind != LocalNode::Kind::kExtra) continue;
    out.extra_geometric_s.push_back(sop_geo(0, j));
    out.extra_cost.push_back(sp.cost(0, j));
  }
  std::vector<int> sel;  // local node indices before the first coverage node
  for (size_t k = 1; k < order.size(); ++k) {
    const auto kind = ln[static_cast<size_t>(order[k])].kind;
    if (kind == LocalNode::Kind::kCoverage || kind == LocalNode::Kind::kEnd) break;
    sel.push_back(order[k]);
  }
  if (sel.empty()) {  // straight to a coverage node: take the cheapest-to-reach viewpoint
    int best = -1;
    for (int j = 1; j < first_cov; ++j) {
      if (best < 0 || sop_geo(0, j) < sop_geo(0, best)) best = j;
    }
    if (best > 0) sel.push_back(best);
  }
  for (int i : sel) {
    if (ln[static_cast<size_t>(i)].kind == LocalNode::Kind::kFrontier) {
      out.selected.push_back(ln[static_cast<size_t>(i)].frontier);
    }
  }
  out.timings.push_back({"local", ms_since(t)});

  // ---- 4. refinement (layered DP over the selected nodes' candidate viewpoints)
  t = common::WallClock::steady_now();
  struct Cand {
    Vector3d p;
    double yaw;
  };
  std::vector<std::vector<Cand>> layers;
  std::vector<int> layer_node;
  {
    double dist = 0.0;
    Vector3d prev = robot.position_m;
    for (int i : sel) {
      const LocalNode& a = ln[static_cast<size_t>(i)];
      if (static_cast<int>(layers.size()) >= cfg.refine_max_frontiers) break;
      if (static_cast<int>(layers.size()) >= cfg.refine_min_frontiers &&
          dist > cfg.refine_distance_m) {
        break;
      }
      std::vector<Cand> cands;
      if (a.kind == LocalNode::Kind::kFrontier) {
        for (const Viewpoint& vp : frontiers_.find(a.frontier)->viewpoints) {
          cands.push_back({vp.position_m, vp.yaw_rad});
        }
      } else {
        cands.push_back({a.position_m, a.yaw_rad});
      }
      layers.push_back(std::move(cands));
      layer_node.push_back(i);
      dist += (a.position_m - prev).norm();
      prev = a.position_m;
    }
  }
  // End node: the local-path node after the last refined one (position only).
  std::optional<Vector3d> end_p;
  {
    auto it = std::find(order.begin(), order.end(), layer_node.back());
    if (it != order.end() && it + 1 != order.end() &&
        ln[static_cast<size_t>(*(it + 1))].kind != LocalNode::Kind::kEnd) {
      end_p = ln[static_cast<size_t>(*(it + 1))].position_m;
    }
  }
  std::vector<std::vector<double>> best(layers.size());
  std::vector<std::vector<int>> parent(layers.size());
  for (size_t l = 0; l < layers.size(); ++l) {
    best[l].assign(layers[l].size(), kInf);
    parent[l].assign(layers[l].size(), -1);
    for (size_t k = 0; k < layers[l].size(); ++k) {
      const Cand& c = layers[l][k];
      if (l == 0) {
        best[l][k] =
            cy.straight_time(robot.position_m, c.p, robot.yaw_rad, c.yaw, robot.velocity_m_s);
        continue;
      }
      for (size_t q = 0; q < layers[l - 1].size(); ++q) {
        const Cand& pc = layers[l - 1][q];
        const double val = best[l - 1][q] + cy.straight_time(pc.p, c.p, pc.yaw, c.yaw);
        if (val < best[l][k]) {
          best[l][k] = val;
          parent[l][k] = static_cast<int>(q);
        }
      }
    }
  }
  std::vector<int> pick(layers.size(), 0);
  {
    const size_t L = layers.size() - 1;
    double bv = kInf;
    for (size_t k = 0; k < layers[L].size(); ++k) {
      const double val =
          best[L][k] + (end_p ? cy.straight_time(layers[L][k].p, *end_p, {}, {}) : 0.0);
      if (val < bv) {
        bv = val;
        pick[L] = static_cast<int>(k);
      }
    }
    for (size_t l = L; l > 0; --l) {
      pick[l - 1] = std::max(0, parent[l][static_cast<size_t>(pick[l])]);
    }
  }
  for (size_t l = 0; l < layers.size(); ++l) {
    out.refined_m.push_back(layers[l][static_cast<size_t>(pick[l])].p);
  }
  out.timings.push_back({"refine", ms_since(t)});

  // ---- 5. goal path: refined viewpoint first, then the others of that node, then the next
  // selected nodes; a frontier none of whose viewpoints is reachable is blacklisted.
  t = common::WallClock::steady_now();
  std::vector<int> goal_nodes = sel;
  for (int j = 1; j < first_cov; ++j) {
    if (std::find(goal_nodes.begin(), goal_nodes.end(), j) == goal_nodes.end()) {
      goal_nodes.push_back(j);
    }
  }
  std::stable_sort(goal_nodes.begin() + static_cast<std::ptrdiff_t>(sel.size()), goal_nodes.end(),
                   [&](int a, int b) { return sop_geo(0, a) < sop_geo(0, b); });
  int attempts = 0;
  constexpr int kMaxGoalAttempts = 8;
  for (size_t gi = 0; gi < goal_nodes.size() && attempts < kMaxGoalAttempts; ++gi) {
    const LocalNode& a = ln[static_cast<size_t>(goal_nodes[gi])];
    std::vector<Cand> cands;
    if (gi == 0 && !layers.empty()) cands.push_back(layers[0][static_cast<size_t>(pick[0])]);
    if (a.kind == LocalNode::Kind::kFrontier) {
      for (const Viewpoint& vp : frontiers_.find(a.frontier)->viewpoints) {
        cands.push_back({vp.position_m, vp.yaw_rad});
      }
    } else {
      cands.push_back({a.position_m, a.yaw_rad});
    }
    // Flight band: goals and goal paths stay between box min z + goal_min_height_m and box
    // max z - goal_ceiling_margin_m (the start may be outside it).
    const double band_lo = map.origin_m().z() + cfg.goal_min_height_m;
    const double band_hi =
        map.origin_m().z() + map.dims().z() * map.resolution_m() - cfg.goal_ceiling_margin_m;
    for (auto& c : cands) {
      if (band_lo < band_hi) c.p.z() = std::clamp(c.p.z(), band_lo, band_hi);
    }
    bool reached = false;
    for (size_t k = 0; k < cands.size() && k < 3 && attempts < kMaxGoalAttempts && !reached; ++k) {
      ++attempts;
      if (map.state_at(cands[k].p) != mapping::VoxelState::kFree) continue;
      for (double clearance : {cfg.goal_clearance_m, 0.0}) {
        AstarRequest rq;
        rq.start_m = robot.position_m;
        rq.goal_m = cands[k].p;
        rq.mode = Traversable::kFree;
        if (clearance > 0.0) rq.min_clearance_m = clearance;
        rq.bounds = box_around(map, robot.position_m, cands[k].p, 1e3);  // the whole map
        if (band_lo < band_hi) {
          const Vector3d& r0 = robot.position_m;
          const int z_lo = map.voxel_of(Vector3d(r0.x(), r0.y(), std::min(band_lo, r0.z()))).z();
          const int z_hi = map.voxel_of(Vector3d(r0.x(), r0.y(), std::max(band_hi, r0.z()))).z();
          rq.bounds->min.z() = std::max(rq.bounds->min.z(), z_lo);
          rq.bounds->max.z() = std::min(rq.bounds->max.z(), z_hi);
        }
        ++out.searches;
        auto r = goal_astar_.search(map, rq);
        if (!r.ok()) return r.error();
        if (!r->found()) continue;
        out.path = shorten_path(map, r->path, rq);
        out.goal_m = cands[k].p;
        out.goal_yaw_rad = cands[k].yaw;
        out.goal_frontier = a.frontier;
        if (a.kind == LocalNode::Kind::kExtra && a.extra_index >= 0 &&
            static_cast<size_t>(a.extra_index) < extras.size()) {
          out.goal_tag = extras[static_cast<size_t>(a.extra_index)].tag;
        }
        const auto pos = std::find(order.begin(), order.end(), goal_nodes[gi]);
        out.goal_local_index =
            pos == order.end() ? -1 : static_cast<int>(std::distance(order.begin(), pos));
        out.goal_first_choice = gi == 0 && k == 0;
        out.goal_geometric_s = sop_geo(0, goal_nodes[gi]);
        out.goal_cost = sp.cost(0, goal_nodes[gi]);
        reached = true;
        break;
      }
    }
    if (reached) break;
    if (a.kind == LocalNode::Kind::kFrontier) blacklist(a.frontier);
  }
  out.timings.push_back({"goal", ms_since(t)});
  if (out.path.empty()) {
    out.outcome = CycleOutcome::kNoReachableGoal;
    out.message = "no viewpoint of the selected frontiers is reachable over free space";
    return out;
  }
  out.outcome = CycleOutcome::kGoal;
  return out;
}

}  // namespace sage::planning
