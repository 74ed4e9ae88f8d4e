#include "sim/core/scripted_tour.h"

#include <algorithm>
#include <cmath>
#include <queue>
#include <random>

#include "components/common/config.h"
#include "sim/vehicle/scene_collider.h"

namespace sage::sim {

void declare_config(TourConfig& c, common::ConfigDeclarer& d) {
  d.name("TourConfig");
  d.field("speed_m_s", c.speed_m_s, "m/s").in_range(0.05, 10.0);
  d.field("acceleration_m_s2", c.acceleration_m_s2, "m/s^2").in_range(0.05, 20.0);
  d.field("yaw_rate_deg_s", c.yaw_rate_deg_s, "deg/s").in_range(1.0, 720.0);
  d.field("clearance_m", c.clearance_m, "m").in_range(0.05, 2.0);
  d.field("grid_m", c.grid_m, "m").in_range(0.02, 1.0);
  d.field("flight_height_m", c.flight_height_m, "m").in_range(0.2, 10.0);
}

namespace {

struct Grid {
  double x0 = 0, y0 = 0, res = 0.1, z = 1.2;
  int nx = 0, ny = 0;
  std::vector<uint8_t> free;
  int index(int x, int y) const { return y * nx + x; }
  bool inside(int x, int y) const { return x >= 0 && y >= 0 && x < nx && y < ny; }
  bool is_free(int x, int y) const { return inside(x, y) && free[static_cast<size_t>(index(x, y))]; }
  common::Vec3 center(int x, int y) const {
    return {x0 + (x + 0.5) * res, y0 + (y + 0.5) * res, z};
  }
  std::pair<int, int> cell(const common::Vec3& p) const {
    return {static_cast<int>(std::floor((p.x() - x0) / res)),
            static_cast<int>(std::floor((p.y() - y0) / res))};
  }
};

Grid build_grid(const Scene& scene, const TourConfig& c) {
  SceneCollider collider(scene);
  Grid g;
  g.res = c.grid_m;
  g.z = c.flight_height_m;
  g.x0 = scene.task_box.min.x();
  g.y0 = scene.task_box.min.y();
  g.nx = static_cast<int>(std::ceil((scene.task_box.max.x() - g.x0) / g.res));
  g.ny = static_cast<int>(std::ceil((scene.task_box.max.y() - g.y0) / g.res));
  g.free.assign(static_cast<size_t>(g.nx) * g.ny, 0);
  for (int y = 0; y < g.ny; ++y) {
    for (int x = 0; x < g.nx; ++x) {
      const auto p = g.center(x, y);
      g.free[static_cast<size_t>(g.index(x, y))] =
          scene.room_at(p.head<2>()) != nullptr && collider.distance(p, c.clearance_m + 0.1) > c.clearance_m;
    }
  }
  return g;
}

// Nearest free cell to p by breadth-first search (cells), or nullopt.
std::optional<std::pair<int, int>> nearest_free(const Grid& g, const common::Vec3& p, int max_r) {
  auto [cx, cy] = g.cell(p);
  for (int r = 0; r <= max_r; ++r) {
    std::optional<std::pair<int, int>> best;
    double best_d = 1e18;
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        if (std::max(std::abs(dx), std::abs(dy)) != r || !g.is_free(cx + dx, cy + dy)) continue;
        const double d = dx * dx + dy * dy;
        if (d < best_d) best_d = d, best = std::make_pair(cx + dx, cy + dy);
      }
    }
    if (best) return best;
  }
  return std::nullopt;
}

std::vector<std::pair<int, int>> astar(const Grid& g, std::pair<int, int> a, std::pair<int, int> b) {
  const int n = g.nx * g.ny;
  std::vector<double> cost(static_cast<size_t>(n), 1e18);
  std::vector<int> parent(static_cast<size_t>(n), -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  auto h = [&](int i) { return std::hypot(i % g.nx - b.first, i / g.nx - b.second); };
  const int s = g.index(a.first, a.second), goal = g.index(b.first, b.second);
  cost[static_cast<size_t>(s)] = 0;
  open.push({h(s), s});
  while (!open.empty()) {
    auto [f, i] = open.top();
    open.pop();
    if (i == goal) break;
    if (f - h(i) > cost[static_cast<size_t>(i)] + 1e-9) continue;
    const int x = i % g.nx, y = i / g.nx;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if ((dx == 0 && dy == 0) || !g.is_free(x + dx, y + dy)) continue;
        if (dx != 0 && dy != 0 && (!g.is_free(x + dx, y) || !g.is_free(x, y + dy))) continue;
        const int j = g.index(x + dx, y + dy);
        const double c = cost[static_cast<size_t>(i)] + std::hypot(dx, dy);
        if (c < cost[static_cast<size_t>(j)]) {
          cost[static_cast<size_t>(j)] = c;
          parent[static_cast<size_t>(j)] = i;
          open.push({c + h(j), j});
        }
      }
    }
  }
  std::vector<std::pair<int, int>> path;
  if (parent[static_cast<size_t>(goal)] < 0 && goal != s) return path;
  for (int i = goal; i >= 0; i = parent[static_cast<size_t>(i)]) {
    path.push_back({i % g.nx, i / g.nx});
    if (i == s) break;
  }
  std::reverse(path.begin(), path.end());
  return path;
}

bool line_free(const Grid& g, const common::Vec3& a, const common::Vec3& b) {
  const double len = (b - a).norm();
  const int n = std::max(1, static_cast<int>(std::ceil(len / (0.5 * g.res))));
  for (int k = 0; k <= n; ++k) {
    auto [x, y] = g.cell(a + (b - a) * (static_cast<double>(k) / n));
    if (!g.is_free(x, y)) return false;
  }
  return true;
}

PolySegment rest_to_rest(const common::Vec3& a, const common::Vec3& b, double yaw0, double yaw1,
                         double duration) {
  PolySegment s;
  s.duration_s = duration;
  auto quintic = [duration](double p0, double p1) {
    const double d = p1 - p0, T = duration;
    return std::vector<double>{p0, 0, 0, 10 * d / std::pow(T, 3), -15 * d / std::pow(T, 4),
                               6 * d / std::pow(T, 5)};
  };
  s.cx = quintic(a.x(), b.x());
  s.cy = quintic(a.y(), b.y());
  s.cz = quintic(a.z(), b.z());
  s.cyaw = quintic(yaw0, yaw1);
  return s;
}

}  // namespace

common::Result<std::vector<common::Vec3>> plan_tour(const Scene& scene, const common::Vec3& start,
                                                    uint64_t seed, const TourConfig& c) {
  if (auto s = common::validate(c); !s.ok()) return s.error();
  const Grid g = build_grid(scene, c);
  auto here = nearest_free(g, start, 10);
  if (!here) return common::Error{"scripted tour: no free cell near the start"};
  std::vector<std::pair<int, int>> goals;
  for (const auto& room : scene.rooms) {
    Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
    for (const auto& p : room.floor_polygon) centroid += p;
    centroid /= std::max<size_t>(1, room.floor_polygon.size());
    if (auto cell = nearest_free(g, {centroid.x(), centroid.y(), c.flight_height_m}, 40)) {
      goals.push_back(*cell);
    }
  }
  std::mt19937_64 rng(seed);
  std::shuffle(goals.begin(), goals.end(), rng);
  std::vector<common::Vec3> waypoints{g.center(here->first, here->second)};
  auto cur = *here;
  for (const auto& goal : goals) {
    auto path = astar(g, cur, goal);
    if (path.size() < 2) continue;  // unreachable room (or already there)
    // Greedy line-of-sight shortcutting.
    size_t i = 0;
    while (i + 1 < path.size()) {
      size_t j = path.size() - 1;
      while (j > i + 1 &&
             !line_free(g, g.center(path[i].first, path[i].second), g.center(path[j].first, path[j].second))) {
        --j;
      }
      waypoints.push_back(g.center(path[j].first, path[j].second));
      i = j;
    }
    cur = goal;
  }
  return waypoints;
}

std::vector<PolyTrajectory> tour_trajectories(const std::vector<common::Vec3>& waypoints,
                                              double start_yaw_rad, common::Time t0,
                                              uint32_t first_id, const TourConfig& c) {
  std::vector<PolySegment> segments;
  double yaw = start_yaw_rad;
  const double yaw_rate = c.yaw_rate_deg_s * common::kPi / 180.0;
  for (size_t i = 0; i + 1 < waypoints.size(); ++i) {
    const common::Vec3 &a = waypoints[i], &b = waypoints[i + 1];
    const double len = (b - a).norm();
    if (len < 1e-6) continue;
    const double heading = std::atan2(b.y() - a.y(), b.x() - a.x());
    const double turn = common::wrap_angle(heading - yaw);
    if (std::abs(turn) > 1e-3) {
      // 1.875 |turn| / T is the peak yaw rate of a rest-to-rest quintic.
      segments.push_back(rest_to_rest(a, a, yaw, yaw + turn, std::max(0.2, 1.875 * std::abs(turn) / yaw_rate)));
      yaw += turn;
    }
    const double T = std::max({1.875 * len / c.speed_m_s, std::sqrt(5.7735 * len / c.acceleration_m_s2), 0.2});
    segments.push_back(rest_to_rest(a, b, yaw, yaw, T));
  }
  std::vector<PolyTrajectory> out;
  common::Time t = t0;
  for (size_t i = 0; i < segments.size(); i += PolyTrajectoryLimits::kMaxSegments) {
    PolyTrajectory tr;
    tr.t0 = t;
    tr.id = first_id + static_cast<uint32_t>(out.size());
    for (size_t k = i; k < std::min(segments.size(), i + PolyTrajectoryLimits::kMaxSegments); ++k) {
      tr.segments.push_back(segments[k]);
    }
    t = t + common::Duration::from_seconds(tr.duration_s());
    out.push_back(std::move(tr));
  }
  return out;
}

}  // namespace sage::sim
