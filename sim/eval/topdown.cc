#include "sim/eval/topdown.h"

#include "components/common/config.h"

#include <algorithm>
#include <cmath>

namespace sage::sim::eval {
namespace {

double cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

// Convex hull (Andrew's monotone chain), counter-clockwise, no collinear points.
std::vector<Eigen::Vector2d> convex_hull(std::vector<Eigen::Vector2d> pts) {
  std::sort(pts.begin(), pts.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (pts.size() < 3) return pts;
  std::vector<Eigen::Vector2d> h(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], pts[i]) <= 1e-12) --k;
    h[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 2], h[k - 1], pts[i - 1]) <= 1e-12) --k;
    h[k++] = pts[i - 1];
  }
  h.resize(k - 1);
  return h;
}

// Footprint of a box in pixel coordinates.
std::vector<Eigen::Vector2d> footprint_px(const OrientedBox& box, const TopDownView& view) {
  std::vector<Eigen::Vector2d> pts;
  for (const Eigen::Vector3d& c : box.corners()) pts.push_back(view.to_px(c.head<2>()));
  return convex_hull(std::move(pts));
}

}  // namespace

void declare_config(TopDownConfig& c, common::ConfigDeclarer& d) {
  d.name("TopDownConfig");
  d.field("meters_per_pixel", c.meters_per_pixel, "m/px").in_range(0.001, 1.0);
  d.field("max_side_px", c.max_side_px, "px").in_range(16, 16384);
  d.field("margin_m", c.margin_m, "m").in_range(0.0, 10.0);
  d.field("trajectory_width_m", c.trajectory_width_m, "m").greater_than(0.0);
  d.field("ring_width_m", c.ring_width_m, "m").greater_than(0.0);
  d.field("ring_thresholds_m", c.ring_thresholds_m, "m").greater_than(0.0);
  d.field("legend_height_px", c.legend_height_px, "px").in_range(0, 256);
  d.field("found_min_normalized", c.found_min_normalized, "").in_range(-1.0, 1.0);
  d.field("found_width_m", c.found_width_m, "m").greater_than(0.0);
}

Eigen::Vector2d TopDownView::to_px(const Eigen::Vector2d& p) const {
  return {(p.x() - min_m.x()) / meters_per_pixel,
          map_height_px - (p.y() - min_m.y()) / meters_per_pixel};
}

common::Result<TopDownPicture> render_top_down(const Scene& scene,
                                               std::span<const TargetObject> targets,
                                               std::span<const TrajectorySample> trajectory,
                                               std::span<const ThresholdMetrics> reach,
                                               const TopDownConfig& config,
                                               std::span<const FoundObject> found) {
  namespace col = topdown_colors;
  if (common::Status s = common::validate(config); !s.ok()) {
    return common::Error{"top-down picture: " + s.error().message};
  }
  // Extent: task box and trajectory, plus margin.
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi = -lo;
  if ((scene.task_box.size().head<2>().array() > 0.0).all()) {
    lo = scene.task_box.min.head<2>();
    hi = scene.task_box.max.head<2>();
  }
  for (const TrajectorySample& s : trajectory) {
    lo = lo.cwiseMin(s.position_m.head<2>());
    hi = hi.cwiseMax(s.position_m.head<2>());
  }
  if (!lo.allFinite() || !hi.allFinite()) {
    lo = Eigen::Vector2d::Zero();
    hi = Eigen::Vector2d::Ones();
  }
  lo.array() -= config.margin_m;
  hi.array() += config.margin_m;
  const Eigen::Vector2d extent = hi - lo;
  TopDownView view;
  view.min_m = lo;
  view.meters_per_pixel = std::max(
      config.meters_per_pixel, extent.maxCoeff() / (config.max_side_px - config.legend_height_px));
  view.map_width_px = std::max(16, static_cast<int>(std::ceil(extent.x() / view.meters_per_pixel)));
  view.map_height_px =
      std::max(16, static_cast<int>(std::ceil(extent.y() / view.meters_per_pixel)));
  const double mpp = view.meters_per_pixel;

  TopDownPicture pic;
  pic.view = view;
  RgbImage& img = pic.image;
  img = RgbImage(view.map_width_px, view.map_height_px + config.legend_height_px, col::kBackground);

  const Eigen::Vector2d tb0 = view.to_px(scene.task_box.min.head<2>());
  const Eigen::Vector2d tb1 = view.to_px(scene.task_box.max.head<2>());
  fill_polygon(img, {tb0, {tb1.x(), tb0.y()}, tb1, {tb0.x(), tb1.y()}}, col::kTaskBox);

  for (size_t i = 0; i < scene.structure.size(); ++i) {
    const SurfaceKind kind =
        i < scene.structure_kind.size() ? scene.structure_kind[i] : SurfaceKind::kWall;
    Rgb c;
    switch (kind) {
      case SurfaceKind::kWall:
        c = col::kWall;
        break;
      case SurfaceKind::kWindow:
        c = col::kWindow;
        break;
      case SurfaceKind::kDoor:
        c = col::kDoor;
        break;
      default:
        continue;  // floors, ceilings, door headers
    }
    fill_polygon(img, footprint_px(scene.structure[i], view), c);
  }
  for (const SceneObject& o : scene.objects) {
    for (const OrientedBox& part : o.parts)
      fill_polygon(img, footprint_px(part, view), col::kObject);
  }
  // Mesh scenes: the projected footprint of every triangle. Structure: only steep triangles
  // (walls; floors and ceilings, |n_z| >= 0.7, would cover everything); objects: all. Edges
  // are stroked 1 px wide so that vertical (zero-area footprint) triangles show.
  for (const MeshSurface& m : scene.meshes) {
    const bool object = m.instance_id != 0;
    const Rgb c = object ? col::kObject : col::kWall;
    for (const Eigen::Vector3i& t : m.triangles) {
      const Eigen::Vector3d& a = m.vertices[static_cast<size_t>(t[0])];
      const Eigen::Vector3d& b = m.vertices[static_cast<size_t>(t[1])];
      const Eigen::Vector3d& d = m.vertices[static_cast<size_t>(t[2])];
      const Eigen::Vector3d n = (b - a).cross(d - a);
      if (!object && std::abs(n.z()) >= 0.7 * n.norm()) continue;
      const std::vector<Eigen::Vector2d> px = {view.to_px(a.head<2>()), view.to_px(b.head<2>()),
                                               view.to_px(d.head<2>())};
      fill_polygon(img, px, c);
      for (size_t e = 0; e < 3; ++e) {
        fill_capsule(img, px[e], px[(e + 1) % 3], 0.5, [c](double) { return c; });
      }
    }
  }
  std::vector<double> rings = config.ring_thresholds_m;
  std::sort(rings.begin(), rings.end());
  for (const TargetObject& t : targets) {
    const std::vector<Eigen::Vector2d> fp = footprint_px(t.bounds, view);
    fill_polygon(img, fp, col::kRelevant);
    for (size_t k = rings.size(); k-- > 0;) {
      stroke_offset_outline(img, fp, rings[k] / mpp, std::max(1.0, config.ring_width_m / mpp),
                            col::kRing[k % 3]);
    }
  }

  if (!trajectory.empty()) {
    const double t0 = trajectory.front().stamp.seconds();
    const double span = std::max(1e-9, trajectory.back().stamp.seconds() - t0);
    const double radius = std::max(1.0, 0.5 * config.trajectory_width_m / mpp);
    for (size_t i = 1; i < trajectory.size(); ++i) {
      const double ta = (trajectory[i - 1].stamp.seconds() - t0) / span;
      const double tb = (trajectory[i].stamp.seconds() - t0) / span;
      fill_capsule(img, view.to_px(trajectory[i - 1].position_m.head<2>()),
                   view.to_px(trajectory[i].position_m.head<2>()), radius,
                   [ta, tb](double s) { return viridis(ta + s * (tb - ta)); });
    }
    const Eigen::Vector2d start = view.to_px(trajectory.front().position_m.head<2>());
    fill_disc(img, start, 0.15 / mpp, col::kStartOuter);
    fill_disc(img, start, 0.10 / mpp, col::kStartInner);
  }
  for (size_t k = 0; k < reach.size(); ++k) {
    if (!reach[k].first_reach_position_m) continue;
    size_t ring = k;
    for (size_t r = 0; r < rings.size(); ++r) {
      if (std::abs(rings[r] - reach[k].threshold_m) < 1e-9) ring = r;
    }
    const Eigen::Vector2d p = view.to_px(reach[k].first_reach_position_m->head<2>());
    fill_disc(img, p, 0.12 / mpp, col::kStartOuter);
    fill_disc(img, p, 0.08 / mpp, col::kRing[ring % 3]);
  }

  const double found_radius = std::max(0.5, 0.5 * config.found_width_m / mpp);
  for (const FoundObject& f : found) {
    if (!(f.normalized_similarity >= config.found_min_normalized)) continue;
    if (!f.box_min_m.allFinite() || !f.box_max_m.allFinite()) continue;
    const Eigen::Vector2d a = view.to_px(f.box_min_m.head<2>());
    const Eigen::Vector2d c = view.to_px(f.box_max_m.head<2>());
    const std::vector<Eigen::Vector2d> corners = {a, {c.x(), a.y()}, c, {a.x(), c.y()}};
    for (size_t e = 0; e < 4; ++e) {
      fill_capsule(img, corners[e], corners[(e + 1) % 4], found_radius,
                   [](double) { return col::kFound; });
    }
  }

  if (config.legend_height_px > 0) {
    const int y0 = view.map_height_px;
    const int x0 = std::min(8, img.width / 8), x1 = img.width - x0;
    for (int y = y0 + 3; y < y0 + config.legend_height_px - 3; ++y) {
      for (int x = x0; x < x1; ++x) {
        img.set(x, y, viridis((x + 0.5 - x0) / std::max(1, x1 - x0)));
      }
    }
  }
  return pic;
}

common::Status write_top_down_png(const std::string& path, const Scene& scene,
                                  std::span<const TargetObject> targets,
                                  std::span<const TrajectorySample> trajectory,
                                  std::span<const ThresholdMetrics> reach,
                                  const TopDownConfig& config,
                                  std::span<const FoundObject> found) {
  common::Result<TopDownPicture> pic =
      render_top_down(scene, targets, trajectory, reach, config, found);
  if (!pic.ok()) return pic.error();
  return write_png(path, pic->image);
}

}  // namespace sage::sim::eval
