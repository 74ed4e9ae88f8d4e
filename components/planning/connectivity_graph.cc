#include "components/planning/connectivity_graph.h"

#include "components/common/config.h"

#include <algorithm>
#include <functional>
#include <limits>
#include <queue>
#include <string>
#include <utility>

namespace sage::planning {

using common::Error;
using common::Result;
using Eigen::Vector3d;
using Eigen::Vector3i;
using mapping::VoxelBox;
using mapping::VoxelMap;

std::string_view to_string(EdgeKind k) {
  switch (k) {
    case EdgeKind::kPortal:
      return "PORTAL";
    case EdgeKind::kFree:
      return "FREE";
    case EdgeKind::kUnknown:
      return "UNKNOWN";
  }
  return "?";
}

void declare_config(ConnectivityGraphConfig& c, common::ConfigDeclarer& d) {
  d.name("ConnectivityGraphConfig");
  d.field("max_edge_cost_s", c.max_edge_cost_s, "s").greater_than(0.0);
  d.field("shorten_paths", c.shorten_paths);
  d.nested("astar", c.astar);
  d.nested("cost", c.cost);
}

std::optional<GraphPath> shortest_zone_path(const std::vector<std::vector<GraphEdge>>& adj,
                                            ZoneId from, ZoneId to,
                                            const std::vector<Vector3d>* centres,
                                            double v_max_m_s) {
  const size_t n = adj.size();
  if (from >= n || to >= n) return std::nullopt;
  if (from == to) return GraphPath{0.0, {from}};
  const bool use_h = centres != nullptr && v_max_m_s > 0.0 && centres->size() >= n;
  const auto h = [&](ZoneId z) {
    return use_h ? ((*centres)[z] - (*centres)[to]).norm() / v_max_m_s : 0.0;
  };
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  std::vector<ZoneId> parent(n, std::numeric_limits<ZoneId>::max());
  std::vector<uint8_t> closed(n, 0);
  // (f, id): smallest f first, then smallest id.
  using Item = std::pair<double, ZoneId>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  dist[from] = 0.0;
  open.push({h(from), from});
  while (!open.empty()) {
    const ZoneId u = open.top().second;
    open.pop();
    if (closed[u]) continue;
    closed[u] = 1;
    if (u == to) break;
    for (const GraphEdge& e : adj[u]) {
      if (e.to >= n || closed[e.to]) continue;
      const double nd = dist[u] + e.cost_s;
      if (nd < dist[e.to]) {
        dist[e.to] = nd;
        parent[e.to] = u;
        open.push({nd + h(e.to), e.to});
      }
    }
  }
  if (!closed[to]) return std::nullopt;
  GraphPath p;
  p.cost_s = dist[to];
  for (ZoneId z = to; z != from; z = parent[z]) p.zones.push_back(z);
  p.zones.push_back(from);
  std::reverse(p.zones.begin(), p.zones.end());
  return p;
}

Result<ConnectivityGraph> ConnectivityGraph::create(const ConnectivityGraphConfig& config) {
  if (common::Status s = common::validate(config); !s.ok()) {
    return Error{"ConnectivityGraphConfig: " + s.error().message};
  }
  Result<VoxelAstar> astar = VoxelAstar::create(config.astar);
  if (!astar.ok()) return Error{"ConnectivityGraphConfig.astar: " + astar.error().message};
  Result<PathCostModel> cost = PathCostModel::create(config.cost);
  if (!cost.ok()) return cost.error();
  return ConnectivityGraph(config, std::move(astar).value(), cost.value());
}

const std::vector<GraphEdge>& ConnectivityGraph::edges(ZoneId zone) const {
  static const std::vector<GraphEdge> kNone;
  return zone < adj_.size() ? adj_[zone] : kNone;
}

size_t ConnectivityGraph::edge_count() const {
  size_t n = 0;
  for (const auto& a : adj_) n += a.size();
  return n / 2;
}

std::optional<GraphPath> ConnectivityGraph::shortest_path(ZoneId from, ZoneId to) const {
  if (from >= present_.size() || to >= present_.size() || !present_[from] || !present_[to]) {
    return std::nullopt;
  }
  return shortest_zone_path(adj_, from, to, &centres_, config_.cost.v_max_m_s);
}

std::optional<double> ConnectivityGraph::cost(ZoneId from, ZoneId to) const {
  const std::optional<GraphPath> p = shortest_path(from, to);
  if (!p) return std::nullopt;
  return p->cost_s;
}

Result<std::vector<std::optional<double>>> ConnectivityGraph::edge_costs(
    const VoxelMap& map, const Zone& from, const std::vector<const Zone*>& to, Traversable mode,
    const VoxelBox& bounds, GraphUpdateStats& stats) {
  std::vector<std::optional<double>> out(to.size());
  if (to.empty()) return out;
  MultiGoalRequest req;
  req.start_m = from.centre_m;
  req.mode = mode;
  req.bounds = bounds;
  for (const Zone* z : to) req.goals_m.push_back(z->centre_m);
  Result<MultiGoalResult> r = astar_.search_many(map, req);
  if (!r.ok()) return r.error();
  stats.searches += r->searches;
  stats.expansions += r->expansions;
  stats.reach_visits += r->reach_visits;
  stats.pairs += static_cast<int>(to.size());
  for (size_t i = 0; i < to.size(); ++i) {
    const AstarResult& a = r->results[i];
    if (!a.found()) continue;
    Result<PathCost> c = cost_.evaluate(
        config_.shorten_paths ? shorten_path(map, a.path, req.request_for(i)) : a.path);
    if (!c.ok()) return c.error();
    if (c->total_s <= config_.max_edge_cost_s) out[i] = c->total_s;
  }
  return out;
}

Result<GraphUpdateStats> ConnectivityGraph::update(const VoxelMap& map,
                                                   const SpaceDecomposition& dec,
                                                   const std::vector<CellId>& updated_cells) {
  const size_t ncells = dec.cells().size();
  const size_t nzones = ncells * kZoneIdsPerCell;
  if (adj_.empty()) {
    adj_.assign(nzones, {});
    centres_.assign(nzones, Vector3d::Zero());
    present_.assign(nzones, 0);
  } else if (adj_.size() != nzones) {
    return Error{"ConnectivityGraph: the decomposition has " + std::to_string(ncells) +
                 " cells, the graph was built for " +
                 std::to_string(adj_.size() / kZoneIdsPerCell) + "; create a new graph"};
  }
  std::vector<CellId> cells = updated_cells;
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  for (CellId c : cells) {
    if (c >= ncells)
      return Error{"ConnectivityGraph: cell id " + std::to_string(c) + " out of range"};
  }
  std::vector<uint8_t> updated(ncells, 0);
  for (CellId c : cells) updated[c] = 1;

  // Node data of every zone (cheap; keeps nodes consistent with the decomposition).
  for (ZoneId id = 0; id < nzones; ++id) {
    const Zone* z = dec.zone(id);
    present_[id] = z != nullptr;
    centres_[id] = z ? z->centre_m : Vector3d::Zero();
  }
  // Drop edges touching updated cells.
  std::vector<ZoneId> touched;  // adjacency lists to re-sort
  for (CellId c : cells) {
    for (uint32_t i = 0; i < kZoneIdsPerCell; ++i) adj_[c * kZoneIdsPerCell + i].clear();
    for (CellId nb : dec.cell(c).neighbours) {
      if (updated[nb]) continue;
      for (uint32_t i = 0; i < kZoneIdsPerCell; ++i) {
        auto& list = adj_[nb * kZoneIdsPerCell + i];
        std::erase_if(list, [c](const GraphEdge& e) { return cell_of_zone(e.to) == c; });
      }
    }
  }

  GraphUpdateStats stats;
  stats.cells = static_cast<int>(cells.size());
  const auto add_edge = [&](ZoneId a, ZoneId b, EdgeKind k, double cost_s) {
    adj_[a].push_back({b, k, cost_s});
    adj_[b].push_back({a, k, cost_s});
    touched.push_back(a);
    touched.push_back(b);
    ++stats.edges_added;
  };
  for (CellId c : cells) {
    const Cell& cell = dec.cell(c);
    // PORTAL edges inside the cell: one search per free zone to all unknown zones.
    std::vector<const Zone*> targets;
    for (size_t ui = static_cast<size_t>(cell.free_zone_count); ui < cell.zones.size(); ++ui) {
      targets.push_back(&cell.zones[ui]);
    }
    for (int fi = 0; fi < cell.free_zone_count && !targets.empty(); ++fi) {
      const Zone& f = cell.zones[static_cast<size_t>(fi)];
      Result<std::vector<std::optional<double>>> e =
          edge_costs(map, f, targets, Traversable::kFreeOrUnknown, cell.box, stats);
      if (!e.ok()) return e.error();
      for (size_t i = 0; i < targets.size(); ++i) {
        if (e.value()[i]) add_edge(f.id, targets[i]->id, EdgeKind::kPortal, *e.value()[i]);
      }
    }
    // FREE / UNKNOWN edges with neighbours (each pair of cells once): one search per zone of
    // the lower cell to all zones of the same kind in the higher cell.
    for (CellId nb : cell.neighbours) {
      if (updated[nb] && nb < c) continue;
      const Cell& other = dec.cell(nb);
      VoxelBox box = cell.box;
      box.expand(other.box);
      const Cell& lo = c < nb ? cell : other;  // search from the smaller zone id
      const Cell& hi = c < nb ? other : cell;
      for (const Zone& a : lo.zones) {
        targets.clear();
        for (const Zone& b : hi.zones) {
          if (b.kind == a.kind) targets.push_back(&b);
        }
        if (targets.empty()) continue;
        const bool free = a.kind == ZoneKind::kFree;
        Result<std::vector<std::optional<double>>> e = edge_costs(
            map, a, targets, free ? Traversable::kFree : Traversable::kUnknown, box, stats);
        if (!e.ok()) return e.error();
        for (size_t i = 0; i < targets.size(); ++i) {
          if (e.value()[i]) {
            add_edge(a.id, targets[i]->id, free ? EdgeKind::kFree : EdgeKind::kUnknown,
                     *e.value()[i]);
          }
        }
      }
    }
  }
  std::sort(touched.begin(), touched.end());
  touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
  for (ZoneId z : touched) {
    std::sort(adj_[z].begin(), adj_[z].end(),
              [](const GraphEdge& a, const GraphEdge& b) { return a.to < b.to; });
  }
  recompute_components(dec);
  return stats;
}

void ConnectivityGraph::recompute_components(const SpaceDecomposition& dec) {
  holes_.clear();
  components_.clear();
  std::vector<uint8_t> seen(adj_.size(), 0);
  std::vector<ZoneId> stack;
  for (ZoneId s = 0; s < adj_.size(); ++s) {
    if (!present_[s] || seen[s]) continue;
    std::vector<ZoneId> comp;
    bool all_unknown = true;
    stack.assign(1, s);
    seen[s] = 1;
    while (!stack.empty()) {
      const ZoneId u = stack.back();
      stack.pop_back();
      comp.push_back(u);
      const Zone* z = dec.zone(u);
      if (z == nullptr || z->kind != ZoneKind::kUnknown) all_unknown = false;
      for (const GraphEdge& e : adj_[u]) {
        if (!seen[e.to]) {
          seen[e.to] = 1;
          stack.push_back(e.to);
        }
      }
    }
    std::sort(comp.begin(), comp.end());
    if (all_unknown) holes_.insert(holes_.end(), comp.begin(), comp.end());
    components_.push_back(std::move(comp));
  }
  std::sort(holes_.begin(), holes_.end());
}

}  // namespace sage::planning
