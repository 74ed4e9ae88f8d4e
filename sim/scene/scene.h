// Scene model of the SAGE simulator: static indoor geometry (walls, floors, ceilings,
// windows) and furniture instances as oriented boxes, plus (mesh: scenes) triangle meshes,
// in the world frame.
//
// World frame: ENU, z up, right-handed, metres. ProcTHOR (Unity: y up, left-handed) is
// mapped by the reflection (x, y, z)_enu = (x, z, y)_thor; see sim/scene/README.md.
//
// A Scene is plain data: cheap to copy, no hidden state. Consumers: the renderer
// (to_triangles), the vehicle model (collides), the evaluator (objects, task_box) and the
// CLIP oracle (instance ids + categories).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "components/common/result.h"

namespace sage::sim {

// Errors: every public entry point that can fail on user input returns Result<T>
// (components/common/result.h); messages name the file / JSON path / spec involved.
using common::Error;
using common::Result;

// ---------------------------------------------------------------------------------------
// Geometry primitives.
// ---------------------------------------------------------------------------------------
struct OrientedBox {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();           // m, world ENU
  Eigen::Matrix3d R_world_box = Eigen::Matrix3d::Identity();  // columns = box axes in world
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();     // m, along the box axes

  // Axis-aligned box (R = I) from min/max corners.
  static OrientedBox FromMinMax(const Eigen::Vector3d& min, const Eigen::Vector3d& max);
  // Box of full size `size` centred at `center`, rotated by `yaw` (rad, about +z).
  static OrientedBox FromCenterSizeYaw(const Eigen::Vector3d& center, const Eigen::Vector3d& size,
                                       double yaw);
  double volume() const { return 8.0 * half_extents.prod(); }
  // The 8 corners; bit 0/1/2 of the index selects -/+ along box x/y/z.
  std::vector<Eigen::Vector3d> corners() const;
};

struct AxisAlignedBox {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();  // m, world ENU
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
  Eigen::Vector3d size() const { return max - min; }
  double volume() const { return size().cwiseMax(0.0).prod(); }
  bool contains(const Eigen::Vector3d& p) const {
    return (p.array() >= min.array()).all() && (p.array() <= max.array()).all();
  }
};

// What a structure box is. Objects (furniture) are always kObject.
//   kDoorFrame: the wall piece (header/lintel) directly above a door opening.
//   kWindow:    a glazing pane filling a window hole (solid for depth and collision, so the
//               house is closed; the renderer may draw it translucent).
//   kDoor:      a closed door leaf filling an exterior door opening (ProcTHOR front doors),
//               so the drone cannot leave the house.
enum class SurfaceKind : uint8_t { kWall, kFloor, kCeiling, kObject, kDoorFrame, kWindow, kDoor };
const char* to_string(SurfaceKind kind);

// ---------------------------------------------------------------------------------------
// Scene content.
// ---------------------------------------------------------------------------------------
struct SceneObject {
  int32_t instance_id = 0;         // unique within the scene, >= 1 (0 = structure / background)
  std::string category;            // canonical category (sim/data/categories.yaml), e.g. "Chair"
  std::string asset_id;            // ProcTHOR assetId, or the generator template name
  std::string source_id;           // ProcTHOR object id ("Chair|3|0|1"), or generator id
  int32_t parent_instance_id = 0;  // ProcTHOR `children`: instance id of the parent, else 0
  std::string room_id;             // room the object's centre lies in ("" if none)
  OrientedBox bounds;              // bounding box of the whole object
  // Box scenes: >= 1 primitive; union == the object's solid geometry. Mesh scenes: empty
  // (the geometry is the Scene::meshes entries carrying this instance_id).
  std::vector<OrientedBox> parts;
};

// A triangle mesh surface (mesh: scenes, sim/scene/mesh_loader.h). Triangles are surfaces
// without an inside: collision, clearance and depth see the surface itself (a sphere
// touches a mesh when its distance to a triangle is <= radius). Vertices are in the world
// frame after the loader's up-axis / scale / translation; triangles index `vertices`,
// counter-clockwise seen from the side the file's normal points to (winding is not used by
// any query: the renderer is double-sided).
struct MeshSurface {
  std::vector<Eigen::Vector3d> vertices;   // m, world ENU
  std::vector<Eigen::Vector3i> triangles;  // indices into vertices
  int32_t instance_id = 0;                 // SceneObject::instance_id, 0 = structure
  SurfaceKind kind = SurfaceKind::kWall;   // kObject for objects; structure: kWall
  std::string name;                        // source node / mesh name (diagnostics)
  size_t num_triangles() const { return triangles.size(); }
};

struct Room {
  std::string id;    // "room|3" (ProcTHOR) or "room|<n>" (generated)
  std::string type;  // "LivingRoom", "Kitchen", "Bedroom", "Bathroom", "Office", ...
  std::vector<Eigen::Vector2d> floor_polygon;  // m, world xy, counter-clockwise
  double ceiling_height = 0.0;                 // m above the floor (z = 0)
  double area() const;                         // m^2
  bool contains(const Eigen::Vector2d& p) const;
};

// A doorway between two rooms (or a room and the outside: room1 == "exterior").
struct Doorway {
  std::string id;
  std::string room0, room1;
  Eigen::Vector2d a = Eigen::Vector2d::Zero(), b = Eigen::Vector2d::Zero();  // opening ends
  double width = 0.0;   // m, clear opening width
  double height = 0.0;  // m, clear opening height
  bool closed = false;  // true if filled with a kDoor leaf
};

struct StartPose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // m, world ENU, at flight height
  double yaw = 0.0;                                    // rad, about +z from +x
  std::string room_id;
};

struct Scene {
  std::string name;                         // the spec string it came from
  std::vector<OrientedBox> structure;       // walls (holes cut), floors, ceilings, panes
  std::vector<SurfaceKind> structure_kind;  // parallel to `structure`
  std::vector<SceneObject> objects;
  // Triangle meshes (mesh: scenes; empty otherwise). Solid like structure boxes and object
  // parts for every consumer (renderer, collision, ground truth, pictures). A mesh with
  // instance_id 0 is structure, otherwise it belongs to the object with that instance id.
  std::vector<MeshSurface> meshes;
  std::vector<Room> rooms;
  std::vector<Doorway> doorways;
  AxisAlignedBox task_box;                  // exploration box covering the interior
  std::vector<StartPose> start_candidates;  // collision-free (radius + margin) poses
  // Diagnostics from loading (e.g. unknown assetIds sized from the category table).
  int32_t unknown_asset_count = 0;
  std::vector<std::string> warnings;

  const SceneObject* find_object(int32_t instance_id) const;
  const Room* find_room(std::string_view id) const;
  // Room containing world point (x, y); nullptr if outside all rooms.
  const Room* room_at(const Eigen::Vector2d& p) const;
};

// ---------------------------------------------------------------------------------------
// Scene specs: one string everywhere (CLI, config, evaluator):
//   procthor:<house.json>[,assets=<asset-database.json>]
//   gen:<seed>[,rooms=<n>]            procedurally generated house (deterministic)
//   builtin:<name>                    apartment | office | house (see builtin_scene_names)
//   mesh:<file>[,labels=<json>]       OBJ/PLY/... mesh (assimp) + optional JSON sidecar
//                                     naming object instances (sim/scene/README.md)
// ---------------------------------------------------------------------------------------
struct SceneSpec {
  enum class Kind { kProcthor, kGenerated, kBuiltin, kMesh };
  Kind kind = Kind::kBuiltin;
  std::string path;         // procthor/mesh file, or builtin name
  std::string assets_path;  // procthor: asset database ("" = category size table)
  std::string labels_path;  // mesh: labels json
  uint64_t seed = 0;        // gen
  int32_t rooms = 0;        // gen: number of rooms (0 = chosen from the seed)
};
Result<SceneSpec> parse_scene_spec(std::string_view spec);

// Loads any spec. Errors: unknown spec kind, missing/unreadable file, malformed JSON (file
// and JSON path named), unknown builtin, mesh import failure / empty mesh / unknown
// category in the sidecar. Unknown ProcTHOR assetIds are not errors: they
// fall back to the category size table and are counted in Scene::unknown_asset_count.
Result<Scene> load_scene(std::string_view spec);

// ---------------------------------------------------------------------------------------
// Post-processing helpers shared by the loaders (public so tests and tools can use them).
// ---------------------------------------------------------------------------------------
struct FinalizeOptions {
  double flight_height = 1.2;    // m, z of start candidates
  double start_clearance = 0.5;  // m, sphere radius kept free around start candidates
  double start_spacing = 0.5;    // m, grid step when sampling start candidates
  int32_t max_starts_per_room = 8;
};
// Computes task_box (xy bounds of all rooms, z = [0, max ceiling]), room_id of objects,
// and start_candidates. Validates instance ids (unique, >= 1).
void finalize_scene(Scene& scene, const FinalizeOptions& options = {});

// ---------------------------------------------------------------------------------------
// Queries.
// ---------------------------------------------------------------------------------------
// True if the sphere (p, radius) intersects (or touches within 1e-9) any structure box, any
// object part or any mesh triangle. Floors and ceilings count. Brute force; use
// CollisionIndex for speed.
bool collides(const Scene& scene, const Eigen::Vector3d& p, double radius);

// Uniform xy grid over all boxes and mesh triangles for fast sphere queries (vehicle model,
// planners' checks).
class CollisionIndex {
 public:
  explicit CollisionIndex(const Scene& scene, double cell = 0.5);
  bool collides(const Eigen::Vector3d& p, double radius) const;
  // Distance from p to the nearest box (0 if inside) or triangle, searched up to max_range;
  // returns max_range if nothing is closer.
  double distance(const Eigen::Vector3d& p, double max_range) const;

 private:
  std::vector<OrientedBox> boxes_;
  std::vector<std::array<Eigen::Vector3d, 3>> triangles_;  // index boxes_.size() + k
  std::vector<std::vector<int32_t>> cells_;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  double cell_ = 0.5;
  int32_t nx_ = 0, ny_ = 0;
};

// Explorable volume (m^3): the free space inside the rooms, i.e. the volume of the voxels
// (cell centres on a `voxel` grid over task_box) that lie inside a room's floor polygon,
// below its ceiling, and outside every structure box (walls, floor, ceiling) and every
// object part. This is what a complete volumetric map of the interior would mark free.
// Mesh triangles have no inside: only centres lying exactly on a triangle are excluded.
double explorable_volume(const Scene& scene, double voxel = 0.1);

// Instance counts per category.
std::vector<std::pair<std::string, int32_t>> category_counts(const Scene& scene);

// ---------------------------------------------------------------------------------------
// Triangle soup for renderers (Embree): every box -> 12 triangles, outward facing
// (counter-clockwise seen from outside); mesh triangles as they are (kind and instance id
// of their MeshSurface).
// ---------------------------------------------------------------------------------------
struct TriangleSoup {
  std::vector<float> vertices;        // xyz xyz ... (m, world ENU)
  std::vector<uint32_t> indices;      // 3 per triangle, into vertices / 3
  std::vector<int32_t> instance_ids;  // per triangle; 0 for structure
  std::vector<SurfaceKind> kinds;     // per triangle
  size_t num_triangles() const { return instance_ids.size(); }
};
TriangleSoup to_triangles(const Scene& scene);

}  // namespace sage::sim
