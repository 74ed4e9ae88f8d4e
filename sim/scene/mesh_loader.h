// Mesh scene loader (`mesh:<file>[,labels=<json>]`): triangle meshes (OBJ, PLY and the other
// formats assimp reads) plus an optional JSON sidecar naming object instances, for scanned
// scenes. Sidecar format, frame conventions and the synthetic room: sim/scene/README.md.
//
// Result: Scene::meshes holds one MeshSurface per (assimp node, mesh) pair with the node
// transforms applied; a pair matched by a sidecar object entry carries that object's
// instance id (kind kObject), the rest is structure (instance 0, kind kWall). Each labelled
// object becomes a SceneObject with empty `parts` and `bounds` = the smallest-footprint
// yaw-oriented bounding box of its triangles. Scene::structure is empty.
#pragma once

#include <string>

#include "sim/scene/scene.h"

namespace sage::sim {

struct MeshLoadOptions {
  FinalizeOptions finalize;  // start candidates (flight height, clearance, spacing)
};

// Loads `mesh_path` (assimp) and, if `labels_path` is not empty, the JSON sidecar.
// Errors: missing file, assimp import failure (its message), no triangles, malformed
// sidecar JSON or a bad value (JSON path named), unknown or ambiguous category, an entry
// matching no node/mesh, a mesh matched by two entries, duplicate or invalid instance ids,
// empty task box.
Result<Scene> load_mesh_file(const std::string& mesh_path, const std::string& labels_path,
                             const MeshLoadOptions& options = {});

// Same with the sidecar given as text (`labels_origin` names it in messages; empty text =
// no sidecar).
Result<Scene> load_mesh_with_labels(const std::string& mesh_path, const std::string& labels_json,
                                    const std::string& labels_origin,
                                    const MeshLoadOptions& options = {});

// Exports a scene as a mesh scene: `obj_path` (Wavefront OBJ of to_triangles(scene), float
// precision; group "structure_0" for instance 0, "object_<instance id>" per object) and, if
// `labels_path` is not empty, the sidecar (z up, objects with category and instance id,
// task_box = scene.task_box). load_mesh_file of the result reproduces the geometry (boxes as
// their 12 surface triangles). Errors: files not writable.
common::Status write_mesh_scene(const Scene& scene, const std::string& obj_path,
                                const std::string& labels_path);

// The surfaces of boxes as one triangle mesh (12 triangles per box, outward facing). A single
// box seen from inside is a closed zero-thickness room.
MeshSurface box_surface_mesh(const std::vector<OrientedBox>& boxes, int32_t instance_id = 0,
                             SurfaceKind kind = SurfaceKind::kWall);

// Smallest-footprint bounding box about +z of a point set: the xy rectangle of minimum area
// among the axis-aligned one and those aligned with an edge of the xy convex hull (exact
// minimum-area rectangle; the axis-aligned box wins ties), z from min to max.
OrientedBox yaw_bounding_box(const std::vector<Eigen::Vector3d>& points);

}  // namespace sage::sim
