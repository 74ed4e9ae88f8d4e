#include "sim/scene/procedural.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <optional>
#include <random>

#include "sim/scene/furniture.h"
#include "sim/scene/geometry.h"

namespace sage::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTol = 0.005;  // m, placement overlap tolerance

// Platform-independent draws from mt19937_64 (std distributions are implementation-defined).
class Rng {
 public:
  explicit Rng(uint64_t seed) : g_(seed) {}
  double uniform(double a, double b) {
    const double u = static_cast<double>(g_() >> 11) * (1.0 / 9007199254740992.0);
    return a + (b - a) * u;
  }
  // Inclusive.
  int32_t integer(int32_t lo, int32_t hi) {
    if (hi <= lo) return lo;
    const uint64_t span = static_cast<uint64_t>(hi - lo) + 1;
    return lo + static_cast<int32_t>(g_() % span);
  }
  bool chance(double p) { return uniform(0.0, 1.0) < p; }
  template <typename T>
  void shuffle(std::vector<T>& v) {
    for (size_t i = v.size(); i > 1; --i) {
      const size_t j = static_cast<size_t>(g_() % i);
      std::swap(v[i - 1], v[j]);
    }
  }

 private:
  std::mt19937_64 g_;
};

struct Rect {
  Eigen::Vector2d lo = Eigen::Vector2d::Zero(), hi = Eigen::Vector2d::Zero();
  double w() const { return hi.x() - lo.x(); }
  double d() const { return hi.y() - lo.y(); }
  double area() const { return w() * d(); }
  Eigen::Vector2d center() const { return 0.5 * (lo + hi); }
  Rect inset(double m) const {
    return {lo + Eigen::Vector2d::Constant(m), hi - Eigen::Vector2d::Constant(m)};
  }
};

struct PlanRoom {
  Rect rect;
  std::string id;
  std::string type;
};

struct PlanDoor {
  int32_t r0 = 0, r1 = 0;
  bool vertical = false;  // on a line x = line (else y = line)
  double line = 0.0;
  double center = 0.0;  // along the line
};

// Shared boundary of two rooms: returns (vertical, line, s0, s1) if they share >0 length.
struct Shared {
  bool vertical = false;
  double line = 0.0, s0 = 0.0, s1 = 0.0;
  double length() const { return s1 - s0; }
};
std::optional<Shared> shared_edge(const Rect& a, const Rect& b) {
  constexpr double e = 1e-6;
  auto overlap = [](double a0, double a1, double b0, double b1) {
    return std::pair<double, double>{std::max(a0, b0), std::min(a1, b1)};
  };
  if (std::abs(a.hi.x() - b.lo.x()) < e || std::abs(b.hi.x() - a.lo.x()) < e) {
    const auto [s0, s1] = overlap(a.lo.y(), a.hi.y(), b.lo.y(), b.hi.y());
    if (s1 - s0 > e) {
      return Shared{true, std::abs(a.hi.x() - b.lo.x()) < e ? a.hi.x() : a.lo.x(), s0, s1};
    }
  }
  if (std::abs(a.hi.y() - b.lo.y()) < e || std::abs(b.hi.y() - a.lo.y()) < e) {
    const auto [s0, s1] = overlap(a.lo.x(), a.hi.x(), b.lo.x(), b.hi.x());
    if (s1 - s0 > e) {
      return Shared{false, std::abs(a.hi.y() - b.lo.y()) < e ? a.hi.y() : a.lo.y(), s0, s1};
    }
  }
  return std::nullopt;
}

// Sides of a room's inner rectangle: 0 south (y = lo), 1 north, 2 west (x = lo), 3 east.
// Yaw maps the template's front (+y) to the inward normal.
constexpr std::array<double, 4> kSideYaw = {0.0, kPi, -0.5 * kPi, 0.5 * kPi};

class Generator {
 public:
  Generator(uint64_t seed, const GenParams& p) : rng_(seed), p_(p) {}

  Result<Scene> run() {
    if (p_.door_width < 0.9) return Error{"gen: door_width must be >= 0.9 m"};
    const bool office = p_.style == "office";
    if (p_.style != "house" && p_.style != "apartment" && !office) {
      return Error{"gen: unknown style '" + p_.style + "' (house, apartment, office)"};
    }
    width_ = p_.width > 0 ? p_.width : std::round(rng_.uniform(9.0, 12.5) * 10.0) / 10.0;
    depth_ = p_.depth > 0 ? p_.depth : std::round(rng_.uniform(8.0, 11.0) * 10.0) / 10.0;
    ceiling_ = p_.ceiling > 0 ? p_.ceiling : std::round(rng_.uniform(2.5, 3.0) * 20.0) / 20.0;
    if (ceiling_ < 2.5 || ceiling_ > 3.0) return Error{"gen: ceiling must be in 2.5-3.0 m"};
    const int32_t n_rooms = p_.rooms > 0 ? p_.rooms : rng_.integer(4, 7);
    bool ok = false;
    for (int attempt = 0; attempt < 200 && !ok; ++attempt) ok = make_plan(n_rooms);
    if (!ok) return Error{"gen: could not build a connected floor plan"};
    assign_types();
    build_structure();
    for (size_t i = 0; i < rooms_.size(); ++i) furnish(static_cast<int32_t>(i));
    finalize_scene(scene_, p_.finalize);
    return std::move(scene_);
  }

 private:
  // ------------------------------------------------------------------- floor plan
  bool make_plan(int32_t n_rooms) {
    std::vector<Rect> rects = {{{0.0, 0.0}, {width_, depth_}}};
    const double min_side = p_.min_room_side;
    while (static_cast<int32_t>(rects.size()) < n_rooms) {
      // Largest splittable rectangle.
      int32_t best = -1;
      for (size_t i = 0; i < rects.size(); ++i) {
        const Rect& r = rects[i];
        if (std::max(r.w(), r.d()) < 2.0 * min_side) continue;
        if (best < 0 || r.area() > rects[static_cast<size_t>(best)].area()) {
          best = static_cast<int32_t>(i);
        }
      }
      if (best < 0) break;
      const Rect r = rects[static_cast<size_t>(best)];
      const bool split_x = r.w() >= r.d() ? (r.w() >= 2 * min_side) : (r.d() < 2 * min_side);
      const double len = split_x ? r.w() : r.d();
      double f = rng_.uniform(0.35, 0.65);
      f = std::clamp(f, min_side / len, 1.0 - min_side / len);
      const double cut = std::round((split_x ? r.lo.x() : r.lo.y()) * 10.0 + f * len * 10.0) / 10.0;
      Rect a = r, b = r;
      if (split_x) {
        a.hi.x() = cut;
        b.lo.x() = cut;
      } else {
        a.hi.y() = cut;
        b.lo.y() = cut;
      }
      if (std::min(split_x ? a.w() : a.d(), split_x ? b.w() : b.d()) < min_side - 1e-6) break;
      rects[static_cast<size_t>(best)] = a;
      rects.push_back(b);
    }
    rooms_.clear();
    for (size_t i = 0; i < rects.size(); ++i) {
      rooms_.push_back({rects[i], "room|" + std::to_string(i + 1), ""});
    }
    // Doors on a random spanning tree of the adjacency graph (+ some loops).
    const double need = p_.door_width + 2.0 * 0.4 + p_.wall_thickness;
    struct Edge {
      int32_t a, b;
      Shared s;
    };
    std::vector<Edge> edges;
    for (size_t i = 0; i < rooms_.size(); ++i) {
      for (size_t j = i + 1; j < rooms_.size(); ++j) {
        const auto s = shared_edge(rooms_[i].rect, rooms_[j].rect);
        if (s && s->length() >= need) {
          edges.push_back({static_cast<int32_t>(i), static_cast<int32_t>(j), *s});
        }
      }
    }
    rng_.shuffle(edges);
    std::vector<int32_t> parent(rooms_.size());
    std::iota(parent.begin(), parent.end(), 0);
    auto find = [&parent](int32_t x) {
      while (parent[static_cast<size_t>(x)] != x) x = parent[static_cast<size_t>(x)];
      return x;
    };
    doors_.clear();
    int32_t joined = 1;
    std::vector<Edge> extra;
    for (const Edge& e : edges) {
      const int32_t ra = find(e.a), rb = find(e.b);
      if (ra != rb) {
        parent[static_cast<size_t>(ra)] = rb;
        ++joined;
        add_door(e.a, e.b, e.s);
      } else {
        extra.push_back(e);
      }
    }
    if (joined != static_cast<int32_t>(rooms_.size())) return false;
    for (const Edge& e : extra) {
      if (rng_.chance(0.2)) add_door(e.a, e.b, e.s);
    }
    return true;
  }

  void add_door(int32_t a, int32_t b, const Shared& s) {
    const double margin = 0.4 + 0.5 * p_.wall_thickness + 0.5 * p_.door_width;
    PlanDoor d;
    d.r0 = a;
    d.r1 = b;
    d.vertical = s.vertical;
    d.line = s.line;
    d.center = rng_.uniform(s.s0 + margin, s.s1 - margin);
    doors_.push_back(d);
  }

  void assign_types() {
    std::vector<size_t> order(rooms_.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [this](size_t x, size_t y) {
      return rooms_[x].rect.area() > rooms_[y].rect.area();
    });
    std::vector<std::string> types;
    if (p_.style == "office") {
      types = {"OpenOffice", "MeetingRoom", "Kitchen", "Office", "Office", "Office", "Office"};
    } else if (p_.style == "apartment") {
      types = {"LivingRoom", "Bedroom", "Kitchen", "Bedroom", "Office", "Bedroom", "Office"};
    } else {
      types = {"LivingRoom", "Kitchen", "Bedroom", "DiningRoom", "Bedroom", "Office", "Bedroom"};
    }
    // Smallest room is a bathroom when there are >= 3 rooms.
    for (size_t k = 0; k < order.size(); ++k) {
      std::string t = k < types.size() ? types[k] : "Bedroom";
      if (order.size() >= 3 && k + 1 == order.size()) t = "Bathroom";
      rooms_[order[k]].type = t;
    }
  }

  // ------------------------------------------------------------------- structure
  void add_structure(const OrientedBox& b, SurfaceKind k) {
    scene_.structure.push_back(b);
    scene_.structure_kind.push_back(k);
  }

  void build_structure() {
    const double t = p_.wall_thickness;
    for (const auto& r : rooms_) {
      Room room;
      room.id = r.id;
      room.type = r.type;
      room.floor_polygon = {
          r.rect.lo, {r.rect.hi.x(), r.rect.lo.y()}, r.rect.hi, {r.rect.lo.x(), r.rect.hi.y()}};
      room.ceiling_height = ceiling_;
      std::vector<StructurePiece> pieces;
      add_floor_and_ceiling(room.floor_polygon, ceiling_, 0.1, pieces);
      for (const auto& p : pieces) add_structure(p.box, p.kind);
      scene_.rooms.push_back(room);
    }
    // Wall lines: union of room edge intervals per line.
    struct Line {
      bool vertical;
      double c;
      std::vector<std::pair<double, double>> iv;
    };
    std::map<std::pair<int, long>, Line> lines;
    auto add_iv = [&lines](bool vertical, double c, double s0, double s1) {
      auto& l = lines[{vertical ? 1 : 0, std::lround(c * 1000.0)}];
      l.vertical = vertical;
      l.c = c;
      l.iv.push_back({s0, s1});
    };
    for (const auto& r : rooms_) {
      add_iv(true, r.rect.lo.x(), r.rect.lo.y(), r.rect.hi.y());
      add_iv(true, r.rect.hi.x(), r.rect.lo.y(), r.rect.hi.y());
      add_iv(false, r.rect.lo.y(), r.rect.lo.x(), r.rect.hi.x());
      add_iv(false, r.rect.hi.y(), r.rect.lo.x(), r.rect.hi.x());
    }
    for (auto& [key, line] : lines) {
      std::sort(line.iv.begin(), line.iv.end());
      std::vector<std::pair<double, double>> merged;
      for (const auto& iv : line.iv) {
        if (!merged.empty() && iv.first <= merged.back().second + 1e-6) {
          merged.back().second = std::max(merged.back().second, iv.second);
        } else {
          merged.push_back(iv);
        }
      }
      const bool exterior = line.vertical
                                ? (std::abs(line.c) < 1e-6 || std::abs(line.c - width_) < 1e-6)
                                : (std::abs(line.c) < 1e-6 || std::abs(line.c - depth_) < 1e-6);
      for (const auto& [s0, s1] : merged) {
        WallSpec w;
        const double a0 = s0 - 0.5 * t, a1 = s1 + 0.5 * t;
        w.a = line.vertical ? Eigen::Vector2d(line.c, a0) : Eigen::Vector2d(a0, line.c);
        w.b = line.vertical ? Eigen::Vector2d(line.c, a1) : Eigen::Vector2d(a1, line.c);
        w.height = ceiling_;
        w.thickness = t;
        for (const auto& d : doors_) {
          if (d.vertical != line.vertical || std::abs(d.line - line.c) > 1e-6) continue;
          if (d.center < s0 || d.center > s1) continue;
          WallHole h;
          h.u0 = d.center - 0.5 * p_.door_width - a0;
          h.u1 = d.center + 0.5 * p_.door_width - a0;
          h.v0 = 0.0;
          h.v1 = p_.door_height;
          h.kind = WallHole::Kind::kDoor;
          w.holes.push_back(h);
          add_door_record(d, line.vertical, line.c);
        }
        if (exterior) add_windows(line.vertical, line.c, a0, w);
        for (const auto& piece : build_wall(w)) add_structure(piece.box, piece.kind);
        walls_.push_back(w);
      }
    }
  }

  void add_door_record(const PlanDoor& d, bool vertical, double c) {
    Doorway dw;
    dw.id = "door|" + rooms_[static_cast<size_t>(d.r0)].id.substr(5) + "|" +
            rooms_[static_cast<size_t>(d.r1)].id.substr(5);
    dw.room0 = rooms_[static_cast<size_t>(d.r0)].id;
    dw.room1 = rooms_[static_cast<size_t>(d.r1)].id;
    const double u0 = d.center - 0.5 * p_.door_width, u1 = d.center + 0.5 * p_.door_width;
    dw.a = vertical ? Eigen::Vector2d(c, u0) : Eigen::Vector2d(u0, c);
    dw.b = vertical ? Eigen::Vector2d(c, u1) : Eigen::Vector2d(u1, c);
    dw.width = p_.door_width;
    dw.height = p_.door_height;
    scene_.doorways.push_back(dw);
    // Keep the doorway and 1 m on each side free of furniture.
    const double t = p_.wall_thickness;
    const Eigen::Vector2d mid = 0.5 * (dw.a + dw.b);
    const Eigen::Vector3d size = vertical ? Eigen::Vector3d(2.0 + t, p_.door_width + 0.3, ceiling_)
                                          : Eigen::Vector3d(p_.door_width + 0.3, 2.0 + t, ceiling_);
    keepouts_.push_back(
        OrientedBox::FromCenterSizeYaw({mid.x(), mid.y(), 0.5 * ceiling_}, size, 0));
  }

  void add_windows(bool vertical, double c, double a0, WallSpec& w) {
    const double t = p_.wall_thickness;
    for (const auto& r : rooms_) {
      // The room's edge on this exterior line.
      double e0 = 0, e1 = 0;
      if (vertical && (std::abs(r.rect.lo.x() - c) < 1e-6 || std::abs(r.rect.hi.x() - c) < 1e-6)) {
        e0 = r.rect.lo.y();
        e1 = r.rect.hi.y();
      } else if (!vertical &&
                 (std::abs(r.rect.lo.y() - c) < 1e-6 || std::abs(r.rect.hi.y() - c) < 1e-6)) {
        e0 = r.rect.lo.x();
        e1 = r.rect.hi.x();
      } else {
        continue;
      }
      if (e1 - e0 < 2.4 || !rng_.chance(r.type == "Bathroom" ? 0.3 : 0.7)) continue;
      const double ww = rng_.uniform(0.9, std::min(1.8, e1 - e0 - 1.4));
      const double cc = rng_.uniform(e0 + 0.7 + 0.5 * ww, e1 - 0.7 - 0.5 * ww);
      WallHole h;
      h.u0 = cc - 0.5 * ww - a0;
      h.u1 = cc + 0.5 * ww - a0;
      h.v0 = 0.9;
      h.v1 = std::min(2.1, ceiling_ - 0.3);
      h.kind = WallHole::Kind::kWindow;
      w.holes.push_back(h);
      // Keep-out in front of the window (inside the house; both sides are harmless).
      const double depth = 2.0 * 0.3 + t;
      const Eigen::Vector3d size = vertical ? Eigen::Vector3d(depth, ww, h.v1 - h.v0)
                                            : Eigen::Vector3d(ww, depth, h.v1 - h.v0);
      const Eigen::Vector3d center = vertical ? Eigen::Vector3d(c, cc, 0.5 * (h.v0 + h.v1))
                                              : Eigen::Vector3d(cc, c, 0.5 * (h.v0 + h.v1));
      keepouts_.push_back(OrientedBox::FromCenterSizeYaw(center, size, 0));
    }
  }

  // ------------------------------------------------------------------- placement
  Rect inner(int32_t room) const {
    return rooms_[static_cast<size_t>(room)].rect.inset(0.5 * p_.wall_thickness);
  }

  bool fits(const OrientedBox& b, int32_t room) const {
    const AxisAlignedBox a = aabb_of(b);
    const Rect in = inner(room);
    if (a.min.x() < in.lo.x() - 1e-6 || a.min.y() < in.lo.y() - 1e-6 ||
        a.max.x() > in.hi.x() + 1e-6 || a.max.y() > in.hi.y() + 1e-6 || a.min.z() < -1e-6 ||
        a.max.z() > ceiling_ - 0.05) {
      return false;
    }
    for (size_t i = 0; i < scene_.structure.size(); ++i) {
      const SurfaceKind k = scene_.structure_kind[i];
      if (k == SurfaceKind::kFloor || k == SurfaceKind::kCeiling) continue;
      if (overlaps(b, scene_.structure[i], kTol)) return false;
    }
    for (const auto& k : keepouts_) {
      if (overlaps(b, k, kTol)) return false;
    }
    for (const auto& o : scene_.objects) {
      if (overlaps(b, o.bounds, kTol)) return false;
    }
    return true;
  }

  // Adds the object if it fits; returns its instance id or 0.
  int32_t place(int32_t room, const std::string& category, const OrientedBox& b) {
    if (!fits(b, room)) return 0;
    SceneObject o;
    o.instance_id = static_cast<int32_t>(scene_.objects.size()) + 1;
    o.category = category;
    const FurnitureTemplate t = template_for_category(category);
    o.asset_id = "sage_gen_" + category;
    o.source_id = category + "|" + rooms_[static_cast<size_t>(room)].id.substr(5) + "|" +
                  std::to_string(++counter_);
    o.bounds = b;
    o.parts = make_parts(t, b);
    scene_.objects.push_back(std::move(o));
    return scene_.objects.back().instance_id;
  }

  // Box against side `side` of the room, back to the wall, at fraction `f` along it.
  std::optional<OrientedBox> wall_box(int32_t room, int side, double f, const Eigen::Vector3d& size,
                                      double z0, double gap) const {
    const Rect in = inner(room);
    const bool along_x = side < 2;
    const double lo = along_x ? in.lo.x() : in.lo.y();
    const double hi = along_x ? in.hi.x() : in.hi.y();
    const double span = hi - lo - size.x();
    if (span < 0) return std::nullopt;
    const double s = lo + 0.5 * size.x() + f * span;
    const double off = gap + 0.5 * size.y();
    Eigen::Vector2d c;
    switch (side) {
      case 0:
        c = {s, in.lo.y() + off};
        break;
      case 1:
        c = {s, in.hi.y() - off};
        break;
      case 2:
        c = {in.lo.x() + off, s};
        break;
      default:
        c = {in.hi.x() - off, s};
        break;
    }
    return OrientedBox::FromCenterSizeYaw({c.x(), c.y(), z0 + 0.5 * size.z()}, size,
                                          kSideYaw[static_cast<size_t>(side)]);
  }

  // Tries random wall positions; returns the instance id (0 on failure).
  int32_t against_wall(int32_t room, const std::string& cat, const Eigen::Vector3d& size,
                       double z0 = 0.0, double gap = 0.02, int side = -1) {
    for (int attempt = 0; attempt < 40; ++attempt) {
      const int s = side >= 0 ? side : rng_.integer(0, 3);
      const auto b = wall_box(room, s, rng_.uniform(0.0, 1.0), size, z0, gap);
      if (!b) continue;
      if (const int32_t id = place(room, cat, *b)) return id;
    }
    return 0;
  }

  int32_t on_wall(int32_t room, const std::string& cat, const Eigen::Vector3d& size, double zc) {
    return against_wall(room, cat, size, zc - 0.5 * size.z(), 0.0);
  }

  int32_t in_corner(int32_t room, const std::string& cat, const Eigen::Vector3d& size) {
    const Rect in = inner(room);
    for (int attempt = 0; attempt < 12; ++attempt) {
      const int k = rng_.integer(0, 3);
      const double g = 0.05;
      const double x = (k & 1) ? in.hi.x() - g - 0.5 * size.x() : in.lo.x() + g + 0.5 * size.x();
      const double y = (k & 2) ? in.hi.y() - g - 0.5 * size.y() : in.lo.y() + g + 0.5 * size.y();
      const auto b = OrientedBox::FromCenterSizeYaw({x, y, 0.5 * size.z()}, size, 0.0);
      if (const int32_t id = place(room, cat, b)) return id;
    }
    return 0;
  }

  const SceneObject& obj(int32_t id) const { return scene_.objects[static_cast<size_t>(id - 1)]; }

  // Box in the frame of object `id` (offset in its local x/y, z bottom), yaw relative.
  OrientedBox relative(int32_t id, double dx, double dy, double z0, const Eigen::Vector3d& size,
                       double dyaw) const {
    const OrientedBox b = obj(id).bounds;
    const double yaw = std::atan2(b.R_world_box(1, 0), b.R_world_box(0, 0));
    const Eigen::Vector3d c = b.center + b.R_world_box * Eigen::Vector3d(dx, dy, 0.0);
    return OrientedBox::FromCenterSizeYaw({c.x(), c.y(), z0 + 0.5 * size.z()}, size, yaw + dyaw);
  }

  Eigen::Vector3d jitter(double w, double d, double h, double j = 0.08) {
    return {w * rng_.uniform(1.0 - j, 1.0 + j), d * rng_.uniform(1.0 - j, 1.0 + j),
            h * rng_.uniform(1.0 - 0.5 * j, 1.0 + 0.5 * j)};
  }

  int32_t count(double base) {
    const double x = base * p_.furniture_density;
    const int32_t n = static_cast<int32_t>(x);
    return n + (rng_.chance(x - n) ? 1 : 0);
  }

  // Table in the room centre area with chairs around it.
  void dining_set(int32_t room, const Eigen::Vector3d& table_size, int32_t max_chairs,
                  const std::string& table_cat = "DiningTable") {
    const Rect in = inner(room);
    const Eigen::Vector3d chair(0.46, 0.5, 0.9);
    const bool long_x = in.w() >= in.d();
    Eigen::Vector3d ts = table_size;
    const double yaw = long_x ? 0.0 : 0.5 * kPi;
    const double need_x = (long_x ? ts.x() : ts.y()) + 2 * (chair.y() + 0.45);
    const double need_y = (long_x ? ts.y() : ts.x()) + 2 * (chair.y() + 0.45);
    if (in.w() < need_x - 1.0 || in.d() < need_y - 0.2) {
      ts.x() = std::max(0.9, ts.x() * 0.75);
    }
    int32_t table = 0;
    for (int attempt = 0; attempt < 30 && table == 0; ++attempt) {
      const double mx = std::min(0.5 * in.w(), 0.5 * (long_x ? ts.x() : ts.y()) + 0.9);
      const double my = std::min(0.5 * in.d(), 0.5 * (long_x ? ts.y() : ts.x()) + 0.9);
      const double x = rng_.uniform(in.lo.x() + mx, std::max(in.lo.x() + mx, in.hi.x() - mx));
      const double y = rng_.uniform(in.lo.y() + my, std::max(in.lo.y() + my, in.hi.y() - my));
      table = place(room, table_cat, OrientedBox::FromCenterSizeYaw({x, y, 0.5 * ts.z()}, ts, yaw));
    }
    if (table == 0) return;
    int32_t placed = 0;
    const int32_t per_side = std::max(1, static_cast<int32_t>((ts.x() - 0.1) / 0.62));
    const double off_y = 0.5 * ts.y() + 0.04 + 0.5 * chair.y();
    for (int side = 0; side < 2; ++side) {
      for (int32_t i = 0; i < per_side && placed < max_chairs; ++i) {
        const double dx = -0.5 * ts.x() + ts.x() * (i + 0.5) / per_side;
        // Chair front (+y) faces the table.
        const double dy = side == 0 ? -off_y : off_y;
        const OrientedBox b =
            relative(table, dx, dy, 0.0, jitter(chair.x(), chair.y(), chair.z(), 0.04),
                     side == 0 ? 0.0 : kPi);
        if (place(room, "Chair", b) != 0) ++placed;
      }
    }
    const double off_x = 0.5 * ts.x() + 0.04 + 0.5 * chair.y();
    for (int end = 0; end < 2 && placed < max_chairs; ++end) {
      if (ts.y() < 0.8 || !rng_.chance(0.6)) continue;
      const OrientedBox b = relative(table, end == 0 ? -off_x : off_x, 0.0, 0.0, chair,
                                     end == 0 ? -0.5 * kPi : 0.5 * kPi);
      if (place(room, "Chair", b) != 0) ++placed;
    }
  }

  // Desk against a wall with a chair in front of it.
  void desk_set(int32_t room, bool with_chair = true) {
    const int32_t desk = against_wall(room, "Desk", jitter(1.3, 0.65, 0.75));
    if (desk == 0 || !with_chair) return;
    const OrientedBox d = obj(desk).bounds;
    const Eigen::Vector3d chair(0.5, 0.5, 0.95);
    place(room, "Chair",
          relative(desk, 0.0, d.half_extents.y() + 0.08 + 0.5 * chair.y(), 0.0, chair, kPi));
  }

  void pictures(int32_t room, int32_t n) {
    for (int32_t i = 0; i < n; ++i) {
      on_wall(room, "Picture", {rng_.uniform(0.45, 1.1), 0.03, rng_.uniform(0.35, 0.8)},
              rng_.uniform(1.45, 1.7));
    }
  }

  void furnish(int32_t room) {
    const std::string& type = rooms_[static_cast<size_t>(room)].type;
    const double area = rooms_[static_cast<size_t>(room)].rect.area();
    if (type == "LivingRoom") {
      const int32_t sofa = against_wall(room, "Sofa", jitter(2.1, 0.9, 0.85));
      if (sofa != 0) {
        const OrientedBox s = obj(sofa).bounds;
        const Eigen::Vector3d ct = jitter(1.1, 0.6, 0.45);
        place(room, "CoffeeTable",
              relative(sofa, 0.0, s.half_extents.y() + 0.45 + 0.5 * ct.y(), 0.0, ct, 0.0));
      }
      const int32_t stand = against_wall(room, "TVStand", jitter(1.4, 0.45, 0.55));
      if (stand != 0) {
        const OrientedBox st = obj(stand).bounds;
        place(
            room, "TV",
            relative(stand, 0.0, 0.0, 2.0 * st.half_extents.z(), jitter(1.1, 0.22, 0.7, 0.1), 0.0));
      }
      for (int32_t i = 0; i < count(1.5); ++i)
        against_wall(room, "ArmChair", jitter(0.85, 0.85, 0.9));
      against_wall(room, rng_.chance(0.5) ? "Bookcase" : "Shelf", jitter(0.9, 0.35, 1.8));
      for (int32_t i = 0; i < count(1.5); ++i)
        in_corner(room, "Plant", jitter(0.45, 0.45, 1.0, 0.2));
      in_corner(room, "Lamp", jitter(0.4, 0.4, 1.6));
      pictures(room, count(2.5));
      if (area > 28.0) dining_set(room, jitter(1.6, 0.9, 0.75), 6);
    } else if (type == "Kitchen") {
      against_wall(room, "Counter", {std::min(2.6, inner(room).w() - 0.4), 0.62, 0.92});
      against_wall(room, "Fridge", jitter(0.8, 0.72, 1.8, 0.05));
      against_wall(room, "Stove", {0.76, 0.65, 0.92});
      if (rng_.chance(0.5)) against_wall(room, "Cabinet", jitter(0.8, 0.45, 0.9));
      if (area > 9.0) dining_set(room, jitter(1.2, 0.8, 0.75), 4);
      pictures(room, count(0.7));
      if (rng_.chance(0.5)) in_corner(room, "Plant", jitter(0.4, 0.4, 0.8, 0.2));
    } else if (type == "DiningRoom") {
      dining_set(room, jitter(1.8, 0.95, 0.75), 8);
      against_wall(room, rng_.chance(0.5) ? "Cabinet" : "Shelf", jitter(1.0, 0.45, 1.0));
      pictures(room, count(2.0));
      in_corner(room, "Plant", jitter(0.45, 0.45, 1.1, 0.2));
      if (rng_.chance(0.5)) in_corner(room, "Lamp", jitter(0.4, 0.4, 1.6));
    } else if (type == "Bedroom") {
      const bool dbl = area > 11.0;
      const int32_t bed = against_wall(room, "Bed", jitter(dbl ? 1.6 : 1.0, 2.05, 1.0, 0.04));
      if (bed != 0) {
        const OrientedBox b = obj(bed).bounds;
        const Eigen::Vector3d ns = jitter(0.45, 0.4, 0.55);
        const double wall_off = -b.half_extents.y() + 0.5 * ns.y();
        for (const double sgn : {-1.0, 1.0}) {
          if (!rng_.chance(0.8)) continue;
          place(room, "SideTable",
                relative(bed, sgn * (b.half_extents.x() + 0.05 + 0.5 * ns.x()), wall_off, 0.0, ns,
                         0.0));
        }
      }
      const int32_t dresser = against_wall(room, "Dresser", jitter(1.1, 0.5, 0.9));
      if (dresser != 0 && rng_.chance(0.7)) {
        // Mirror above the dresser.
        const OrientedBox d = obj(dresser).bounds;
        const Eigen::Vector3d m(0.6, 0.03, 0.8);
        place(room, "Mirror", relative(dresser, 0.0, -d.half_extents.y() + 0.015, 1.15, m, 0.0));
      } else {
        on_wall(room, "Mirror", {0.5, 0.03, 1.2}, 1.3);
      }
      pictures(room, count(1.5));
      if (rng_.chance(0.6)) against_wall(room, "Shelf", jitter(0.8, 0.35, 1.6));
      if (rng_.chance(0.5)) against_wall(room, "Chair", {0.46, 0.5, 0.9});
      if (rng_.chance(0.5)) in_corner(room, "Plant", jitter(0.4, 0.4, 0.9, 0.2));
      if (rng_.chance(0.5)) in_corner(room, "Lamp", jitter(0.35, 0.35, 1.5));
    } else if (type == "Bathroom") {
      against_wall(room, "Toilet", {0.42, 0.7, 0.8});
      const int32_t sink = against_wall(room, "Sink", {0.6, 0.48, 0.85});
      if (sink != 0) {
        const OrientedBox s = obj(sink).bounds;
        place(room, "Mirror",
              relative(sink, 0.0, -s.half_extents.y() + 0.015, 1.25, {0.55, 0.03, 0.75}, 0.0));
      }
      if (area > 5.5 && p_.style != "office") against_wall(room, "Bathtub", {1.7, 0.75, 0.55});
      if (rng_.chance(0.5)) against_wall(room, "Shelf", {0.6, 0.3, 1.2});
    } else if (type == "Office") {
      desk_set(room);
      if (area > 10.0 && rng_.chance(0.6)) desk_set(room);
      against_wall(room, "Bookcase", jitter(0.9, 0.32, 1.9));
      if (rng_.chance(0.6)) against_wall(room, "Shelf", jitter(0.9, 0.35, 1.4));
      if (rng_.chance(0.5)) against_wall(room, "Cabinet", jitter(0.5, 0.6, 1.3));
      in_corner(room, "Plant", jitter(0.45, 0.45, 1.0, 0.2));
      pictures(room, count(1.0));
      if (rng_.chance(0.5)) in_corner(room, "Lamp", jitter(0.35, 0.35, 1.5));
    } else if (type == "OpenOffice") {
      const int32_t desks = std::clamp(static_cast<int32_t>(area / 7.0), 3, 6);
      for (int32_t i = 0; i < desks; ++i) desk_set(room);
      for (int32_t i = 0; i < 2; ++i) against_wall(room, "Shelf", jitter(0.9, 0.38, 1.8));
      against_wall(room, "Cabinet", jitter(0.8, 0.5, 1.1));
      for (int32_t i = 0; i < 2; ++i) in_corner(room, "Plant", jitter(0.5, 0.5, 1.2, 0.2));
      on_wall(room, "Whiteboard", {1.6, 0.03, 1.0}, 1.5);
      pictures(room, count(1.5));
    } else if (type == "MeetingRoom") {
      dining_set(room, {2.2, 1.1, 0.75}, 8);
      on_wall(room, "TV", {1.4, 0.08, 0.8}, 1.6);
      on_wall(room, "Whiteboard", {1.5, 0.03, 1.0}, 1.5);
      in_corner(room, "Plant", jitter(0.45, 0.45, 1.0, 0.2));
      pictures(room, count(0.8));
    }
  }

  Rng rng_;
  GenParams p_;
  double width_ = 0, depth_ = 0, ceiling_ = 0;
  std::vector<PlanRoom> rooms_;
  std::vector<PlanDoor> doors_;
  std::vector<WallSpec> walls_;
  std::vector<OrientedBox> keepouts_;
  Scene scene_;
  int32_t counter_ = 0;
};

}  // namespace

Result<Scene> generate_house(uint64_t seed, const GenParams& params) {
  Generator g(seed, params);
  Result<Scene> s = g.run();
  if (s.ok()) s->name = "gen:" + std::to_string(seed);
  return s;
}

std::vector<std::string> builtin_scene_names() { return {"apartment", "house", "office"}; }

Result<Scene> builtin_scene(std::string_view name) {
  GenParams p;
  uint64_t seed = 0;
  if (name == "apartment") {
    p.style = "apartment";
    p.width = 11.2;
    p.depth = 10.0;
    p.ceiling = 2.6;
    p.rooms = 5;
    seed = 101;
  } else if (name == "house") {
    p.style = "house";
    p.width = 12.0;
    p.depth = 9.5;
    p.ceiling = 2.7;
    p.rooms = 6;
    seed = 202;
  } else if (name == "office") {
    p.style = "office";
    p.width = 12.5;
    p.depth = 9.0;
    p.ceiling = 2.8;
    p.rooms = 5;
    seed = 303;
  } else {
    return Error{"unknown builtin scene '" + std::string(name) + "'"};
  }
  Result<Scene> s = generate_house(seed, p);
  if (s.ok()) s->name = "builtin:" + std::string(name);
  return s;
}

}  // namespace sage::sim
