#include "sim/scene/mesh_loader.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <nlohmann/json.hpp>

#include "sim/scene/categories.h"
#include "sim/scene/geometry.h"

namespace sage::sim {
namespace {

using json = nlohmann::json;
constexpr double kPi = 3.14159265358979323846;

// Thrown inside this file only; converted to Error at the API boundary.
struct LoadError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct ObjectEntry {
  std::string path;  // JSON path of the entry, "/objects/<i>"
  std::optional<std::string> node;
  std::optional<int64_t> mesh_index;
  std::string category;  // canonical
  int32_t instance_id = 0;
  bool matched = false;
};

struct Labels {
  bool y_up = false;
  double scale = 1.0;
  Eigen::Vector3d translate = Eigen::Vector3d::Zero();
  std::vector<ObjectEntry> objects;
  std::optional<AxisAlignedBox> task_box;
};

class Sidecar {
 public:
  explicit Sidecar(std::string origin) : origin_(std::move(origin)) {}

  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw LoadError(origin_ + ": JSON path " + (path.empty() ? "/" : path) + ": " + what);
  }

  void check_keys(const json& j, const std::string& path, std::set<std::string> keys) const {
    if (!j.is_object()) fail(path, "expected an object");
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (keys.count(it.key()) == 0) {
        std::string list;
        for (const auto& k : keys) list += (list.empty() ? "" : ", ") + k;
        fail(path + "/" + it.key(), "unknown key (known: " + list + ")");
      }
    }
  }

  Eigen::Vector3d vec3(const json& j, const std::string& path) const {
    if (!j.is_array() || j.size() != 3) fail(path, "expected an array of 3 numbers");
    Eigen::Vector3d v;
    for (int k = 0; k < 3; ++k) {
      if (!j[static_cast<size_t>(k)].is_number()) fail(path, "expected an array of 3 numbers");
      v[k] = j[static_cast<size_t>(k)].get<double>();
    }
    if (!v.allFinite()) fail(path, "not finite");
    return v;
  }

  Labels parse(const std::string& text) const {
    json root;
    try {
      root = json::parse(text);
    } catch (const json::parse_error& e) {
      throw LoadError(origin_ + ": malformed JSON: " + e.what());
    }
    Labels l;
    check_keys(root, "", {"up_axis", "scale", "translate", "objects", "task_box"});
    if (const auto it = root.find("up_axis"); it != root.end()) {
      if (!it->is_string() || (*it != "z" && *it != "y"))
        fail("/up_axis", "expected \"z\" or \"y\"");
      l.y_up = *it == "y";
    }
    if (const auto it = root.find("scale"); it != root.end()) {
      if (!it->is_number() || !(it->get<double>() > 0.0) || !std::isfinite(it->get<double>())) {
        fail("/scale", "expected a positive number");
      }
      l.scale = it->get<double>();
    }
    if (const auto it = root.find("translate"); it != root.end()) {
      l.translate = vec3(*it, "/translate");
    }
    if (const auto it = root.find("task_box"); it != root.end()) {
      check_keys(*it, "/task_box", {"min", "max"});
      if (!it->contains("min")) fail("/task_box/min", "missing");
      if (!it->contains("max")) fail("/task_box/max", "missing");
      AxisAlignedBox b;
      b.min = vec3((*it)["min"], "/task_box/min");
      b.max = vec3((*it)["max"], "/task_box/max");
      if (!(b.size().array() > 0.0).all()) fail("/task_box", "max must exceed min on every axis");
      l.task_box = b;
    }
    if (const auto it = root.find("objects"); it != root.end()) {
      if (!it->is_array()) fail("/objects", "expected an array");
      const CategoryTable& table = CategoryTable::default_table();
      for (size_t i = 0; i < it->size(); ++i) {
        const json& o = (*it)[i];
        ObjectEntry e;
        e.path = "/objects/" + std::to_string(i);
        check_keys(o, e.path, {"node", "mesh_index", "category", "instance_id"});
        if (const auto n = o.find("node"); n != o.end()) {
          if (!n->is_string() || n->get<std::string>().empty()) {
            fail(e.path + "/node", "expected a non-empty string");
          }
          e.node = n->get<std::string>();
        }
        if (const auto m = o.find("mesh_index"); m != o.end()) {
          if (!m->is_number_integer() || m->get<int64_t>() < 0) {
            fail(e.path + "/mesh_index", "expected a non-negative integer");
          }
          e.mesh_index = m->get<int64_t>();
        }
        if (e.node.has_value() == e.mesh_index.has_value()) {
          fail(e.path, "expected exactly one of \"node\" and \"mesh_index\"");
        }
        const auto c = o.find("category");
        if (c == o.end()) fail(e.path + "/category", "missing");
        if (!c->is_string()) fail(e.path + "/category", "expected a string");
        e.category = resolve_category(table, c->get<std::string>(), e.path + "/category");
        if (const auto id = o.find("instance_id"); id != o.end()) {
          if (!id->is_number_integer() || id->get<int64_t>() < 1 ||
              id->get<int64_t>() > std::numeric_limits<int32_t>::max()) {
            fail(e.path + "/instance_id", "expected an integer >= 1");
          }
          e.instance_id = static_cast<int32_t>(id->get<int64_t>());
        }
        l.objects.push_back(e);
      }
    }
    // Instance ids: explicit ones unique; missing ones get the smallest unused ids in order.
    std::set<int32_t> used;
    for (const ObjectEntry& e : l.objects) {
      if (e.instance_id == 0) continue;
      if (!used.insert(e.instance_id).second) {
        fail(e.path + "/instance_id", "duplicate instance id " + std::to_string(e.instance_id));
      }
    }
    int32_t next = 1;
    for (ObjectEntry& e : l.objects) {
      if (e.instance_id != 0) continue;
      while (used.count(next) != 0) ++next;
      e.instance_id = next;
      used.insert(next);
    }
    return l;
  }

  std::string resolve_category(const CategoryTable& table, const std::string& name,
                               const std::string& path) const {
    if (table.find(name) != nullptr) return name;
    const std::set<std::string> hits = table.relevant_categories(name);
    if (hits.size() == 1) return *hits.begin();
    if (hits.size() > 1) {
      std::string list;
      for (const auto& h : hits) list += (list.empty() ? "" : ", ") + h;
      fail(path, "category '" + name + "' is ambiguous (" + list + "); use a canonical name");
    }
    if (auto t = table.from_procthor_type(name)) return *t;
    fail(path, "unknown category '" + name +
                   "' (expected a canonical name or synonym of sim/data/categories.yaml)");
  }

 private:
  std::string origin_;
};

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw LoadError("cannot open labels file '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// One mesh reference of the node hierarchy.
struct MeshRef {
  unsigned mesh = 0;
  aiMatrix4x4 transform;           // node-to-file-root
  std::vector<std::string> names;  // node names from the root down to the owning node
};

void collect(const aiNode* node, const aiMatrix4x4& parent, std::vector<std::string> names,
             std::vector<MeshRef>& out) {
  const aiMatrix4x4 t = parent * node->mTransformation;
  names.emplace_back(node->mName.C_Str());
  for (unsigned i = 0; i < node->mNumMeshes; ++i) out.push_back({node->mMeshes[i], t, names});
  for (unsigned i = 0; i < node->mNumChildren; ++i) collect(node->mChildren[i], t, names, out);
}

Scene load(const std::string& mesh_path, const std::string& labels_text,
           const std::string& labels_origin, const MeshLoadOptions& options) {
  const std::string origin = "mesh file '" + mesh_path + "'";
  if (!std::filesystem::exists(mesh_path)) throw LoadError(origin + " does not exist");
  Labels labels;
  if (!labels_text.empty()) labels = Sidecar(labels_origin).parse(labels_text);

  Assimp::Importer importer;
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const aiScene* ai = importer.ReadFile(
      mesh_path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
  if (ai == nullptr || ai->mRootNode == nullptr) {
    throw LoadError(origin + ": assimp import failed: " + importer.GetErrorString());
  }
  std::vector<MeshRef> refs;
  collect(ai->mRootNode, aiMatrix4x4(), {}, refs);

  // Match sidecar entries to mesh references.
  std::vector<int> owner(refs.size(), -1);
  for (size_t e = 0; e < labels.objects.size(); ++e) {
    ObjectEntry& entry = labels.objects[e];
    for (size_t r = 0; r < refs.size(); ++r) {
      const MeshRef& ref = refs[r];
      bool match = false;
      if (entry.mesh_index) {
        match = static_cast<int64_t>(ref.mesh) == *entry.mesh_index;
      } else {
        match = std::find(ref.names.begin() + 1, ref.names.end(), *entry.node) != ref.names.end() ||
                *entry.node == ai->mMeshes[ref.mesh]->mName.C_Str();
      }
      if (!match) continue;
      if (owner[r] >= 0) {
        throw LoadError(labels_origin + ": JSON path " + entry.path + ": mesh " +
                        std::to_string(ref.mesh) + " (node '" + ref.names.back() +
                        "') is already labelled by " +
                        labels.objects[static_cast<size_t>(owner[r])].path);
      }
      owner[r] = static_cast<int>(e);
      entry.matched = true;
    }
    if (!entry.matched) {
      std::set<std::string> available;
      for (const MeshRef& ref : refs) {
        for (size_t k = 1; k < ref.names.size(); ++k) available.insert(ref.names[k]);
        available.insert(ai->mMeshes[ref.mesh]->mName.C_Str());
      }
      available.erase("");
      std::string list;
      for (const auto& a : available) list += (list.empty() ? "" : ", ") + a;
      if (entry.mesh_index) {
        throw LoadError(labels_origin + ": JSON path " + entry.path + "/mesh_index: no mesh " +
                        std::to_string(*entry.mesh_index) + " in " + origin + " (it has " +
                        std::to_string(ai->mNumMeshes) + ")");
      }
      throw LoadError(labels_origin + ": JSON path " + entry.path +
                      "/node: no node or mesh named '" + *entry.node + "' in " + origin +
                      " (available: " + list + ")");
    }
  }

  // World frame: p = translate + scale * U * (node transform * p_file).
  Eigen::Matrix3d up = Eigen::Matrix3d::Identity();
  if (labels.y_up) up << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  Scene scene;
  size_t total = 0;
  for (size_t r = 0; r < refs.size(); ++r) {
    const aiMesh* m = ai->mMeshes[refs[r].mesh];
    MeshSurface s;
    s.name = refs[r].names.back().empty() ? m->mName.C_Str() : refs[r].names.back();
    if (owner[r] >= 0) {
      s.instance_id = labels.objects[static_cast<size_t>(owner[r])].instance_id;
      s.kind = SurfaceKind::kObject;
    }
    s.vertices.reserve(m->mNumVertices);
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      const aiVector3D q = refs[r].transform * m->mVertices[v];
      const Eigen::Vector3d p(q.x, q.y, q.z);
      s.vertices.push_back(labels.translate + labels.scale * (up * p));
    }
    for (unsigned f = 0; f < m->mNumFaces; ++f) {
      const aiFace& face = m->mFaces[f];
      if (face.mNumIndices != 3) continue;
      const Eigen::Vector3i t(static_cast<int>(face.mIndices[0]),
                              static_cast<int>(face.mIndices[1]),
                              static_cast<int>(face.mIndices[2]));
      const Eigen::Vector3d& a = s.vertices[static_cast<size_t>(t[0])];
      const Eigen::Vector3d& b = s.vertices[static_cast<size_t>(t[1])];
      const Eigen::Vector3d& c = s.vertices[static_cast<size_t>(t[2])];
      if (!a.allFinite() || !b.allFinite() || !c.allFinite()) continue;
      if ((b - a).cross(c - a).squaredNorm() <= 1e-24) continue;  // degenerate
      s.triangles.push_back(t);
    }
    if (s.triangles.empty()) continue;
    total += s.triangles.size();
    scene.meshes.push_back(std::move(s));
  }
  if (total == 0) throw LoadError(origin + " contains no triangles");

  for (const ObjectEntry& e : labels.objects) {
    SceneObject o;
    o.instance_id = e.instance_id;
    o.category = e.category;
    o.asset_id = e.node ? *e.node : "mesh_index " + std::to_string(*e.mesh_index);
    o.source_id = o.asset_id;
    std::vector<Eigen::Vector3d> pts;
    for (const MeshSurface& s : scene.meshes) {
      if (s.instance_id != e.instance_id) continue;
      for (const Eigen::Vector3i& t : s.triangles) {
        for (int k = 0; k < 3; ++k) pts.push_back(s.vertices[static_cast<size_t>(t[k])]);
      }
    }
    if (pts.empty()) {
      throw LoadError(labels_origin + ": JSON path " + e.path +
                      ": the labelled mesh has no triangles");
    }
    o.bounds = yaw_bounding_box(pts);
    scene.objects.push_back(std::move(o));
  }

  const AxisAlignedBox bounds = aabb_of(scene.meshes);
  const AxisAlignedBox task = labels.task_box.value_or(bounds);
  if (!(task.size().array() > 0.0).all()) {
    throw LoadError(origin + ": empty task box (the mesh is flat; give task_box in the labels)");
  }
  // One synthetic room over the task box so that room-based consumers (start candidates,
  // explorable_volume, scripted tours) work.
  Room room;
  room.id = "room|0";
  room.type = "Mesh";
  room.floor_polygon = {{task.min.x(), task.min.y()},
                        {task.max.x(), task.min.y()},
                        {task.max.x(), task.max.y()},
                        {task.min.x(), task.max.y()}};
  room.ceiling_height = task.max.z();
  scene.rooms.push_back(room);
  if (std::abs(task.min.z()) > 0.05) {
    scene.warnings.push_back(origin +
                             ": task box bottom is at z = " + std::to_string(task.min.z()) +
                             " m, not 0 (start heights are absolute; use translate)");
  }
  finalize_scene(scene, options.finalize);
  scene.task_box = task;
  return scene;
}

double cross2(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

}  // namespace

OrientedBox yaw_bounding_box(const std::vector<Eigen::Vector3d>& points) {
  if (points.empty()) return OrientedBox{};
  std::vector<Eigen::Vector2d> p;
  p.reserve(points.size());
  double zmin = std::numeric_limits<double>::infinity(), zmax = -zmin;
  for (const Eigen::Vector3d& q : points) {
    p.push_back(q.head<2>());
    zmin = std::min(zmin, q.z());
    zmax = std::max(zmax, q.z());
  }
  // Convex hull (Andrew's monotone chain).
  std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  std::vector<Eigen::Vector2d> hull;
  if (p.size() < 3) {
    hull = p;
  } else {
    std::vector<Eigen::Vector2d> h(2 * p.size());
    size_t k = 0;
    for (size_t i = 0; i < p.size(); ++i) {
      while (k >= 2 && cross2(h[k - 2], h[k - 1], p[i]) <= 0.0) --k;
      h[k++] = p[i];
    }
    for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
      while (k >= t && cross2(h[k - 2], h[k - 1], p[i - 1]) <= 0.0) --k;
      h[k++] = p[i - 1];
    }
    h.resize(k - 1);
    hull = h;
  }
  auto rect = [&hull](double yaw, Eigen::Vector2d& lo, Eigen::Vector2d& hi) {
    const double c = std::cos(yaw), s = std::sin(yaw);
    lo.setConstant(std::numeric_limits<double>::infinity());
    hi = -lo;
    for (const Eigen::Vector2d& q : hull) {
      const Eigen::Vector2d l(c * q.x() + s * q.y(), -s * q.x() + c * q.y());
      lo = lo.cwiseMin(l);
      hi = hi.cwiseMax(l);
    }
    return (hi - lo).prod();
  };
  Eigen::Vector2d lo, hi;
  double best_yaw = 0.0;
  double best = rect(0.0, lo, hi);
  for (size_t i = 0; hull.size() >= 3 && i < hull.size(); ++i) {
    const Eigen::Vector2d d = hull[(i + 1) % hull.size()] - hull[i];
    if (d.squaredNorm() <= 0.0) continue;
    // Fold the edge direction into [0, pi/2): a rectangle is symmetric under 90° turns.
    double yaw = std::fmod(std::atan2(d.y(), d.x()) + 4.0 * kPi, 0.5 * kPi);
    Eigen::Vector2d l, h;
    const double a = rect(yaw, l, h);
    if (a < best * (1.0 - 1e-9)) {
      best = a;
      best_yaw = yaw;
    }
  }
  rect(best_yaw, lo, hi);
  const double c = std::cos(best_yaw), s = std::sin(best_yaw);
  const Eigen::Vector2d mid = 0.5 * (lo + hi);
  OrientedBox b;
  b.R_world_box = Eigen::AngleAxisd(best_yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  b.center = {c * mid.x() - s * mid.y(), s * mid.x() + c * mid.y(), 0.5 * (zmin + zmax)};
  b.half_extents = {0.5 * (hi.x() - lo.x()), 0.5 * (hi.y() - lo.y()), 0.5 * (zmax - zmin)};
  return b;
}

MeshSurface box_surface_mesh(const std::vector<OrientedBox>& boxes, int32_t instance_id,
                             SurfaceKind kind) {
  // Corner bit 0 = +x, bit 1 = +y, bit 2 = +z; faces counter-clockwise seen from outside.
  static constexpr int kFaces[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                                       {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  MeshSurface m;
  m.instance_id = instance_id;
  m.kind = kind;
  for (const OrientedBox& b : boxes) {
    const int base = static_cast<int>(m.vertices.size());
    for (const Eigen::Vector3d& c : b.corners()) m.vertices.push_back(c);
    for (const auto& f : kFaces) {
      m.triangles.emplace_back(base + f[0], base + f[1], base + f[2]);
      m.triangles.emplace_back(base + f[0], base + f[2], base + f[3]);
    }
  }
  return m;
}

common::Status write_mesh_scene(const Scene& scene, const std::string& obj_path,
                                const std::string& labels_path) {
  std::ofstream obj(obj_path);
  if (!obj) return Error{"cannot write mesh file '" + obj_path + "'"};
  obj.precision(17);
  obj << "# SAGE mesh scene export of '" << scene.name << "'\n";
  // The triangle soup, grouped by (instance id, consecutive run).
  const TriangleSoup soup = to_triangles(scene);
  for (size_t v = 0; v + 2 < soup.vertices.size(); v += 3) {
    obj << "v " << soup.vertices[v] << ' ' << soup.vertices[v + 1] << ' ' << soup.vertices[v + 2]
        << '\n';
  }
  // One group per instance id (structure: "structure_0"), in increasing id order.
  std::map<int32_t, std::vector<size_t>> groups;
  for (size_t t = 0; t < soup.num_triangles(); ++t) groups[soup.instance_ids[t]].push_back(t);
  std::set<int32_t> seen;
  for (const auto& [id, tris] : groups) {
    obj << "o " << (id == 0 ? std::string("structure_0") : "object_" + std::to_string(id)) << '\n';
    seen.insert(id);
    for (size_t t : tris) {
      obj << "f " << soup.indices[3 * t] + 1 << ' ' << soup.indices[3 * t + 1] + 1 << ' '
          << soup.indices[3 * t + 2] + 1 << '\n';
    }
  }
  if (!obj) return Error{"cannot write mesh file '" + obj_path + "'"};
  if (labels_path.empty()) return common::ok_status();
  json labels = {{"up_axis", "z"}, {"scale", 1.0}, {"objects", json::array()}};
  for (const SceneObject& o : scene.objects) {
    if (seen.count(o.instance_id) == 0) continue;
    labels["objects"].push_back({{"node", "object_" + std::to_string(o.instance_id)},
                                 {"category", o.category},
                                 {"instance_id", o.instance_id}});
  }
  if ((scene.task_box.size().array() > 0.0).all()) {
    labels["task_box"] = {
        {"min", {scene.task_box.min.x(), scene.task_box.min.y(), scene.task_box.min.z()}},
        {"max", {scene.task_box.max.x(), scene.task_box.max.y(), scene.task_box.max.z()}}};
  }
  std::ofstream out(labels_path);
  out << labels.dump(2) << '\n';
  if (!out) return Error{"cannot write labels file '" + labels_path + "'"};
  return common::ok_status();
}

Result<Scene> load_mesh_with_labels(const std::string& mesh_path, const std::string& labels_json,
                                    const std::string& labels_origin,
                                    const MeshLoadOptions& options) {
  try {
    return load(mesh_path, labels_json, labels_origin, options);
  } catch (const LoadError& e) {
    return Error{e.what()};
  }
}

Result<Scene> load_mesh_file(const std::string& mesh_path, const std::string& labels_path,
                             const MeshLoadOptions& options) {
  try {
    std::string text;
    if (!labels_path.empty()) {
      if (!std::filesystem::exists(labels_path)) {
        throw LoadError("labels file '" + labels_path + "' does not exist");
      }
      text = read_text(labels_path);
      if (text.find_first_not_of(" \t\r\n") == std::string::npos) {
        throw LoadError("labels file '" + labels_path + "': malformed JSON: empty file");
      }
    }
    return load(mesh_path, text, "labels file '" + labels_path + "'", options);
  } catch (const LoadError& e) {
    return Error{e.what()};
  }
}

}  // namespace sage::sim
