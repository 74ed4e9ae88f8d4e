#include "sim/vehicle/scene_collider.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "sim/scene/geometry.h"

namespace sage::sim {

using common::Vec3;

SceneCollider::SceneCollider(const Scene& scene, double cell_m) : cell_m_(std::max(cell_m, 0.05)) {
  auto add = [this](const OrientedBox& b, const CollisionHit& hit) {
    Box box;
    box.center = b.center;
    box.R_box_from_world = b.R_world_box.transpose();
    box.half_extents = b.half_extents;
    const Vec3 reach = b.R_world_box.cwiseAbs() * b.half_extents;
    box.aabb_min = b.center - reach;
    box.aabb_max = b.center + reach;
    box.hit = hit;
    boxes_.push_back(box);
  };
  for (size_t i = 0; i < scene.structure.size(); ++i) {
    CollisionHit hit;
    hit.kind = i < scene.structure_kind.size() ? scene.structure_kind[i] : SurfaceKind::kWall;
    hit.structure_index = static_cast<int32_t>(i);
    add(scene.structure[i], hit);
  }
  for (const SceneObject& o : scene.objects) {
    for (size_t j = 0; j < o.parts.size(); ++j) {
      CollisionHit hit;
      hit.kind = SurfaceKind::kObject;
      hit.instance_id = o.instance_id;
      hit.part_index = static_cast<int32_t>(j);
      add(o.parts[j], hit);
    }
  }
  for (size_t m = 0; m < scene.meshes.size(); ++m) {
    const MeshSurface& mesh = scene.meshes[m];
    for (size_t k = 0; k < mesh.triangles.size(); ++k) {
      Triangle t;
      t.a = mesh.vertices[static_cast<size_t>(mesh.triangles[k][0])];
      t.b = mesh.vertices[static_cast<size_t>(mesh.triangles[k][1])];
      t.c = mesh.vertices[static_cast<size_t>(mesh.triangles[k][2])];
      t.aabb_min = t.a.cwiseMin(t.b).cwiseMin(t.c);
      t.aabb_max = t.a.cwiseMax(t.b).cwiseMax(t.c);
      t.hit.kind = mesh.kind;
      t.hit.instance_id = mesh.instance_id;
      t.hit.mesh_index = static_cast<int32_t>(m);
      t.hit.triangle_index = static_cast<int32_t>(k);
      triangles_.push_back(t);
    }
  }
  // Bounds of every primitive, in primitive index order.
  std::vector<std::pair<Vec3, Vec3>> bounds;
  bounds.reserve(boxes_.size() + triangles_.size());
  for (const Box& b : boxes_) bounds.emplace_back(b.aabb_min, b.aabb_max);
  for (const Triangle& t : triangles_) bounds.emplace_back(t.aabb_min, t.aabb_max);
  if (bounds.empty()) return;
  Vec3 lo = bounds[0].first, hi = bounds[0].second;
  for (const auto& [bmin, bmax] : bounds) {
    lo = lo.cwiseMin(bmin);
    hi = hi.cwiseMax(bmax);
  }
  origin_ = lo.head<2>();
  nx_ = std::max(1, static_cast<int32_t>(std::ceil((hi.x() - lo.x()) / cell_m_)));
  ny_ = std::max(1, static_cast<int32_t>(std::ceil((hi.y() - lo.y()) / cell_m_)));
  cells_.resize(static_cast<size_t>(nx_) * static_cast<size_t>(ny_));
  auto cell_of = [this](double v, double origin, int32_t n) {
    return std::clamp(static_cast<int32_t>(std::floor((v - origin) / cell_m_)), 0, n - 1);
  };
  for (size_t i = 0; i < bounds.size(); ++i) {
    const auto& [bmin, bmax] = bounds[i];
    const int32_t x0 = cell_of(bmin.x(), origin_.x(), nx_);
    const int32_t x1 = cell_of(bmax.x(), origin_.x(), nx_);
    const int32_t y0 = cell_of(bmin.y(), origin_.y(), ny_);
    const int32_t y1 = cell_of(bmax.y(), origin_.y(), ny_);
    for (int32_t y = y0; y <= y1; ++y) {
      for (int32_t x = x0; x <= x1; ++x) {
        cells_[static_cast<size_t>(y) * static_cast<size_t>(nx_) + static_cast<size_t>(x)]
            .push_back(static_cast<int32_t>(i));
      }
    }
  }
}

double SceneCollider::box_distance(const Box& box, const Vec3& p) {
  const Vec3 local = box.R_box_from_world * (p - box.center);
  return (local.cwiseAbs() - box.half_extents).cwiseMax(0.0).norm();
}

double SceneCollider::primitive_distance(int32_t i, const Vec3& p) const {
  const size_t k = static_cast<size_t>(i);
  if (k < boxes_.size()) return box_distance(boxes_[k], p);
  const Triangle& t = triangles_[k - boxes_.size()];
  return distance_to_triangle(p, t.a, t.b, t.c);
}

const CollisionHit& SceneCollider::primitive_hit(int32_t i) const {
  const size_t k = static_cast<size_t>(i);
  return k < boxes_.size() ? boxes_[k].hit : triangles_[k - boxes_.size()].hit;
}

void SceneCollider::candidates(const Vec3& lo, const Vec3& hi, std::vector<int32_t>& out) const {
  out.clear();
  if (cells_.empty()) return;
  // Clamping to the grid keeps every box that can meet [lo, hi]: such a box reaches the
  // grid border on the side where the query lies outside.
  auto cell_of = [this](double v, double origin, int32_t n) {
    const double c = std::floor((v - origin) / cell_m_);
    return static_cast<int32_t>(std::clamp(c, 0.0, static_cast<double>(n - 1)));
  };
  const int32_t x0 = cell_of(lo.x(), origin_.x(), nx_), x1 = cell_of(hi.x(), origin_.x(), nx_);
  const int32_t y0 = cell_of(lo.y(), origin_.y(), ny_), y1 = cell_of(hi.y(), origin_.y(), ny_);
  for (int32_t y = y0; y <= y1; ++y) {
    for (int32_t x = x0; x <= x1; ++x) {
      for (int32_t i :
           cells_[static_cast<size_t>(y) * static_cast<size_t>(nx_) + static_cast<size_t>(x)]) {
        const size_t k = static_cast<size_t>(i);
        const Vec3& bmin =
            k < boxes_.size() ? boxes_[k].aabb_min : triangles_[k - boxes_.size()].aabb_min;
        const Vec3& bmax =
            k < boxes_.size() ? boxes_[k].aabb_max : triangles_[k - boxes_.size()].aabb_max;
        if ((bmin.array() <= hi.array()).all() && (bmax.array() >= lo.array()).all()) {
          out.push_back(i);
        }
      }
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

SceneCollider::Nearest SceneCollider::nearest(const std::vector<int32_t>& boxes,
                                              const Vec3& p) const {
  Nearest best{std::numeric_limits<double>::infinity(), -1};
  for (int32_t i : boxes) {
    const double d = primitive_distance(i, p);
    if (d < best.distance) best = {d, i};  // ties: the lower index, deterministically
  }
  return best;
}

std::optional<CollisionHit> SceneCollider::check_sphere(const Vec3& p, double radius) const {
  const double reach = radius + kContactTolerance_m;
  std::vector<int32_t> boxes;
  candidates(p - Vec3::Constant(reach), p + Vec3::Constant(reach), boxes);
  const Nearest n = nearest(boxes, p);
  if (n.box < 0 || n.distance > reach) return std::nullopt;
  return primitive_hit(n.box);
}

double SceneCollider::distance(const Vec3& p, double max_range_m) const {
  std::vector<int32_t> boxes;
  candidates(p - Vec3::Constant(max_range_m), p + Vec3::Constant(max_range_m), boxes);
  return std::min(nearest(boxes, p).distance, max_range_m);
}

std::optional<SweptContact> SceneCollider::sweep(const Vec3& a, const Vec3& b, double radius,
                                                 double min_step_m, double tolerance_m) const {
  const double reach = radius + kContactTolerance_m;
  std::vector<int32_t> boxes;
  candidates(a.cwiseMin(b) - Vec3::Constant(reach), a.cwiseMax(b) + Vec3::Constant(reach), boxes);
  if (boxes.empty()) return std::nullopt;

  const double length = (b - a).norm();
  auto point_at = [&](double s) -> Vec3 {
    return length > 0.0 ? Vec3(a + (s / length) * (b - a)) : a;
  };
  auto contact = [&](double free_s, double hit_s) -> SweptContact {
    // Bisection between a free and a touching arc length.
    Nearest hit = nearest(boxes, point_at(hit_s));
    while (hit_s - free_s > tolerance_m) {
      const double mid = 0.5 * (free_s + hit_s);
      const Nearest n = nearest(boxes, point_at(mid));
      if (n.distance <= reach) {
        hit_s = mid;
        hit = n;
      } else {
        free_s = mid;
      }
    }
    SweptContact c;
    c.contact_fraction = length > 0.0 ? hit_s / length : 0.0;
    c.free_fraction = length > 0.0 ? free_s / length : 0.0;
    c.hit = primitive_hit(hit.box);
    return c;
  };

  const double step_floor = std::max(min_step_m, 1e-6);
  double free_s = 0.0;
  double s = 0.0;
  while (true) {
    const Nearest n = nearest(boxes, point_at(s));
    if (n.distance <= reach) {
      if (s == 0.0) {
        SweptContact c;
        c.hit = primitive_hit(n.box);
        return c;
      }
      return contact(free_s, s);
    }
    if (s >= length) return std::nullopt;
    free_s = s;
    // The distance is 1-Lipschitz: no primitive is touched within (distance - radius) of p.
    s = std::min(length, s + std::max(n.distance - radius, step_floor));
  }
}

}  // namespace sage::sim
