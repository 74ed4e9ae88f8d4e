#include "sim/scene/geometry.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sage::sim {
namespace {
constexpr double kPi = 3.14159265358979323846;
double deg2rad(double d) { return d * kPi / 180.0; }
}  // namespace

Eigen::Vector3d thor_to_enu(const Eigen::Vector3d& p_thor) {
  return {p_thor.x(), p_thor.z(), p_thor.y()};
}

Eigen::Vector3d thor_size_to_enu(const Eigen::Vector3d& size_thor) {
  return {size_thor.x(), size_thor.z(), size_thor.y()};
}

Eigen::Matrix3d thor_euler_deg_to_enu(const Eigen::Vector3d& euler_deg_thor) {
  const Eigen::Matrix3d rx =
      Eigen::AngleAxisd(deg2rad(euler_deg_thor.x()), Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d ry =
      Eigen::AngleAxisd(deg2rad(euler_deg_thor.y()), Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d rz =
      Eigen::AngleAxisd(deg2rad(euler_deg_thor.z()), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d r_thor = ry * rx * rz;  // Unity: z first, then x, then y (extrinsic)
  Eigen::Matrix3d p;
  p << 1, 0, 0, 0, 0, 1, 0, 1, 0;
  return p * r_thor * p;
}

OrientedBox OrientedBox::FromMinMax(const Eigen::Vector3d& min, const Eigen::Vector3d& max) {
  OrientedBox b;
  b.center = 0.5 * (min + max);
  b.half_extents = (0.5 * (max - min)).cwiseAbs();
  return b;
}

OrientedBox OrientedBox::FromCenterSizeYaw(const Eigen::Vector3d& center,
                                           const Eigen::Vector3d& size, double yaw) {
  OrientedBox b;
  b.center = center;
  b.half_extents = 0.5 * size.cwiseAbs();
  b.R_world_box = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return b;
}

std::vector<Eigen::Vector3d> OrientedBox::corners() const {
  std::vector<Eigen::Vector3d> c;
  c.reserve(8);
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d s((i & 1) ? 1.0 : -1.0, (i & 2) ? 1.0 : -1.0, (i & 4) ? 1.0 : -1.0);
    c.push_back(center + R_world_box * s.cwiseProduct(half_extents));
  }
  return c;
}

AxisAlignedBox aabb_of(const OrientedBox& box) {
  const Eigen::Vector3d e = box.R_world_box.cwiseAbs() * box.half_extents;
  return {box.center - e, box.center + e};
}

AxisAlignedBox aabb_of(const std::vector<OrientedBox>& boxes) {
  AxisAlignedBox out;
  out.min.setConstant(std::numeric_limits<double>::infinity());
  out.max.setConstant(-std::numeric_limits<double>::infinity());
  for (const auto& b : boxes) {
    const AxisAlignedBox a = aabb_of(b);
    out.min = out.min.cwiseMin(a.min);
    out.max = out.max.cwiseMax(a.max);
  }
  if (boxes.empty()) out = AxisAlignedBox{};
  return out;
}

OrientedBox bounding_box(const std::vector<OrientedBox>& boxes, const Eigen::Matrix3d& R) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const auto& b : boxes) {
    for (const auto& c : b.corners()) {
      const Eigen::Vector3d l = R.transpose() * c;
      lo = lo.cwiseMin(l);
      hi = hi.cwiseMax(l);
    }
  }
  OrientedBox out;
  if (boxes.empty()) return out;
  out.R_world_box = R;
  out.center = R * (0.5 * (lo + hi));
  out.half_extents = 0.5 * (hi - lo);
  return out;
}

double distance(const OrientedBox& box, const Eigen::Vector3d& p) {
  const Eigen::Vector3d local = box.R_world_box.transpose() * (p - box.center);
  const Eigen::Vector3d d = (local.cwiseAbs() - box.half_extents).cwiseMax(0.0);
  return d.norm();
}

bool overlaps(const OrientedBox& a, const OrientedBox& b, double tolerance) {
  const Eigen::Vector3d ea = (a.half_extents.array() - tolerance).max(0.0).matrix();
  const Eigen::Vector3d eb = (b.half_extents.array() - tolerance).max(0.0).matrix();
  const Eigen::Matrix3d r = a.R_world_box.transpose() * b.R_world_box;
  const Eigen::Vector3d t = a.R_world_box.transpose() * (b.center - a.center);
  Eigen::Matrix3d abs_r = r.cwiseAbs().array() + 1e-12;
  for (int i = 0; i < 3; ++i) {
    if (std::abs(t[i]) > ea[i] + abs_r.row(i).dot(eb)) return false;
  }
  for (int j = 0; j < 3; ++j) {
    if (std::abs(t.dot(r.col(j))) > abs_r.col(j).dot(ea) + eb[j]) return false;
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const int i1 = (i + 1) % 3, i2 = (i + 2) % 3, j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const double ra = ea[i1] * abs_r(i2, j) + ea[i2] * abs_r(i1, j);
      const double rb = eb[j1] * abs_r(i, j2) + eb[j2] * abs_r(i, j1);
      const double tl = std::abs(t[i2] * r(i1, j) - t[i1] * r(i2, j));
      if (tl > ra + rb) return false;
    }
  }
  return true;
}

Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
    const double den = d1 - d3;
    return den > 0.0 ? Eigen::Vector3d(a + (d1 / den) * ab) : a;
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
    const double den = d2 - d6;
    return den > 0.0 ? Eigen::Vector3d(a + (d2 / den) * ac) : a;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    const double den = (d4 - d3) + (d5 - d6);
    return den > 0.0 ? Eigen::Vector3d(b + ((d4 - d3) / den) * (c - b)) : b;
  }
  const double sum = va + vb + vc;
  if (!(sum > 0.0)) {
    // Degenerate (collinear) triangle: nearest of the three edges.
    auto seg = [&p](const Eigen::Vector3d& s0, const Eigen::Vector3d& s1) -> Eigen::Vector3d {
      const Eigen::Vector3d d = s1 - s0;
      const double l2 = d.squaredNorm();
      const double t = l2 > 0.0 ? std::clamp((p - s0).dot(d) / l2, 0.0, 1.0) : 0.0;
      return s0 + t * d;
    };
    Eigen::Vector3d best = seg(a, b);
    for (const Eigen::Vector3d& q : {seg(b, c), seg(c, a)}) {
      if ((q - p).squaredNorm() < (best - p).squaredNorm()) best = q;
    }
    return best;
  }
  const double v = vb / sum, w = vc / sum;
  return a + v * ab + w * ac;
}

double distance_to_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                            const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  return (closest_point_on_triangle(p, a, b, c) - p).norm();
}

bool triangle_overlaps_box(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                           const Eigen::Vector3d& c, const Eigen::Vector3d& box_center,
                           const Eigen::Vector3d& box_half, double tolerance) {
  const Eigen::Vector3d h = box_half.array() + tolerance;
  const Eigen::Vector3d v[3] = {a - box_center, b - box_center, c - box_center};
  // Box face normals.
  for (int i = 0; i < 3; ++i) {
    const double lo = std::min({v[0][i], v[1][i], v[2][i]});
    const double hi = std::max({v[0][i], v[1][i], v[2][i]});
    if (lo > h[i] || hi < -h[i]) return false;
  }
  auto separated = [&](const Eigen::Vector3d& axis) {
    const double r = h.dot(axis.cwiseAbs());
    const double p0 = axis.dot(v[0]), p1 = axis.dot(v[1]), p2 = axis.dot(v[2]);
    return std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r;
  };
  const Eigen::Vector3d e[3] = {v[1] - v[0], v[2] - v[1], v[0] - v[2]};
  // Triangle normal.
  const Eigen::Vector3d n = e[0].cross(e[1]);
  if (n.squaredNorm() > 0.0 && separated(n)) return false;
  // Edge x box axis cross products.
  for (const Eigen::Vector3d& edge : e) {
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d axis = edge.cross(Eigen::Vector3d::Unit(i));
      if (axis.squaredNorm() > 0.0 && separated(axis)) return false;
    }
  }
  return true;
}

AxisAlignedBox aabb_of(const std::vector<MeshSurface>& meshes) {
  AxisAlignedBox out;
  out.min.setConstant(std::numeric_limits<double>::infinity());
  out.max.setConstant(-std::numeric_limits<double>::infinity());
  bool any = false;
  for (const MeshSurface& m : meshes) {
    for (const Eigen::Vector3i& t : m.triangles) {
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d& p = m.vertices[static_cast<size_t>(t[k])];
        out.min = out.min.cwiseMin(p);
        out.max = out.max.cwiseMax(p);
        any = true;
      }
    }
  }
  if (!any) out = AxisAlignedBox{};
  return out;
}

std::vector<StructurePiece> build_wall(const WallSpec& wall, double pane_thickness) {
  std::vector<StructurePiece> out;
  const Eigen::Vector2d d = wall.b - wall.a;
  const double length = d.norm();
  if (length < 1e-6 || wall.height <= 0.0) return out;
  const Eigen::Vector2d dir = d / length;
  const double yaw = std::atan2(dir.y(), dir.x());
  const double h = wall.height;

  // Clip holes to the wall and sort; merge overlapping ones (conservative union).
  std::vector<WallHole> holes;
  for (WallHole hole : wall.holes) {
    if (hole.u0 > hole.u1) std::swap(hole.u0, hole.u1);
    if (hole.v0 > hole.v1) std::swap(hole.v0, hole.v1);
    hole.u0 = std::clamp(hole.u0, 0.0, length);
    hole.u1 = std::clamp(hole.u1, 0.0, length);
    hole.v0 = std::clamp(hole.v0, 0.0, h);
    hole.v1 = std::clamp(hole.v1, 0.0, h);
    if (hole.u1 - hole.u0 < 1e-4 || hole.v1 - hole.v0 < 1e-4) continue;
    holes.push_back(hole);
  }
  std::sort(holes.begin(), holes.end(),
            [](const WallHole& x, const WallHole& y) { return x.u0 < y.u0; });
  std::vector<WallHole> merged;
  for (const WallHole& hole : holes) {
    if (!merged.empty() && hole.u0 < merged.back().u1 - 1e-6) {
      WallHole& m = merged.back();
      m.u1 = std::max(m.u1, hole.u1);
      m.v0 = std::min(m.v0, hole.v0);
      m.v1 = std::max(m.v1, hole.v1);
      if (hole.kind == WallHole::Kind::kDoor || m.kind == WallHole::Kind::kDoor) {
        m.kind = WallHole::Kind::kDoor;
      }
    } else {
      merged.push_back(hole);
    }
  }

  auto piece = [&](double u0, double u1, double v0, double v1, double thick, SurfaceKind kind) {
    if (u1 - u0 < 1e-6 || v1 - v0 < 1e-6) return;
    const double uc = 0.5 * (u0 + u1);
    const Eigen::Vector2d c = wall.a + dir * uc;
    out.push_back(
        {OrientedBox::FromCenterSizeYaw(Eigen::Vector3d(c.x(), c.y(), wall.z0 + 0.5 * (v0 + v1)),
                                        Eigen::Vector3d(u1 - u0, thick, v1 - v0), yaw),
         kind});
  };

  double u = 0.0;
  for (const WallHole& hole : merged) {
    piece(u, hole.u0, 0.0, h, wall.thickness, SurfaceKind::kWall);
    piece(hole.u0, hole.u1, 0.0, hole.v0, wall.thickness, SurfaceKind::kWall);
    piece(hole.u0, hole.u1, hole.v1, h, wall.thickness,
          hole.kind == WallHole::Kind::kWindow ? SurfaceKind::kWall : SurfaceKind::kDoorFrame);
    if (hole.kind == WallHole::Kind::kWindow) {
      piece(hole.u0, hole.u1, hole.v0, hole.v1, std::min(pane_thickness, wall.thickness),
            SurfaceKind::kWindow);
    } else if (hole.kind == WallHole::Kind::kClosedDoor) {
      piece(hole.u0, hole.u1, hole.v0, hole.v1, std::min(0.04, wall.thickness), SurfaceKind::kDoor);
    }
    u = hole.u1;
  }
  piece(u, length, 0.0, h, wall.thickness, SurfaceKind::kWall);
  return out;
}

double polygon_area(const std::vector<Eigen::Vector2d>& poly) {
  double a = 0.0;
  for (size_t i = 0; i < poly.size(); ++i) {
    const auto& p = poly[i];
    const auto& q = poly[(i + 1) % poly.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * a;
}

bool point_in_polygon(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& p) {
  bool inside = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const auto& a = poly[i];
    const auto& b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x = (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x();
      if (p.x() < x) inside = !inside;
    }
  }
  return inside;
}

std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> polygon_to_rectangles(
    const std::vector<Eigen::Vector2d>& poly) {
  std::vector<double> xs, ys;
  for (const auto& p : poly) {
    xs.push_back(p.x());
    ys.push_back(p.y());
  }
  auto uniq = [](std::vector<double>& v) {
    std::sort(v.begin(), v.end());
    std::vector<double> u;
    for (double x : v) {
      if (u.empty() || x - u.back() > 1e-6) u.push_back(x);
    }
    v = u;
  };
  uniq(xs);
  uniq(ys);
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> out;
  // Row by row: merge consecutive inside cells into strips; then merge vertically equal
  // strips with the previous row.
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> open;  // strips reaching current y
  for (size_t j = 0; j + 1 < ys.size(); ++j) {
    std::vector<std::pair<double, double>> strips;
    const double yc = 0.5 * (ys[j] + ys[j + 1]);
    for (size_t i = 0; i + 1 < xs.size(); ++i) {
      const double xc = 0.5 * (xs[i] + xs[i + 1]);
      if (!point_in_polygon(poly, {xc, yc})) continue;
      if (!strips.empty() && std::abs(strips.back().second - xs[i]) < 1e-9) {
        strips.back().second = xs[i + 1];
      } else {
        strips.push_back({xs[i], xs[i + 1]});
      }
    }
    std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> next;
    for (const auto& s : strips) {
      bool extended = false;
      for (auto it = open.begin(); it != open.end(); ++it) {
        if (std::abs(it->first.x() - s.first) < 1e-9 &&
            std::abs(it->second.x() - s.second) < 1e-9) {
          it->second.y() = ys[j + 1];
          next.push_back(*it);
          open.erase(it);
          extended = true;
          break;
        }
      }
      if (!extended) next.push_back({{s.first, ys[j]}, {s.second, ys[j + 1]}});
    }
    for (const auto& o : open) out.push_back(o);
    open = next;
  }
  for (const auto& o : open) out.push_back(o);
  return out;
}

void add_floor_and_ceiling(const std::vector<Eigen::Vector2d>& poly, double ceiling, double slab,
                           std::vector<StructurePiece>& out) {
  for (const auto& [lo, hi] : polygon_to_rectangles(poly)) {
    out.push_back({OrientedBox::FromMinMax({lo.x(), lo.y(), -slab}, {hi.x(), hi.y(), 0.0}),
                   SurfaceKind::kFloor});
    out.push_back(
        {OrientedBox::FromMinMax({lo.x(), lo.y(), ceiling}, {hi.x(), hi.y(), ceiling + slab}),
         SurfaceKind::kCeiling});
  }
}

}  // namespace sage::sim
