#include "sim/scene/mesh_loader.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/scene/geometry.h"

namespace sage::sim {
namespace {

using Eigen::Vector3d;

std::string temp_path(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "sage_mesh_loader_test";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

void write(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

// A closed room [0, 4] x [0, 4] x [0, 2.5] of six zero-thickness quads ("room") and a closed
// box "chair" [1, 1.5] x [2, 2.4] x [0, 0.9]. `to_file` maps world (z-up) points to the
// file's coordinates.
std::string room_obj(const std::function<Vector3d(const Vector3d&)>& to_file) {
  std::string s;
  int n = 0;
  auto v = [&](const Vector3d& p) {
    const Vector3d q = to_file(p);
    s += "v " + std::to_string(q.x()) + " " + std::to_string(q.y()) + " " + std::to_string(q.z()) +
         "\n";
    return ++n;
  };
  auto quad = [&](const Vector3d& a, const Vector3d& b, const Vector3d& c, const Vector3d& d) {
    const int i = v(a), j = v(b), k = v(c), l = v(d);
    s += "f " + std::to_string(i) + " " + std::to_string(j) + " " + std::to_string(k) + " " +
         std::to_string(l) + "\n";
  };
  auto box = [&](const Vector3d& lo, const Vector3d& hi) {
    const Vector3d c[8] = {{lo.x(), lo.y(), lo.z()}, {hi.x(), lo.y(), lo.z()},
                           {lo.x(), hi.y(), lo.z()}, {hi.x(), hi.y(), lo.z()},
                           {lo.x(), lo.y(), hi.z()}, {hi.x(), lo.y(), hi.z()},
                           {lo.x(), hi.y(), hi.z()}, {hi.x(), hi.y(), hi.z()}};
    quad(c[0], c[2], c[3], c[1]);  // -z
    quad(c[4], c[5], c[7], c[6]);  // +z
    quad(c[0], c[1], c[5], c[4]);  // -y
    quad(c[2], c[6], c[7], c[3]);  // +y
    quad(c[0], c[4], c[6], c[2]);  // -x
    quad(c[1], c[3], c[7], c[5]);  // +x
  };
  s += "o room\n";
  const double X = 4.0, Y = 4.0, H = 2.5;
  quad({0, 0, 0}, {X, 0, 0}, {X, Y, 0}, {0, Y, 0});  // floor
  quad({0, 0, H}, {0, Y, H}, {X, Y, H}, {X, 0, H});  // ceiling
  quad({0, 0, 0}, {0, Y, 0}, {0, Y, H}, {0, 0, H});  // x = 0
  quad({X, 0, 0}, {X, 0, H}, {X, Y, H}, {X, Y, 0});  // x = X
  quad({0, 0, 0}, {0, 0, H}, {X, 0, H}, {X, 0, 0});  // y = 0
  quad({0, Y, 0}, {X, Y, 0}, {X, Y, H}, {0, Y, H});  // y = Y
  s += "o chair\n";
  box({1.0, 2.0, 0.0}, {1.5, 2.4, 0.9});
  return s;
}

const char* kLabels = R"({"objects": [{"node": "chair", "category": "chairs", "instance_id": 5}]})";

struct Files {
  std::string obj, labels;
};
Files write_room(const std::string& stem, bool y_up = false) {
  Files f{temp_path(stem + ".obj"), temp_path(stem + ".json")};
  if (y_up) {
    // Y-up file: world (x, y, z) = (x_f, -z_f, y_f), so file = (x, z, -y).
    write(f.obj, room_obj([](const Vector3d& p) { return Vector3d(p.x(), p.z(), -p.y()); }));
    write(
        f.labels,
        R"({"up_axis": "y", "objects": [{"node": "chair", "category": "Chair", "instance_id": 5}]})");
  } else {
    write(f.obj, room_obj([](const Vector3d& p) { return p; }));
    write(f.labels, kLabels);
  }
  return f;
}

void expect_room(const Scene& s) {
  ASSERT_EQ(s.objects.size(), 1u);
  const SceneObject& chair = s.objects[0];
  EXPECT_EQ(chair.instance_id, 5);
  EXPECT_EQ(chair.category, "Chair");  // synonym "chairs" resolved
  EXPECT_TRUE(chair.parts.empty());
  EXPECT_TRUE(chair.bounds.center.isApprox(Vector3d(1.25, 2.2, 0.45), 1e-6));
  EXPECT_TRUE(chair.bounds.half_extents.isApprox(Vector3d(0.25, 0.2, 0.45), 1e-6));
  EXPECT_TRUE(chair.bounds.R_world_box.isApprox(Eigen::Matrix3d::Identity(), 1e-9));
  EXPECT_EQ(chair.room_id, "room|0");
  size_t structure = 0, object = 0;
  for (const MeshSurface& m : s.meshes) {
    (m.instance_id == 0 ? structure : object) += m.num_triangles();
    EXPECT_EQ(m.kind, m.instance_id == 0 ? SurfaceKind::kWall : SurfaceKind::kObject);
  }
  EXPECT_EQ(structure, 12u);
  EXPECT_EQ(object, 12u);
  EXPECT_TRUE(s.structure.empty());
  EXPECT_TRUE(s.task_box.min.isApprox(Vector3d(0, 0, 0), 1e-6) || s.task_box.min.norm() < 1e-6);
  EXPECT_TRUE(s.task_box.max.isApprox(Vector3d(4, 4, 2.5), 1e-6));
  ASSERT_EQ(s.rooms.size(), 1u);
  EXPECT_NEAR(s.rooms[0].ceiling_height, 2.5, 1e-6);
  EXPECT_FALSE(s.start_candidates.empty());
  for (const StartPose& p : s.start_candidates) {
    EXPECT_FALSE(collides(s, p.position, 0.5)) << p.position.transpose();
  }
}

TEST(MeshScene, LoadsRoomWithLabelledChair) {
  const Files f = write_room("room");
  const std::string spec = "mesh:" + f.obj + ",labels=" + f.labels;
  auto s = load_scene(spec);
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s->name, spec);
  expect_room(*s);
  // Soup for renderers: 24 triangles, chair ones with instance 5.
  const TriangleSoup soup = to_triangles(*s);
  EXPECT_EQ(soup.num_triangles(), 24u);
  EXPECT_EQ(std::count(soup.instance_ids.begin(), soup.instance_ids.end(), 5), 12);
}

TEST(MeshScene, YUpFileIsConvertedToEnu) {
  const Files f = write_room("room_yup", true);
  auto s = load_scene("mesh:" + f.obj + ",labels=" + f.labels);
  ASSERT_TRUE(s.ok()) << s.error().message;
  expect_room(*s);
}

TEST(MeshScene, ScaleAndTranslate) {
  const Files f = write_room("room_scaled");
  write(f.labels, R"({"scale": 2.0, "translate": [1, 0, 0], "objects": [{"mesh_index": 1,
        "category": "Chair"}]})");
  auto s = load_mesh_file(f.obj, f.labels);
  ASSERT_TRUE(s.ok()) << s.error().message;
  ASSERT_EQ(s->objects.size(), 1u);
  EXPECT_EQ(s->objects[0].instance_id, 1);  // assigned
  EXPECT_TRUE(s->objects[0].bounds.center.isApprox(Vector3d(3.5, 4.4, 0.9), 1e-6));
  EXPECT_TRUE(s->task_box.max.isApprox(Vector3d(9, 8, 5), 1e-6));
}

TEST(MeshScene, WithoutSidecarEverythingIsStructure) {
  const Files f = write_room("room_plain");
  auto s = load_scene("mesh:" + f.obj);
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_TRUE(s->objects.empty());
  for (const MeshSurface& m : s->meshes) EXPECT_EQ(m.instance_id, 0);
  EXPECT_TRUE(collides(*s, {1.25, 2.2, 1.0}, 0.1001));  // chair top at 0.9
  EXPECT_FALSE(collides(*s, {1.25, 2.2, 1.0}, 0.0999));
}

TEST(MeshScene, CollisionIndexSeesTriangles) {
  const Files f = write_room("room_index");
  auto s = load_mesh_file(f.obj, f.labels);
  ASSERT_TRUE(s.ok()) << s.error().message;
  const CollisionIndex index(*s);
  EXPECT_NEAR(index.distance({0.7, 3.0, 1.2}, 2.0), 0.7, 1e-6);   // wall x = 0
  EXPECT_NEAR(index.distance({2.0, 1.0, 1.2}, 2.0), 1.0, 1e-6);   // wall y = 0
  EXPECT_NEAR(index.distance({1.25, 1.8, 0.5}, 2.0), 0.2, 1e-6);  // chair front face
  EXPECT_TRUE(index.collides({0.1, 3.0, 1.2}, 0.1 + 1e-7));
  EXPECT_FALSE(index.collides({0.1, 3.0, 1.2}, 0.1 - 1e-6));
}

TEST(MeshScene, AsciiPly) {
  const std::string ply = temp_path("quad.ply");
  write(ply,
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
        "0 0 0\n2 0 0\n2 0 3\n0 0 3\n4 0 1 2 3\n");
  const std::string labels = temp_path("quad.json");
  write(labels, R"({"task_box": {"min": [0, -2, 0], "max": [2, 2, 3]}})");
  auto s = load_scene("mesh:" + ply + ",labels=" + labels);
  ASSERT_TRUE(s.ok()) << s.error().message;
  ASSERT_EQ(s->meshes.size(), 1u);
  EXPECT_EQ(s->meshes[0].num_triangles(), 2u);
  EXPECT_TRUE(s->task_box.min.isApprox(Vector3d(0, -2, 0)));
  EXPECT_TRUE(collides(*s, {1.0, 0.5, 1.5}, 0.5));
  EXPECT_FALSE(collides(*s, {1.0, 0.5, 1.5}, 0.49));
}

TEST(MeshScene, Errors) {
  const Files f = write_room("room_errors");
  auto expect_error = [](const std::string& spec, const std::vector<std::string>& parts) {
    auto s = load_scene(spec);
    ASSERT_FALSE(s.ok()) << spec;
    for (const auto& p : parts) {
      EXPECT_NE(s.error().message.find(p), std::string::npos) << s.error().message;
    }
  };
  expect_error("mesh:/nonexistent/room.obj", {"/nonexistent/room.obj", "does not exist"});
  expect_error("mesh:" + f.obj + ",labels=/nonexistent/l.json", {"/nonexistent/l.json"});
  const std::string bad = temp_path("bad.json");
  write(bad, "{\"objects\": [");
  expect_error("mesh:" + f.obj + ",labels=" + bad, {"bad.json", "malformed JSON"});
  write(bad, R"({"scale": "big"})");
  expect_error("mesh:" + f.obj + ",labels=" + bad, {"bad.json", "JSON path /scale"});
  write(bad, R"({"objects": [{"node": "chair", "category": "Spaceship"}]})");
  expect_error("mesh:" + f.obj + ",labels=" + bad,
               {"JSON path /objects/0/category", "unknown category 'Spaceship'"});
  write(bad, R"({"objects": [{"node": "sofa", "category": "Sofa"}]})");
  expect_error("mesh:" + f.obj + ",labels=" + bad,
               {"/objects/0/node", "no node or mesh named 'sofa'", "chair"});
  write(bad, R"({"objects": [{"node": "chair", "category": "Chair"},
                             {"mesh_index": 1, "category": "Chair"}]})");
  expect_error("mesh:" + f.obj + ",labels=" + bad, {"/objects/1", "already labelled"});
  write(bad, R"({"objects": [{"node": "chair", "category": "Chair", "instance_id": 0}]})");
  expect_error("mesh:" + f.obj + ",labels=" + bad, {"/objects/0/instance_id"});
  write(bad, R"({"up": "y"})");
  expect_error("mesh:" + f.obj + ",labels=" + bad, {"/up", "unknown key"});
  const std::string garbage = temp_path("garbage.notamesh");
  write(garbage, "this is not a mesh\n");
  expect_error("mesh:" + garbage, {"garbage.notamesh", "assimp import failed"});
  const std::string text = temp_path("garbage.obj");  // assimp reads it as an empty OBJ
  write(text, "this is not a mesh\n");
  expect_error("mesh:" + text, {"garbage.obj", "no triangles"});
  const std::string empty = temp_path("empty.obj");
  write(empty, "# only vertices\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1\n");
  expect_error("mesh:" + empty, {"empty.obj"});
}

TEST(MeshScene, YawBoundingBoxOfRotatedBox) {
  const OrientedBox truth = OrientedBox::FromCenterSizeYaw({1.0, 2.0, 0.5}, {0.8, 0.4, 1.0}, 0.5);
  const OrientedBox b = yaw_bounding_box(truth.corners());
  EXPECT_NEAR(b.volume(), truth.volume(), 1e-9);
  EXPECT_TRUE(b.center.isApprox(truth.center, 1e-9));
  for (const Vector3d& c : truth.corners()) EXPECT_LT(distance(b, c), 1e-9);
}

TEST(MeshScene, ExportedBoxSceneReloadsWithTheSameObjects) {
  auto box = load_scene("builtin:apartment");
  ASSERT_TRUE(box.ok()) << box.error().message;
  const std::string obj = temp_path("apartment.obj"), labels = temp_path("apartment.json");
  ASSERT_TRUE(write_mesh_scene(*box, obj, labels).ok());
  auto mesh = load_mesh_file(obj, labels);
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  ASSERT_EQ(mesh->objects.size(), box->objects.size());
  EXPECT_EQ(category_counts(*mesh), category_counts(*box));
  EXPECT_TRUE(mesh->task_box.min.isApprox(box->task_box.min, 1e-6));
  EXPECT_TRUE(mesh->task_box.max.isApprox(box->task_box.max, 1e-6));
  EXPECT_FALSE(mesh->start_candidates.empty());
  for (const StartPose& p : mesh->start_candidates) {
    EXPECT_FALSE(collides(*box, p.position, 0.5)) << p.position.transpose();
  }
}

}  // namespace
}  // namespace sage::sim
