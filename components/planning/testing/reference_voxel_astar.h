// Test-only oracle for VoxelAstar (used by planning_search_test and planning_search_bench;
// not part of sage_planning_search): plain Dijkstra over every node of the search box with
// the same grid and traversability rules, written independently (precomputed traversability,
// fresh arrays per call, no heuristic).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <queue>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "components/mapping/voxel_map.h"
#include "components/planning/voxel_astar.h"

namespace sage::planning::testing {

struct OracleResult {
  bool found = false;
  double cost_m = std::numeric_limits<double>::infinity();  // node-centre cost
  std::vector<Eigen::Vector3i> nodes;                       // start node .. goal node
};

// Dijkstra with grid step `s` voxels over request.bounds (or the whole map).
inline OracleResult brute_force_dijkstra(const mapping::VoxelMap& map, const AstarRequest& req,
                                         int s) {
  const Eigen::Vector3i dims = map.dims();
  Eigen::Vector3i lo = Eigen::Vector3i::Zero();
  Eigen::Vector3i hi = dims - Eigen::Vector3i::Ones();
  if (req.bounds) {
    lo = lo.cwiseMax(req.bounds->min);
    hi = hi.cwiseMin(req.bounds->max);
  }
  auto fdiv = [](int a, int b) {
    return static_cast<int>(std::floor(static_cast<double>(a) / static_cast<double>(b)));
  };
  Eigen::Vector3i nlo, nhi;
  for (int a = 0; a < 3; ++a) {
    nlo[a] = fdiv(lo[a], s);
    nhi[a] = fdiv(hi[a], s);
  }
  const Eigen::Vector3i n = nhi - nlo + Eigen::Vector3i::Ones();
  const int total = n.x() * n.y() * n.z();
  auto idx = [&](const Eigen::Vector3i& q) {
    const Eigen::Vector3i l = q - nlo;
    return l.x() + n.x() * (l.y() + n.y() * l.z());
  };
  auto node_at = [&](int i) -> Eigen::Vector3i {
    return Eigen::Vector3i(i % n.x(), (i / n.x()) % n.y(), i / (n.x() * n.y())) + nlo;
  };
  const Eigen::Vector3i vs = map.voxel_of(req.start_m);
  const Eigen::Vector3i vg = map.voxel_of(req.goal_m);
  const Eigen::Vector3i ns(fdiv(vs.x(), s), fdiv(vs.y(), s), fdiv(vs.z(), s));
  const Eigen::Vector3i ng(fdiv(vg.x(), s), fdiv(vg.y(), s), fdiv(vg.z(), s));

  std::vector<char> ok(static_cast<size_t>(total), 0);
  for (int i = 0; i < total; ++i) {
    Eigen::Vector3i c = node_at(i) * s + Eigen::Vector3i::Constant(s / 2);
    for (int a = 0; a < 3; ++a) c[a] = std::clamp(c[a], lo[a], hi[a]);
    bool t = true;
    {
      const mapping::VoxelState st = map.state(c);
      switch (req.mode) {
        case Traversable::kFree:
          t = st == mapping::VoxelState::kFree;
          break;
        case Traversable::kFreeOrUnknown:
          t = st != mapping::VoxelState::kOccupied;
          break;
        case Traversable::kUnknown:
          t = st == mapping::VoxelState::kUnknown;
          break;
      }
    }
    if (t && req.min_clearance_m) {
      t = static_cast<double>(map.esdf_at(c)) >= *req.min_clearance_m;
    }
    ok[static_cast<size_t>(i)] = t ? 1 : 0;
  }
  ok[static_cast<size_t>(idx(ns))] = 1;
  ok[static_cast<size_t>(idx(ng))] = 1;

  const double step_m = s * map.resolution_m();
  std::vector<double> dist(static_cast<size_t>(total), std::numeric_limits<double>::infinity());
  std::vector<int> parent(static_cast<size_t>(total), -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> pq;
  dist[static_cast<size_t>(idx(ns))] = 0.0;
  pq.push({0.0, idx(ns)});
  while (!pq.empty()) {
    const auto [d, u] = pq.top();
    pq.pop();
    if (d > dist[static_cast<size_t>(u)]) continue;
    const Eigen::Vector3i q = node_at(u);
    for (int dz = -1; dz <= 1; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if (dx == 0 && dy == 0 && dz == 0) continue;
          const Eigen::Vector3i r = q + Eigen::Vector3i(dx, dy, dz);
          if ((r.array() < nlo.array()).any() || (r.array() > nhi.array()).any()) continue;
          const int v = idx(r);
          if (!ok[static_cast<size_t>(v)]) continue;
          const double w = step_m * std::sqrt(static_cast<double>(dx * dx + dy * dy + dz * dz));
          if (d + w < dist[static_cast<size_t>(v)]) {
            dist[static_cast<size_t>(v)] = d + w;
            parent[static_cast<size_t>(v)] = u;
            pq.push({d + w, v});
          }
        }
      }
    }
  }
  OracleResult out;
  const int goal = idx(ng);
  if (!std::isfinite(dist[static_cast<size_t>(goal)])) return out;
  out.found = true;
  out.cost_m = dist[static_cast<size_t>(goal)];
  for (int c = goal; c != -1; c = parent[static_cast<size_t>(c)]) out.nodes.push_back(node_at(c));
  std::reverse(out.nodes.begin(), out.nodes.end());
  return out;
}

}  // namespace sage::planning::testing
