#include "sim/render/synthetic_scenes.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace sage::sim::render {

namespace {

// Axis-aligned box from its min / max corners.
void add_aabb(TriangleScene* scene, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
              int32_t instance, uint16_t category) {
  scene->add_box((lo + hi) / 2.0, Eigen::Matrix3d::Identity(), (hi - lo) / 2.0, instance, category);
}

Eigen::Matrix3d yaw_pitch_roll(double yaw, double pitch, double roll) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// Wall segment from a to b (along x if horizontal, else along y) at the given line coordinate.
// along_x: the wall runs along x at y = line; else along y at x = line.
void add_wall(TriangleScene* scene, const BoxHouseOptions& o, bool along_x, double line,
              double from, double to, bool door) {
  const double half_t = o.wall_thickness_m / 2.0;
  auto add = [&](double a, double b, double z0, double z1) {
    if (b - a < 1e-6) return;
    if (along_x) {
      add_aabb(scene, {a, line - half_t, z0}, {b, line + half_t, z1}, kStructureInstance,
               kStructureCategory);
    } else {
      add_aabb(scene, {line - half_t, a, z0}, {line + half_t, b, z1}, kStructureInstance,
               kStructureCategory);
    }
  };
  if (!door) {
    add(from, to, 0.0, o.wall_height_m);
    return;
  }
  const double mid = (from + to) / 2.0;
  const double g0 = mid - o.door_width_m / 2.0;
  const double g1 = mid + o.door_width_m / 2.0;
  add(from, g0, 0.0, o.wall_height_m);
  add(g1, to, 0.0, o.wall_height_m);
  add(g0, g1, o.door_height_m, o.wall_height_m);  // lintel
}

}  // namespace

BoxHouse make_box_house(const BoxHouseOptions& o) {
  BoxHouse house;
  TriangleScene& s = house.scene;
  const double sx = o.rooms_x * o.room_size_m;
  const double sy = o.rooms_y * o.room_size_m;
  const double r = o.room_size_m;
  add_aabb(&s, {-0.2, -0.2, -0.1}, {sx + 0.2, sy + 0.2, 0.0}, kStructureInstance,
           kStructureCategory);  // floor
  add_aabb(&s, {-0.2, -0.2, o.wall_height_m}, {sx + 0.2, sy + 0.2, o.wall_height_m + 0.1},
           kStructureInstance, kStructureCategory);  // ceiling
  for (int i = 0; i <= o.rooms_x; ++i) {             // walls along y at x = i * r
    for (int j = 0; j < o.rooms_y; ++j) {
      add_wall(&s, o, false, i * r, j * r, (j + 1) * r, i > 0 && i < o.rooms_x);
    }
  }
  for (int j = 0; j <= o.rooms_y; ++j) {  // walls along x at y = j * r
    for (int i = 0; i < o.rooms_x; ++i) {
      add_wall(&s, o, true, j * r, i * r, (i + 1) * r, j > 0 && j < o.rooms_y);
    }
  }
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int32_t next_instance = 1;
  const double margin = o.wall_thickness_m / 2.0 + 0.05;
  for (int j = 0; j < o.rooms_y; ++j) {
    for (int i = 0; i < o.rooms_x; ++i) {
      const Eigen::Vector2d centre((i + 0.5) * r, (j + 0.5) * r);
      for (int k = 0; k < o.objects_per_room; ++k) {
        Eigen::Vector3d half(0.15 + 0.45 * unit(rng), 0.15 + 0.45 * unit(rng),
                             0.15 + 0.85 * unit(rng));
        const double yaw = 3.141592653589793 * unit(rng);
        const auto category = static_cast<uint16_t>(
            1 + static_cast<int>(rng() % static_cast<uint64_t>(o.num_categories)));
        // Rejection-sample a position inside the room (footprint circle of radius `rad`)
        // that keeps the box >= 0.9 m from the room centre (the camera path); shrink the
        // footprint when no position fits.
        bool placed = false;
        Eigen::Vector2d p;
        for (int attempt = 0; attempt < 200 && !placed; ++attempt) {
          if (attempt > 0 && attempt % 50 == 0) half.head<2>() *= 0.7;
          const double rad = std::hypot(half.x(), half.y());
          const double span = r - 2 * (margin + rad);
          p = Eigen::Vector2d(i * r + margin + rad + span * unit(rng),
                              j * r + margin + rad + span * unit(rng));
          placed = span > 0.0 && (p - centre).norm() > 0.9 + rad;
        }
        if (!placed) continue;
        s.add_box({p.x(), p.y(), half.z()}, yaw_pitch_roll(yaw, 0.0, 0.0), half, next_instance++,
                  category);
      }
    }
  }
  // Snake through the rooms: along x in row 0, up through the door, back along row 1, ...
  const double z = 1.2;
  for (int j = 0; j < o.rooms_y; ++j) {
    for (int step = 0; step < o.rooms_x; ++step) {
      const int i = (j % 2 == 0) ? step : o.rooms_x - 1 - step;
      house.waypoints.emplace_back((i + 0.5) * r, (j + 0.5) * r, z);
    }
  }
  return house;
}

std::vector<Eigen::Isometry3d> house_trajectory(const BoxHouse& house, int n) {
  std::vector<Eigen::Isometry3d> poses;
  const auto& w = house.waypoints;
  if (w.empty() || n <= 0) return poses;
  std::vector<double> cum(w.size(), 0.0);
  for (std::size_t k = 1; k < w.size(); ++k) cum[k] = cum[k - 1] + (w[k] - w[k - 1]).norm();
  const double total = cum.back();
  for (int f = 0; f < n; ++f) {
    const double s = n > 1 ? total * f / (n - 1) : 0.0;
    std::size_t k = 1;
    while (k + 1 < w.size() && cum[k] < s) ++k;
    Eigen::Vector3d p = w.front();
    Eigen::Vector3d dir = Eigen::Vector3d::UnitX();
    if (w.size() > 1) {
      const double seg = std::max(cum[k] - cum[k - 1], 1e-9);
      const double a = std::clamp((s - cum[k - 1]) / seg, 0.0, 1.0);
      p = w[k - 1] + a * (w[k] - w[k - 1]);
      dir = (w[k] - w[k - 1]).normalized();
    }
    const double yaw = std::atan2(dir.y(), dir.x()) + 1.05 * std::sin(0.7 * s);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T.translation() = p;
    poses.push_back(T);
  }
  return poses;
}

TriangleScene make_random_box_scene(uint64_t seed, int num_boxes) {
  TriangleScene s;
  // Room shell: 6 slabs around [-6, 6] x [-6, 6] x [0, 4].
  add_aabb(&s, {-6.2, -6.2, -0.2}, {6.2, 6.2, 0.0}, 0, 0);
  add_aabb(&s, {-6.2, -6.2, 4.0}, {6.2, 6.2, 4.2}, 0, 0);
  add_aabb(&s, {-6.2, -6.2, 0.0}, {-6.0, 6.2, 4.0}, 0, 0);
  add_aabb(&s, {6.0, -6.2, 0.0}, {6.2, 6.2, 4.0}, 0, 0);
  add_aabb(&s, {-6.0, -6.2, 0.0}, {6.0, -6.0, 4.0}, 0, 0);
  add_aabb(&s, {-6.0, 6.0, 0.0}, {6.0, 6.2, 4.0}, 0, 0);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int b = 0; b < num_boxes; ++b) {
    const Eigen::Vector3d c(-5.0 + 10.0 * unit(rng), -5.0 + 10.0 * unit(rng),
                            0.3 + 3.4 * unit(rng));
    const Eigen::Vector3d half(0.1 + 0.5 * unit(rng), 0.1 + 0.5 * unit(rng), 0.1 + 0.5 * unit(rng));
    const Eigen::Matrix3d R = yaw_pitch_roll(6.283185307179586 * unit(rng), 1.5 * (unit(rng) - 0.5),
                                             1.5 * (unit(rng) - 0.5));
    s.add_box(c, R, half, 1 + b, static_cast<uint16_t>(1 + b % 7));
  }
  return s;
}

std::vector<Eigen::Isometry3d> random_poses(uint64_t seed, int n) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < n; ++i) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = yaw_pitch_roll(6.283185307179586 * unit(rng), 0.8 * (unit(rng) - 0.5),
                                0.8 * (unit(rng) - 0.5));
    T.translation() =
        Eigen::Vector3d(-5.0 + 10.0 * unit(rng), -5.0 + 10.0 * unit(rng), 0.5 + 3.0 * unit(rng));
    poses.push_back(T);
  }
  return poses;
}

}  // namespace sage::sim::render
