#include "sim/vehicle/scene_collider.h"

#include <algorithm>
#include <cmath>
#include <limits>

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
  if (boxes_.empty()) return;
  Vec3 lo = boxes_[0].aabb_min, hi = boxes_[0].aabb_max;
  for (const Box& b : boxes_) {
    lo = lo.cwiseMin(b.aabb_min);
    hi = hi.cwiseMax(b.aabb_max);
  }
  origin_ = lo.head<2>();
  nx_ = std::max(1, static_cast<int32_t>(std::ceil((hi.x() - lo.x()) / cell_m_)));
  ny_ = std::max(1, static_cast<int32_t>(std::ceil((hi.y() - lo.y()) / cell_m_)));
  cells_.resize(static_cast<size_t>(nx_) * static_cast<size_t>(ny_));
  auto cell_of = [this](double v, double origin, int32_t n) {
    return std::clamp(static_cast<int32_t>(std::floor((v - origin) / cell_m_)), 0, n - 1);
  };
  for (size_t i = 0; i < boxes_.size(); ++i) {
    const Box& b = boxes_[i];
    const int32_t x0 = cell_of(b.aabb_min.x(), origin_.x(), nx_);
    const int32_t x1 = cell_of(b.aabb_max.x(), origin_.x(), nx_);
    const int32_t y0 = cell_of(b.aabb_min.y(), origin_.y(), ny_);
    const int32_t y1 = cell_of(b.aabb_max.y(), origin_.y(), ny_);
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

void SceneCollider::candidates(const Vec3& lo, const Vec3& hi, std::vector<int32_t>& out) const {
  out.clear();
  if (boxes_.empty()) return;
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
        const Box& b = boxes_[static_cast<size_t>(i)];
        if ((b.aabb_min.array() <= hi.array()).all() && (b.aabb_max.array() >= lo.array()).all()) {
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
    const double d = box_distance(boxes_[static_cast<size_t>(i)], p);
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
  return boxes_[static_cast<size_t>(n.box)].hit;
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
    c.hit = boxes_[static_cast<size_t>(hit.box)].hit;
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
        c.hit = boxes_[static_cast<size_t>(n.box)].hit;
        return c;
      }
      return contact(free_s, s);
    }
    if (s >= length) return std::nullopt;
    free_s = s;
    // The distance is 1-Lipschitz: no box is touched within (distance - radius) of p.
    s = std::min(length, s + std::max(n.distance - radius, step_floor));
  }
}

}  // namespace sage::sim
