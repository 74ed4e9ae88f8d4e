#include "sim/scene/scene.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <set>

#include "sim/scene/geometry.h"
#include "sim/scene/mesh_loader.h"
#include "sim/scene/procedural.h"
#include "sim/scene/procthor.h"

namespace sage::sim {

const char* to_string(SurfaceKind kind) {
  switch (kind) {
    case SurfaceKind::kWall:
      return "wall";
    case SurfaceKind::kFloor:
      return "floor";
    case SurfaceKind::kCeiling:
      return "ceiling";
    case SurfaceKind::kObject:
      return "object";
    case SurfaceKind::kDoorFrame:
      return "door_frame";
    case SurfaceKind::kWindow:
      return "window";
    case SurfaceKind::kDoor:
      return "door";
  }
  return "unknown";
}

double Room::area() const { return std::abs(polygon_area(floor_polygon)); }
bool Room::contains(const Eigen::Vector2d& p) const { return point_in_polygon(floor_polygon, p); }

const SceneObject* Scene::find_object(int32_t instance_id) const {
  for (const auto& o : objects) {
    if (o.instance_id == instance_id) return &o;
  }
  return nullptr;
}

const Room* Scene::find_room(std::string_view id) const {
  for (const auto& r : rooms) {
    if (r.id == id) return &r;
  }
  return nullptr;
}

const Room* Scene::room_at(const Eigen::Vector2d& p) const {
  for (const auto& r : rooms) {
    if (r.contains(p)) return &r;
  }
  return nullptr;
}

// ---------------------------------------------------------------------------------------
// Spec strings.
// ---------------------------------------------------------------------------------------
namespace {

std::vector<std::string> split(std::string_view s, char sep) {
  std::vector<std::string> out;
  size_t start = 0;
  while (true) {
    const size_t pos = s.find(sep, start);
    out.emplace_back(s.substr(start, pos == std::string_view::npos ? s.npos : pos - start));
    if (pos == std::string_view::npos) break;
    start = pos + 1;
  }
  return out;
}

template <typename T>
bool parse_int(const std::string& s, T& out) {
  if (s.empty()) return false;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && ptr == s.data() + s.size();
}

}  // namespace

Result<SceneSpec> parse_scene_spec(std::string_view spec) {
  const std::string full(spec);
  const size_t colon = spec.find(':');
  if (colon == std::string_view::npos) {
    return Error{"scene spec '" + full +
                 "': expected <kind>:<arg> with kind procthor, gen, builtin or mesh"};
  }
  const std::string kind(spec.substr(0, colon));
  const std::vector<std::string> fields = split(spec.substr(colon + 1), ',');
  SceneSpec out;
  const std::string& main = fields.front();
  std::map<std::string, std::string> opts;
  for (size_t i = 1; i < fields.size(); ++i) {
    const size_t eq = fields[i].find('=');
    if (eq == std::string::npos || eq == 0) {
      return Error{"scene spec '" + full + "': option '" + fields[i] + "' is not key=value"};
    }
    opts[fields[i].substr(0, eq)] = fields[i].substr(eq + 1);
  }
  auto allow = [&](std::set<std::string> keys) -> std::optional<Error> {
    for (const auto& [k, v] : opts) {
      if (keys.count(k) == 0) {
        return Error{"scene spec '" + full + "': unknown option '" + k + "' for kind '" + kind +
                     "'"};
      }
    }
    return std::nullopt;
  };
  if (kind == "procthor") {
    out.kind = SceneSpec::Kind::kProcthor;
    if (auto e = allow({"assets"})) return *e;
    if (main.empty()) return Error{"scene spec '" + full + "': missing house JSON path"};
    out.path = main;
    if (opts.count("assets") != 0) out.assets_path = opts["assets"];
  } else if (kind == "gen") {
    out.kind = SceneSpec::Kind::kGenerated;
    if (auto e = allow({"rooms"})) return *e;
    if (!parse_int(main, out.seed)) {
      return Error{"scene spec '" + full + "': seed '" + main + "' is not an unsigned integer"};
    }
    if (opts.count("rooms") != 0 &&
        (!parse_int(opts["rooms"], out.rooms) || out.rooms < 1 || out.rooms > 16)) {
      return Error{"scene spec '" + full + "': rooms must be an integer in 1..16"};
    }
  } else if (kind == "builtin") {
    out.kind = SceneSpec::Kind::kBuiltin;
    if (auto e = allow({})) return *e;
    out.path = main;
    const auto names = builtin_scene_names();
    if (std::find(names.begin(), names.end(), main) == names.end()) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      return Error{"scene spec '" + full + "': unknown builtin '" + main + "' (known: " + list +
                   ")"};
    }
  } else if (kind == "mesh") {
    out.kind = SceneSpec::Kind::kMesh;
    if (auto e = allow({"labels"})) return *e;
    if (main.empty()) return Error{"scene spec '" + full + "': missing mesh file path"};
    out.path = main;
    if (opts.count("labels") != 0) out.labels_path = opts["labels"];
  } else {
    return Error{"scene spec '" + full + "': unknown kind '" + kind +
                 "' (expected procthor:, gen:, builtin: or mesh:)"};
  }
  return out;
}

Result<Scene> load_scene(std::string_view spec) {
  auto parsed = parse_scene_spec(spec);
  if (!parsed.ok()) return parsed.error();
  const SceneSpec& s = *parsed;
  Result<Scene> scene = Error{"unreachable"};
  switch (s.kind) {
    case SceneSpec::Kind::kProcthor:
      if (!std::filesystem::exists(s.path)) {
        return Error{"scene spec '" + std::string(spec) + "': house file '" + s.path +
                     "' does not exist"};
      }
      if (!s.assets_path.empty() && !std::filesystem::exists(s.assets_path)) {
        return Error{"scene spec '" + std::string(spec) + "': asset database '" + s.assets_path +
                     "' does not exist"};
      }
      scene = load_procthor_file(s.path, s.assets_path);
      break;
    case SceneSpec::Kind::kGenerated: {
      GenParams p;
      p.rooms = s.rooms;
      scene = generate_house(s.seed, p);
      break;
    }
    case SceneSpec::Kind::kBuiltin:
      scene = builtin_scene(s.path);
      break;
    case SceneSpec::Kind::kMesh:
      if (!std::filesystem::exists(s.path)) {
        return Error{"scene spec '" + std::string(spec) + "': mesh file '" + s.path +
                     "' does not exist"};
      }
      if (!s.labels_path.empty() && !std::filesystem::exists(s.labels_path)) {
        return Error{"scene spec '" + std::string(spec) + "': labels file '" + s.labels_path +
                     "' does not exist"};
      }
      scene = load_mesh_file(s.path, s.labels_path);
      break;
  }
  if (scene.ok()) scene->name = std::string(spec);
  return scene;
}

// ---------------------------------------------------------------------------------------
// Finalisation.
// ---------------------------------------------------------------------------------------
void finalize_scene(Scene& scene, const FinalizeOptions& options) {
  // Task box: the interior (rooms' xy extent, floor to highest ceiling).
  AxisAlignedBox box;
  box.min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  box.max = -box.min;
  double ceiling = 0.0;
  for (const auto& r : scene.rooms) {
    for (const auto& p : r.floor_polygon) {
      box.min.head<2>() = box.min.head<2>().cwiseMin(p);
      box.max.head<2>() = box.max.head<2>().cwiseMax(p);
    }
    ceiling = std::max(ceiling, r.ceiling_height);
  }
  if (scene.rooms.empty()) {
    box = AxisAlignedBox{};
  } else {
    box.min.z() = 0.0;
    box.max.z() = ceiling;
  }
  scene.task_box = box;

  for (auto& o : scene.objects) {
    const Room* r = scene.room_at(o.bounds.center.head<2>());
    o.room_id = r != nullptr ? r->id : "";
  }

  // Start candidates: grid points per room, most open first, round robin over rooms.
  scene.start_candidates.clear();
  const CollisionIndex index(scene);
  std::vector<std::vector<std::pair<double, StartPose>>> per_room;
  for (const auto& r : scene.rooms) {
    if (r.ceiling_height < options.flight_height + options.start_clearance) continue;
    Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector2d hi = -lo;
    for (const auto& p : r.floor_polygon) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    std::vector<std::pair<double, StartPose>> cands;
    const double step = std::max(0.1, options.start_spacing);
    for (double x = lo.x() + 0.5 * step; x < hi.x(); x += step) {
      for (double y = lo.y() + 0.5 * step; y < hi.y(); y += step) {
        if (!r.contains({x, y})) continue;
        const Eigen::Vector3d p(x, y, options.flight_height);
        const double clearance = index.distance(p, 2.0);
        if (clearance <= options.start_clearance) continue;
        StartPose s;
        s.position = p;
        s.room_id = r.id;
        cands.push_back({clearance, s});
      }
    }
    std::stable_sort(cands.begin(), cands.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    if (static_cast<int32_t>(cands.size()) > options.max_starts_per_room) {
      cands.resize(static_cast<size_t>(options.max_starts_per_room));
    }
    per_room.push_back(std::move(cands));
  }
  for (size_t k = 0;; ++k) {
    bool any = false;
    for (const auto& c : per_room) {
      if (k < c.size()) {
        scene.start_candidates.push_back(c[k].second);
        any = true;
      }
    }
    if (!any) break;
  }
}

// ---------------------------------------------------------------------------------------
// Queries.
// ---------------------------------------------------------------------------------------
bool collides(const Scene& scene, const Eigen::Vector3d& p, double radius) {
  const double r = radius + 1e-9;
  for (const auto& b : scene.structure) {
    if (distance(b, p) <= r) return true;
  }
  for (const auto& o : scene.objects) {
    if (distance(o.bounds, p) > r) continue;
    for (const auto& part : o.parts) {
      if (distance(part, p) <= r) return true;
    }
  }
  for (const auto& m : scene.meshes) {
    for (const auto& t : m.triangles) {
      if (distance_to_triangle(p, m.vertices[static_cast<size_t>(t[0])],
                               m.vertices[static_cast<size_t>(t[1])],
                               m.vertices[static_cast<size_t>(t[2])]) <= r) {
        return true;
      }
    }
  }
  return false;
}

CollisionIndex::CollisionIndex(const Scene& scene, double cell) : cell_(std::max(cell, 0.05)) {
  boxes_ = scene.structure;
  for (const auto& o : scene.objects) boxes_.insert(boxes_.end(), o.parts.begin(), o.parts.end());
  for (const auto& m : scene.meshes) {
    for (const auto& t : m.triangles) {
      triangles_.push_back({m.vertices[static_cast<size_t>(t[0])],
                            m.vertices[static_cast<size_t>(t[1])],
                            m.vertices[static_cast<size_t>(t[2])]});
    }
  }
  if (boxes_.empty() && triangles_.empty()) return;
  auto tri_aabb = [](const std::array<Eigen::Vector3d, 3>& t) {
    AxisAlignedBox a;
    a.min = t[0].cwiseMin(t[1]).cwiseMin(t[2]);
    a.max = t[0].cwiseMax(t[1]).cwiseMax(t[2]);
    return a;
  };
  AxisAlignedBox all;
  all.min.setConstant(std::numeric_limits<double>::infinity());
  all.max = -all.min;
  std::vector<AxisAlignedBox> bounds;
  for (const auto& b : boxes_) bounds.push_back(aabb_of(b));
  for (const auto& t : triangles_) bounds.push_back(tri_aabb(t));
  for (const auto& a : bounds) {
    all.min = all.min.cwiseMin(a.min);
    all.max = all.max.cwiseMax(a.max);
  }
  origin_ = all.min.head<2>();
  nx_ = std::max(1, static_cast<int32_t>(std::ceil((all.max.x() - all.min.x()) / cell_)));
  ny_ = std::max(1, static_cast<int32_t>(std::ceil((all.max.y() - all.min.y()) / cell_)));
  cells_.resize(static_cast<size_t>(nx_) * static_cast<size_t>(ny_));
  for (size_t i = 0; i < bounds.size(); ++i) {
    const AxisAlignedBox& a = bounds[i];
    const int32_t x0 =
        std::clamp(static_cast<int32_t>((a.min.x() - origin_.x()) / cell_), 0, nx_ - 1);
    const int32_t x1 =
        std::clamp(static_cast<int32_t>((a.max.x() - origin_.x()) / cell_), 0, nx_ - 1);
    const int32_t y0 =
        std::clamp(static_cast<int32_t>((a.min.y() - origin_.y()) / cell_), 0, ny_ - 1);
    const int32_t y1 =
        std::clamp(static_cast<int32_t>((a.max.y() - origin_.y()) / cell_), 0, ny_ - 1);
    for (int32_t x = x0; x <= x1; ++x) {
      for (int32_t y = y0; y <= y1; ++y) {
        cells_[static_cast<size_t>(y) * static_cast<size_t>(nx_) + static_cast<size_t>(x)]
            .push_back(static_cast<int32_t>(i));
      }
    }
  }
}

double CollisionIndex::distance(const Eigen::Vector3d& p, double max_range) const {
  double best = max_range;
  if (cells_.empty()) return best;
  const int32_t x0 = std::clamp(
      static_cast<int32_t>(std::floor((p.x() - max_range - origin_.x()) / cell_)), 0, nx_ - 1);
  const int32_t x1 = std::clamp(
      static_cast<int32_t>(std::floor((p.x() + max_range - origin_.x()) / cell_)), 0, nx_ - 1);
  const int32_t y0 = std::clamp(
      static_cast<int32_t>(std::floor((p.y() - max_range - origin_.y()) / cell_)), 0, ny_ - 1);
  const int32_t y1 = std::clamp(
      static_cast<int32_t>(std::floor((p.y() + max_range - origin_.y()) / cell_)), 0, ny_ - 1);
  // Points outside the indexed area still find boxes through the clamped border cells,
  // except for very distant ones, which are beyond max_range anyway.
  for (int32_t x = x0; x <= x1; ++x) {
    for (int32_t y = y0; y <= y1; ++y) {
      for (int32_t i :
           cells_[static_cast<size_t>(y) * static_cast<size_t>(nx_) + static_cast<size_t>(x)]) {
        const size_t k = static_cast<size_t>(i);
        if (k < boxes_.size()) {
          best = std::min(best, sim::distance(boxes_[k], p));
        } else {
          const auto& t = triangles_[k - boxes_.size()];
          best = std::min(best, distance_to_triangle(p, t[0], t[1], t[2]));
        }
        if (best <= 0.0) return 0.0;
      }
    }
  }
  return best;
}

bool CollisionIndex::collides(const Eigen::Vector3d& p, double radius) const {
  return distance(p, radius + 1e-6) <= radius + 1e-9;
}

double explorable_volume(const Scene& scene, double voxel) {
  voxel = std::max(voxel, 0.02);
  const CollisionIndex index(scene);
  const AxisAlignedBox& box = scene.task_box;
  const Eigen::Vector3i n = (box.size() / voxel).array().ceil().cast<int>().max(0).matrix();
  double free = 0.0;  // in voxel units; border cells weighted by their part inside
  for (int ix = 0; ix < n.x(); ++ix) {
    const double x0 = box.min.x() + ix * voxel;
    const double wx = std::min(voxel, box.max.x() - x0) / voxel;
    for (int iy = 0; iy < n.y(); ++iy) {
      const double y0 = box.min.y() + iy * voxel;
      const double wy = std::min(voxel, box.max.y() - y0) / voxel;
      const Eigen::Vector2d xy(x0 + 0.5 * voxel * wx, y0 + 0.5 * voxel * wy);
      const Room* room = scene.room_at(xy);
      if (room == nullptr) continue;
      for (int iz = 0; iz < n.z(); ++iz) {
        const double z0 = box.min.z() + iz * voxel;
        if (z0 >= room->ceiling_height) break;
        const double wz = std::min(voxel, room->ceiling_height - z0) / voxel;
        if (index.distance({xy.x(), xy.y(), z0 + 0.5 * voxel * wz}, 1e-9) > 0.0) {
          free += wx * wy * wz;
        }
      }
    }
  }
  return free * voxel * voxel * voxel;
}

std::vector<std::pair<std::string, int32_t>> category_counts(const Scene& scene) {
  std::map<std::string, int32_t> m;
  for (const auto& o : scene.objects) ++m[o.category];
  return {m.begin(), m.end()};
}

TriangleSoup to_triangles(const Scene& scene) {
  TriangleSoup soup;
  // Box faces as corner indices (bit 0 = +x, bit 1 = +y, bit 2 = +z), counter-clockwise
  // seen from outside.
  static constexpr uint32_t kFaces[6][4] = {
      {0, 4, 6, 2},  // -x
      {1, 3, 7, 5},  // +x
      {0, 1, 5, 4},  // -y
      {2, 6, 7, 3},  // +y
      {0, 2, 3, 1},  // -z
      {4, 5, 7, 6},  // +z
  };
  auto add_box = [&soup](const OrientedBox& b, int32_t id, SurfaceKind kind) {
    const uint32_t base = static_cast<uint32_t>(soup.vertices.size() / 3);
    for (const auto& c : b.corners()) {
      soup.vertices.push_back(static_cast<float>(c.x()));
      soup.vertices.push_back(static_cast<float>(c.y()));
      soup.vertices.push_back(static_cast<float>(c.z()));
    }
    for (const auto& f : kFaces) {
      for (const uint32_t tri : {0u, 2u}) {
        soup.indices.push_back(base + f[0]);
        soup.indices.push_back(base + f[tri == 0 ? 1 : 2]);
        soup.indices.push_back(base + f[tri == 0 ? 2 : 3]);
        soup.instance_ids.push_back(id);
        soup.kinds.push_back(kind);
      }
    }
  };
  for (size_t i = 0; i < scene.structure.size(); ++i) {
    const SurfaceKind k =
        i < scene.structure_kind.size() ? scene.structure_kind[i] : SurfaceKind::kWall;
    add_box(scene.structure[i], 0, k);
  }
  for (const auto& o : scene.objects) {
    for (const auto& p : o.parts) add_box(p, o.instance_id, SurfaceKind::kObject);
  }
  for (const auto& m : scene.meshes) {
    const uint32_t base = static_cast<uint32_t>(soup.vertices.size() / 3);
    for (const auto& v : m.vertices) {
      soup.vertices.push_back(static_cast<float>(v.x()));
      soup.vertices.push_back(static_cast<float>(v.y()));
      soup.vertices.push_back(static_cast<float>(v.z()));
    }
    for (const auto& t : m.triangles) {
      for (int k = 0; k < 3; ++k) soup.indices.push_back(base + static_cast<uint32_t>(t[k]));
      soup.instance_ids.push_back(m.instance_id);
      soup.kinds.push_back(m.kind);
    }
  }
  return soup;
}

}  // namespace sage::sim
