#include "sim/scene/procthor.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "sim/scene/furniture.h"
#include "sim/scene/geometry.h"

namespace sage::sim {
namespace {

using nlohmann::json;

// Thrown inside this file only; converted to Error at the API boundary.
struct LoadError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class JsonReader {
 public:
  explicit JsonReader(std::string origin) : origin_(std::move(origin)) {}

  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw LoadError(origin_ + ": JSON path " + (path.empty() ? "/" : path) + ": " + what);
  }
  const json& member(const json& j, const std::string& path, const char* key) const {
    if (!j.is_object()) fail(path, "expected an object");
    const auto it = j.find(key);
    if (it == j.end()) fail(path + "/" + key, "missing");
    return *it;
  }
  const json* optional(const json& j, const char* key) const {
    if (!j.is_object()) return nullptr;
    const auto it = j.find(key);
    return it == j.end() || it->is_null() ? nullptr : &*it;
  }
  double number(const json& j, const std::string& path, const char* key) const {
    const json& v = member(j, path, key);
    if (!v.is_number()) fail(path + "/" + key, "expected a number");
    return v.get<double>();
  }
  std::string string(const json& j, const std::string& path, const char* key) const {
    const json& v = member(j, path, key);
    if (!v.is_string()) fail(path + "/" + key, "expected a string");
    return v.get<std::string>();
  }
  const json& array(const json& j, const std::string& path, const char* key) const {
    const json& v = member(j, path, key);
    if (!v.is_array()) fail(path + "/" + key, "expected an array");
    return v;
  }
  Eigen::Vector3d xyz(const json& j, const std::string& path, const char* key) const {
    const json& v = member(j, path, key);
    const std::string p = path + "/" + key;
    return {number(v, p, "x"), number(v, p, "y"), number(v, p, "z")};
  }
  const std::string& origin() const { return origin_; }

 private:
  std::string origin_;
};

std::string read_file(const std::string& path, const char* what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw LoadError("cannot open " + std::string(what) + " '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

json parse_json(std::string_view text, const std::string& origin) {
  try {
    return json::parse(text.begin(), text.end());
  } catch (const json::parse_error& e) {
    throw LoadError(origin + ": malformed JSON: " + e.what());
  }
}

std::string lower_alnum(std::string_view s) {
  std::string out;
  for (char c : s) {
    if (std::isalnum(static_cast<unsigned char>(c)) != 0) {
      out.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
    }
  }
  return out;
}

// Best-effort category for an object without a database entry: the id prefix
// ("Chair|3|0|1" -> "Chair") if it is a known ProcTHOR type, else the longest known
// ProcTHOR type whose name occurs in the asset id ("RoboTHOR_dining_table_x" -> DiningTable).
std::optional<std::string> guess_category(const CategoryTable& table, const std::string& id,
                                          const std::string& asset_id) {
  const std::string prefix = id.substr(0, id.find('|'));
  if (auto c = table.from_procthor_type(prefix)) return c;
  const std::string hay = lower_alnum(asset_id) + " " + lower_alnum(prefix);
  std::optional<std::string> best;
  size_t best_len = 0;
  for (const auto& cat : table.categories()) {
    for (const auto& t : cat.procthor_types) {
      const std::string needle = lower_alnum(t);
      if (needle.size() > best_len && hay.find(needle) != std::string::npos) {
        best = cat.name;
        best_len = needle.size();
      }
    }
  }
  return best;
}

struct WallRecord {
  std::string id;
  std::string room_id;
  Eigen::Vector2d a, b;
  double z0 = 0.0, height = 0.0;
  bool empty = false;
  bool exterior = false;
};

std::string wall_key(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  auto r = [](double v) { return std::to_string(std::lround(v * 1000.0)); };
  std::string ka = r(a.x()) + "," + r(a.y());
  std::string kb = r(b.x()) + "," + r(b.y());
  if (kb < ka) std::swap(ka, kb);
  return ka + "|" + kb;
}

class Loader {
 public:
  Loader(const JsonReader& r, const AssetDatabase* db, const ProcthorOptions& o)
      : r_(r),
        db_(db),
        opt_(o),
        table_(o.categories != nullptr ? *o.categories : CategoryTable::default_table()) {}

  Scene run(const json& house) {
    if (!house.is_object()) r_.fail("", "expected the house object");
    read_walls(house);
    read_rooms(house);
    build_walls(house);
    const json& objects = r_.array(house, "", "objects");
    for (size_t i = 0; i < objects.size(); ++i) {
      read_object(objects[i], "/objects/" + std::to_string(i), 0);
    }
    if (db_ == nullptr && sized_from_table_ > 0) {
      scene_.warnings.push_back("no asset database: " + std::to_string(sized_from_table_) +
                                " objects sized from the category table");
    }
    if (scene_.unknown_asset_count > 0) {
      scene_.warnings.push_back(std::to_string(scene_.unknown_asset_count) +
                                " objects with unknown assetId/type sized by fallback");
    }
    return std::move(scene_);
  }

 private:
  void read_walls(const json& house) {
    const json& walls = r_.array(house, "", "walls");
    for (size_t i = 0; i < walls.size(); ++i) {
      const std::string path = "/walls/" + std::to_string(i);
      const json& w = walls[i];
      WallRecord rec;
      rec.id = r_.string(w, path, "id");
      if (const json* room = r_.optional(w, "roomId"); room != nullptr && room->is_string()) {
        rec.room_id = room->get<std::string>();
      }
      rec.exterior = rec.id.find("exterior") != std::string::npos;
      if (const json* e = r_.optional(w, "empty"); e != nullptr && e->is_boolean()) {
        rec.empty = e->get<bool>();
      }
      const json& poly = r_.array(w, path, "polygon");
      if (poly.size() < 2) r_.fail(path + "/polygon", "expected >= 2 points");
      double ymin = 1e18, ymax = -1e18;
      bool have_b = false;
      for (size_t k = 0; k < poly.size(); ++k) {
        const std::string pp = path + "/polygon/" + std::to_string(k);
        const double x = r_.number(poly[k], pp, "x");
        const double y = r_.number(poly[k], pp, "y");
        const double z = r_.number(poly[k], pp, "z");
        ymin = std::min(ymin, y);
        ymax = std::max(ymax, y);
        const Eigen::Vector2d p(x, z);
        if (k == 0) {
          rec.a = p;
        } else if (!have_b && (p - rec.a).norm() > 1e-6) {
          rec.b = p;
          have_b = true;
        }
      }
      if (!have_b) r_.fail(path + "/polygon", "degenerate wall (all points on one vertical)");
      rec.z0 = ymin;
      rec.height = ymax - ymin;
      index_[rec.id] = walls_.size();
      walls_.push_back(rec);
    }
  }

  void read_rooms(const json& house) {
    const json& rooms = r_.array(house, "", "rooms");
    double global_h = 0.0;
    for (const auto& w : walls_) global_h = std::max(global_h, w.height);
    if (global_h <= 0.0) global_h = opt_.default_ceiling;
    for (size_t i = 0; i < rooms.size(); ++i) {
      const std::string path = "/rooms/" + std::to_string(i);
      const json& j = rooms[i];
      Room room;
      room.id = r_.string(j, path, "id");
      if (const json* t = r_.optional(j, "roomType"); t != nullptr && t->is_string()) {
        room.type = t->get<std::string>();
      }
      const json& poly = r_.array(j, path, "floorPolygon");
      if (poly.size() < 3) r_.fail(path + "/floorPolygon", "expected >= 3 points");
      for (size_t k = 0; k < poly.size(); ++k) {
        const std::string pp = path + "/floorPolygon/" + std::to_string(k);
        room.floor_polygon.emplace_back(r_.number(poly[k], pp, "x"), r_.number(poly[k], pp, "z"));
      }
      if (polygon_area(room.floor_polygon) < 0) {
        std::reverse(room.floor_polygon.begin(), room.floor_polygon.end());
      }
      double h = 0.0;
      for (const auto& w : walls_) {
        if (w.room_id == room.id) h = std::max(h, w.z0 + w.height);
      }
      room.ceiling_height = h > 0.0 ? h : global_h;
      std::vector<StructurePiece> pieces;
      add_floor_and_ceiling(room.floor_polygon, room.ceiling_height, opt_.slab_thickness, pieces);
      for (const auto& p : pieces) add_structure(p);
      scene_.rooms.push_back(std::move(room));
    }
  }

  void add_structure(const StructurePiece& p) {
    scene_.structure.push_back(p.box);
    scene_.structure_kind.push_back(p.kind);
  }

  void build_walls(const json& house) {
    // Group coincident wall sides.
    std::map<std::string, std::vector<size_t>> groups;
    std::vector<std::string> order;
    for (size_t i = 0; i < walls_.size(); ++i) {
      const std::string key = wall_key(walls_[i].a, walls_[i].b);
      if (groups.count(key) == 0) order.push_back(key);
      groups[key].push_back(i);
    }
    std::map<std::string, WallSpec> specs;
    std::map<std::string, bool> solid;
    std::map<std::string, std::string> rep_id;
    for (const auto& key : order) {
      const auto& members = groups[key];
      size_t rep = members.front();
      for (size_t m : members) {
        if (!walls_[m].exterior && !walls_[m].empty) {
          rep = m;
          break;
        }
      }
      bool any_solid = false;
      double height = 0.0, z0 = 1e18;
      for (size_t m : members) {
        any_solid = any_solid || !walls_[m].empty;
        height = std::max(height, walls_[m].z0 + walls_[m].height);
        z0 = std::min(z0, walls_[m].z0);
      }
      WallSpec spec;
      spec.a = walls_[rep].a;
      spec.b = walls_[rep].b;
      spec.z0 = z0;
      spec.height = height - z0;
      spec.thickness = opt_.wall_thickness;
      specs[key] = spec;
      solid[key] = any_solid;
    }
    // Holes.
    for (const char* section : {"doors", "windows"}) {
      const json* list = r_.optional(house, section);
      if (list == nullptr) continue;
      if (!list->is_array()) r_.fail(std::string("/") + section, "expected an array");
      const bool is_door = std::string(section) == "doors";
      for (size_t i = 0; i < list->size(); ++i) {
        const std::string path = std::string("/") + section + "/" + std::to_string(i);
        const json& d = (*list)[i];
        const std::string id = r_.string(d, path, "id");
        const std::string wall0 = r_.string(d, path, "wall0");
        std::string wall1;
        if (const json* w1 = r_.optional(d, "wall1"); w1 != nullptr && w1->is_string()) {
          wall1 = w1->get<std::string>();
        }
        const auto it = index_.find(wall0);
        if (it == index_.end()) r_.fail(path + "/wall0", "unknown wall '" + wall0 + "'");
        const WallRecord& w0 = walls_[it->second];
        const json& hole = r_.array(d, path, "holePolygon");
        if (hole.size() < 2) r_.fail(path + "/holePolygon", "expected 2 points");
        const double hx0 = r_.number(hole[0], path + "/holePolygon/0", "x");
        const double hy0 = r_.number(hole[0], path + "/holePolygon/0", "y");
        const double hx1 = r_.number(hole[1], path + "/holePolygon/1", "x");
        const double hy1 = r_.number(hole[1], path + "/holePolygon/1", "y");
        const std::string key = wall_key(w0.a, w0.b);
        WallSpec& spec = specs[key];
        const double length = (spec.b - spec.a).norm();
        WallHole h;
        h.u0 = std::min(hx0, hx1);
        h.u1 = std::max(hx0, hx1);
        if ((w0.a - spec.a).norm() > 1e-3) {  // representative runs the other way
          const double u0 = length - h.u1, u1 = length - h.u0;
          h.u0 = u0;
          h.u1 = u1;
        }
        h.v0 = std::min(hy0, hy1) + (w0.z0 - spec.z0);
        h.v1 = std::max(hy0, hy1) + (w0.z0 - spec.z0);
        std::string room0, room1;
        if (const json* r0 = r_.optional(d, "room0"); r0 != nullptr && r0->is_string()) {
          room0 = r0->get<std::string>();
        }
        if (const json* r1 = r_.optional(d, "room1"); r1 != nullptr && r1->is_string()) {
          room1 = r1->get<std::string>();
        }
        const bool exterior = wall0.find("exterior") != std::string::npos ||
                              wall1.find("exterior") != std::string::npos || room0 == room1;
        if (is_door) {
          h.kind = (exterior && opt_.close_exterior_doors) ? WallHole::Kind::kClosedDoor
                                                           : WallHole::Kind::kDoor;
          Doorway dw;
          dw.id = id;
          dw.room0 = room0;
          dw.room1 = exterior ? "exterior" : room1;
          const Eigen::Vector2d dir = (spec.b - spec.a) / std::max(length, 1e-9);
          dw.a = spec.a + dir * h.u0;
          dw.b = spec.a + dir * h.u1;
          dw.width = h.u1 - h.u0;
          dw.height = h.v1 - h.v0;
          dw.closed = h.kind == WallHole::Kind::kClosedDoor;
          scene_.doorways.push_back(dw);
        } else {
          h.kind = WallHole::Kind::kWindow;
        }
        spec.holes.push_back(h);
      }
    }
    for (const auto& key : order) {
      if (!solid[key]) continue;
      for (const auto& p : build_wall(specs[key])) add_structure(p);
    }
  }

  void read_object(const json& j, const std::string& path, int32_t parent) {
    SceneObject obj;
    obj.instance_id = static_cast<int32_t>(scene_.objects.size()) + 1;
    obj.parent_instance_id = parent;
    obj.asset_id = r_.string(j, path, "assetId");
    obj.source_id = r_.string(j, path, "id");
    const Eigen::Vector3d pos = r_.xyz(j, path, "position");
    Eigen::Vector3d rot = Eigen::Vector3d::Zero();
    if (r_.optional(j, "rotation") != nullptr) rot = r_.xyz(j, path, "rotation");

    Eigen::Vector3d size_enu;
    std::optional<std::string> category;
    const AssetDatabase::Asset* asset = db_ != nullptr ? db_->find(obj.asset_id) : nullptr;
    if (asset != nullptr) {
      size_enu = thor_size_to_enu(asset->size_thor);
      category = table_.from_procthor_type(asset->object_type);
      if (!category) category = asset->object_type;
    } else {
      if (db_ != nullptr) {
        ++scene_.unknown_asset_count;
        if (scene_.unknown_asset_count <= 5) {
          spdlog::warn(
              "{}: {}: assetId '{}' not in the asset database; using the category "
              "size table",
              r_.origin(), path, obj.asset_id);
        }
      } else {
        ++sized_from_table_;
      }
      category = guess_category(table_, obj.source_id, obj.asset_id);
      const std::optional<Eigen::Vector3d> typical =
          category ? table_.typical_size(*category) : std::nullopt;
      if (typical) {
        size_enu = *typical;
      } else {
        if (db_ == nullptr) ++scene_.unknown_asset_count;
        size_enu = Eigen::Vector3d::Constant(0.3);
        if (!category) category = obj.source_id.substr(0, obj.source_id.find('|'));
      }
    }
    obj.category = *category;
    obj.bounds.center = thor_to_enu(pos);
    obj.bounds.R_world_box = thor_euler_deg_to_enu(rot);
    obj.bounds.half_extents = 0.5 * size_enu;
    const FurnitureTemplate t = template_for_category(obj.category);
    const bool upright = std::abs(obj.bounds.R_world_box(2, 2)) > 0.999;
    if (opt_.compound_parts && upright && is_front_symmetric(t)) {
      obj.parts = make_parts(t, obj.bounds);
    } else {
      obj.parts = {obj.bounds};
    }
    const int32_t id = obj.instance_id;
    scene_.objects.push_back(std::move(obj));
    if (const json* children = r_.optional(j, "children")) {
      if (!children->is_array()) r_.fail(path + "/children", "expected an array");
      for (size_t i = 0; i < children->size(); ++i) {
        read_object((*children)[i], path + "/children/" + std::to_string(i), id);
      }
    }
  }

  const JsonReader& r_;
  const AssetDatabase* db_;
  const ProcthorOptions& opt_;
  const CategoryTable& table_;
  std::vector<WallRecord> walls_;
  std::map<std::string, size_t> index_;
  Scene scene_;
  int32_t sized_from_table_ = 0;
};

}  // namespace

Result<AssetDatabase> AssetDatabase::parse(std::string_view json_text, const std::string& origin) {
  try {
    const json root = parse_json(json_text, origin);
    JsonReader r(origin);
    if (!root.is_object()) r.fail("", "expected an object {objectType: [assets]}");
    AssetDatabase db;
    for (const auto& [type, list] : root.items()) {
      const std::string path = "/" + type;
      if (!list.is_array()) r.fail(path, "expected an array");
      for (size_t i = 0; i < list.size(); ++i) {
        const std::string p = path + "/" + std::to_string(i);
        Asset a;
        a.object_type = list[i].contains("objectType") ? r.string(list[i], p, "objectType") : type;
        a.size_thor = r.xyz(list[i], p, "boundingBox");
        db.assets_[r.string(list[i], p, "assetId")] = a;
      }
    }
    return db;
  } catch (const LoadError& e) {
    return Error{e.what()};
  }
}

Result<AssetDatabase> AssetDatabase::load(const std::string& path) {
  try {
    return parse(read_file(path, "asset database"), path);
  } catch (const LoadError& e) {
    return Error{e.what()};
  }
}

const AssetDatabase::Asset* AssetDatabase::find(std::string_view asset_id) const {
  const auto it = assets_.find(asset_id);
  return it == assets_.end() ? nullptr : &it->second;
}

Result<Scene> load_procthor_json(std::string_view json_text, const std::string& origin,
                                 const AssetDatabase* db, const ProcthorOptions& options) {
  try {
    const json house = parse_json(json_text, origin);
    JsonReader reader(origin);
    Loader loader(reader, db, options);
    Scene scene = loader.run(house);
    finalize_scene(scene, options.finalize);
    return scene;
  } catch (const LoadError& e) {
    return Error{e.what()};
  } catch (const json::exception& e) {
    return Error{origin + ": JSON error: " + e.what()};
  }
}

Result<Scene> load_procthor_file(const std::string& house_path, const std::string& assets_path,
                                 const ProcthorOptions& options) {
  std::optional<AssetDatabase> db;
  if (!assets_path.empty()) {
    auto r = AssetDatabase::load(assets_path);
    if (!r.ok()) return r.error();
    db = std::move(r).value();
  }
  std::string text;
  try {
    text = read_file(house_path, "ProcTHOR house");
  } catch (const LoadError& e) {
    return Error{e.what()};
  }
  return load_procthor_json(text, house_path, db ? &*db : nullptr, options);
}

}  // namespace sage::sim
