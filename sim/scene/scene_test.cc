#include "sim/scene/scene.h"

#include <filesystem>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "sim/scene/geometry.h"

namespace sage::sim {
namespace {

TEST(SceneSpec, Parses) {
  auto p = parse_scene_spec("procthor:/a/house.json,assets=/a/db.json");
  ASSERT_TRUE(p.ok()) << p.error().message;
  EXPECT_EQ(p->kind, SceneSpec::Kind::kProcthor);
  EXPECT_EQ(p->path, "/a/house.json");
  EXPECT_EQ(p->assets_path, "/a/db.json");
  auto g = parse_scene_spec("gen:12345");
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->kind, SceneSpec::Kind::kGenerated);
  EXPECT_EQ(g->seed, 12345u);
  auto g2 = parse_scene_spec("gen:7,rooms=5");
  ASSERT_TRUE(g2.ok());
  EXPECT_EQ(g2->rooms, 5);
  auto b = parse_scene_spec("builtin:office");
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->path, "office");
  auto m = parse_scene_spec("mesh:/a/b.obj,labels=/a/l.json");
  ASSERT_TRUE(m.ok());
  EXPECT_EQ(m->labels_path, "/a/l.json");
}

void expect_error(std::string_view spec, std::string_view fragment) {
  auto r = load_scene(spec);
  ASSERT_FALSE(r.ok()) << spec;
  EXPECT_NE(r.error().message.find(fragment), std::string::npos)
      << spec << " -> " << r.error().message;
}

TEST(SceneSpec, Errors) {
  expect_error("house.json", "expected <kind>:<arg>");
  expect_error("blender:foo", "unknown kind 'blender'");
  expect_error("gen:abc", "not an unsigned integer");
  expect_error("gen:-1", "not an unsigned integer");
  expect_error("gen:1,rooms=0", "rooms");
  expect_error("gen:1,color=red", "unknown option 'color'");
  expect_error("gen:1,rooms", "not key=value");
  expect_error("builtin:castle", "unknown builtin 'castle'");
  expect_error("procthor:", "missing house JSON path");
  expect_error("procthor:/nonexistent/house.json", "/nonexistent/house.json");
  expect_error("mesh:/x/y.obj", "mesh file '/x/y.obj' does not exist");
  expect_error("mesh:", "missing mesh file path");
  expect_error("mesh:/x/y.obj,scale=2", "unknown option 'scale'");
}

TEST(SceneSpec, LoadsGeneratedAndKeepsSpecAsName) {
  auto s = load_scene("gen:5,rooms=4");
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s->name, "gen:5,rooms=4");
  EXPECT_EQ(s->rooms.size(), 4u);
  EXPECT_EQ(s->structure.size(), s->structure_kind.size());
}

TEST(SceneSpec, LoadsProcthorFromSharedData) {
  const std::string dir = std::string(SAGE_SHARED_DATA_DIR) + "/procthor";
  const std::string house = dir + "/houses/zg_klbr_house_0.json";
  if (!std::filesystem::exists(house)) GTEST_SKIP() << "no ProcTHOR data at " << dir;
  auto s = load_scene("procthor:" + house + ",assets=" + dir + "/asset-database.json");
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s->unknown_asset_count, 0);
  EXPECT_EQ(s->rooms.size(), 3u);
  expect_error("procthor:" + house + ",assets=/nonexistent/db.json", "/nonexistent/db.json");
}

Scene two_box_scene() {
  Scene s;
  s.structure.push_back(OrientedBox::FromMinMax({0, 0, -0.1}, {4, 4, 0}));
  s.structure_kind.push_back(SurfaceKind::kFloor);
  SceneObject o;
  o.instance_id = 7;
  o.category = "Cabinet";
  o.bounds = OrientedBox::FromCenterSizeYaw({2, 2, 0.5}, {1, 1, 1}, 0.3);
  o.parts = {o.bounds};
  s.objects.push_back(o);
  return s;
}

TEST(Collision, SphereQueries) {
  const Scene s = two_box_scene();
  EXPECT_TRUE(collides(s, {2, 2, 0.5}, 0.0));   // inside
  EXPECT_TRUE(collides(s, {1, 1, 0.2}, 0.25));  // floor top 0.2 below
  EXPECT_FALSE(collides(s, {1, 1, 0.2}, 0.15));
  EXPECT_FALSE(collides(s, {1, 1, 0.5}, 0.3));
  EXPECT_TRUE(collides(s, {2, 2, 1.29}, 0.3));  // 0.29 above the cabinet top
  EXPECT_FALSE(collides(s, {2, 2, 1.31}, 0.3));
  // Index agrees with brute force.
  const CollisionIndex index(s, 0.5);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.5, 4.5);
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d p(u(rng), u(rng), 0.5 * u(rng));
    EXPECT_EQ(index.collides(p, 0.3), collides(s, p, 0.3)) << p.transpose();
  }
}

TEST(Triangles, BoxesBecomeOutwardTriangles) {
  const Scene s = two_box_scene();
  const TriangleSoup t = to_triangles(s);
  ASSERT_EQ(t.num_triangles(), 24u);
  EXPECT_EQ(t.indices.size(), 72u);
  EXPECT_EQ(t.vertices.size(), 16u * 3u);
  EXPECT_EQ(t.instance_ids[0], 0);
  EXPECT_EQ(t.kinds[0], SurfaceKind::kFloor);
  EXPECT_EQ(t.instance_ids[12], 7);
  EXPECT_EQ(t.kinds[12], SurfaceKind::kObject);
  // Every triangle's normal points away from its box centre.
  for (size_t k = 0; k < t.num_triangles(); ++k) {
    Eigen::Vector3d v[3];
    for (int c = 0; c < 3; ++c) {
      const uint32_t i = t.indices[3 * k + static_cast<size_t>(c)];
      v[c] = Eigen::Vector3d(t.vertices[3 * i], t.vertices[3 * i + 1], t.vertices[3 * i + 2]);
    }
    const Eigen::Vector3d n = (v[1] - v[0]).cross(v[2] - v[0]);
    const Eigen::Vector3d center = k < 12 ? s.structure[0].center : s.objects[0].bounds.center;
    EXPECT_GT(n.dot((v[0] + v[1] + v[2]) / 3.0 - center), 0.0) << k;
  }
}

TEST(Triangles, BuiltinSoupMatchesBoxes) {
  auto s = load_scene("builtin:apartment");
  ASSERT_TRUE(s.ok());
  size_t boxes = s->structure.size();
  for (const auto& o : s->objects) boxes += o.parts.size();
  const TriangleSoup t = to_triangles(*s);
  EXPECT_EQ(t.num_triangles(), 12 * boxes);
  EXPECT_EQ(t.kinds.size(), t.num_triangles());
}

TEST(Scene, Lookups) {
  auto s = load_scene("builtin:house");
  ASSERT_TRUE(s.ok());
  const auto& o = s->objects.front();
  EXPECT_EQ(s->find_object(o.instance_id), &o);
  EXPECT_EQ(s->find_object(0), nullptr);
  ASSERT_NE(s->find_room(o.room_id), nullptr);
  EXPECT_EQ(s->room_at(o.bounds.center.head<2>())->id, o.room_id);
  std::set<int32_t> ids;
  for (const auto& x : s->objects) {
    EXPECT_GE(x.instance_id, 1);
    EXPECT_TRUE(ids.insert(x.instance_id).second);
  }
}

}  // namespace
}  // namespace sage::sim
