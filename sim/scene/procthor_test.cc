#include "sim/scene/procthor.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sim/scene/geometry.h"

namespace sage::sim {
namespace {

// One 4 x 3 m room (Unity x 0..4, z 0..3), walls 2.5 m high, given as room walls plus the
// coincident exterior sides; an exterior door in the wall z = 3, a window in the wall x = 4;
// a table (2 x 0.8 x 1 m, rotated 90 deg about y) with one child, and a chair.
constexpr const char* kRoomJson = R"({
  "rooms": [{"id": "room|1", "roomType": "Kitchen",
             "floorPolygon": [{"x": 0, "y": 0, "z": 0}, {"x": 0, "y": 0, "z": 3},
                              {"x": 4, "y": 0, "z": 3}, {"x": 4, "y": 0, "z": 0}]}],
  "walls": [
    {"id": "wall|1|0.00|0.00|0.00|3.00", "roomId": "room|1",
     "polygon": [{"x": 0, "y": 0, "z": 0}, {"x": 0, "y": 0, "z": 3},
                 {"x": 0, "y": 2.5, "z": 0}, {"x": 0, "y": 2.5, "z": 3}]},
    {"id": "wall|1|0.00|3.00|4.00|3.00", "roomId": "room|1",
     "polygon": [{"x": 0, "y": 0, "z": 3}, {"x": 4, "y": 0, "z": 3},
                 {"x": 0, "y": 2.5, "z": 3}, {"x": 4, "y": 2.5, "z": 3}]},
    {"id": "wall|1|4.00|0.00|4.00|3.00", "roomId": "room|1",
     "polygon": [{"x": 4, "y": 0, "z": 3}, {"x": 4, "y": 0, "z": 0},
                 {"x": 4, "y": 2.5, "z": 3}, {"x": 4, "y": 2.5, "z": 0}]},
    {"id": "wall|1|0.00|0.00|4.00|0.00", "roomId": "room|1",
     "polygon": [{"x": 4, "y": 0, "z": 0}, {"x": 0, "y": 0, "z": 0},
                 {"x": 4, "y": 2.5, "z": 0}, {"x": 0, "y": 2.5, "z": 0}]},
    {"id": "wall|exterior|0.00|3.00|4.00|3.00", "roomId": "room|1",
     "polygon": [{"x": 4, "y": 2.5, "z": 3}, {"x": 0, "y": 2.5, "z": 3},
                 {"x": 4, "y": 0, "z": 3}, {"x": 0, "y": 0, "z": 3}]}
  ],
  "doors": [{"id": "door|1|exterior", "assetId": "Doorway_1", "room0": "room|1",
             "room1": "room|1", "wall0": "wall|1|0.00|3.00|4.00|3.00",
             "wall1": "wall|exterior|0.00|3.00|4.00|3.00",
             "holePolygon": [{"x": 1.0, "y": 0, "z": 0}, {"x": 2.0, "y": 2.0, "z": 0}]}],
  "windows": [{"id": "window|1|0", "assetId": "Window_1", "room0": "room|1", "room1": "room|1",
               "wall0": "wall|1|4.00|0.00|4.00|3.00", "wall1": "wall|exterior|4.00|0.00|4.00|3.00",
               "holePolygon": [{"x": 0.5, "y": 1.0, "z": 0}, {"x": 1.5, "y": 2.0, "z": 0}]}],
  "objects": [
    {"id": "DiningTable|1|0", "assetId": "TestTable", "kinematic": true,
     "position": {"x": 2.0, "y": 0.4, "z": 1.5}, "rotation": {"x": 0, "y": 90, "z": 0},
     "children": [{"id": "Mug|1|1", "assetId": "TestMug",
                   "position": {"x": 2.0, "y": 0.85, "z": 1.5},
                   "rotation": {"x": 0, "y": 0, "z": 0}}]},
    {"id": "Chair|1|2", "assetId": "TestChair",
     "position": {"x": 0.5, "y": 0.45, "z": 0.5}, "rotation": {"x": 0, "y": 0, "z": 0}}
  ]
})";

constexpr const char* kDbJson = R"({
  "DiningTable": [{"assetId": "TestTable", "objectType": "DiningTable",
                   "boundingBox": {"x": 2.0, "y": 0.8, "z": 1.0}}],
  "Mug": [{"assetId": "TestMug", "objectType": "Mug",
           "boundingBox": {"x": 0.1, "y": 0.1, "z": 0.1}}],
  "Chair": [{"assetId": "TestChair", "objectType": "Chair",
             "boundingBox": {"x": 0.5, "y": 0.9, "z": 0.6}}]
})";

Scene load_snippet(const ProcthorOptions& opt = {}) {
  auto db = AssetDatabase::parse(kDbJson, "test-db");
  EXPECT_TRUE(db.ok()) << (db.ok() ? "" : db.error().message);
  auto s = load_procthor_json(kRoomJson, "snippet.json", &*db, opt);
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  return std::move(s).value();
}

std::vector<AxisAlignedBox> boxes_of(const Scene& s, SurfaceKind kind) {
  std::vector<AxisAlignedBox> out;
  for (size_t i = 0; i < s.structure.size(); ++i) {
    if (s.structure_kind[i] == kind) out.push_back(aabb_of(s.structure[i]));
  }
  return out;
}

bool has_box(const std::vector<AxisAlignedBox>& boxes, const Eigen::Vector3d& lo,
             const Eigen::Vector3d& hi) {
  for (const auto& b : boxes) {
    if (b.min.isApprox(lo, 1e-9) && b.max.isApprox(hi, 1e-9)) return true;
    if ((b.min - lo).norm() < 1e-9 && (b.max - hi).norm() < 1e-9) return true;
  }
  return false;
}

TEST(Procthor, RoomFloorCeilingAndTaskBox) {
  const Scene s = load_snippet();
  ASSERT_EQ(s.rooms.size(), 1u);
  EXPECT_EQ(s.rooms[0].type, "Kitchen");
  EXPECT_NEAR(s.rooms[0].area(), 12.0, 1e-9);
  EXPECT_NEAR(s.rooms[0].ceiling_height, 2.5, 1e-9);
  EXPECT_GT(polygon_area(s.rooms[0].floor_polygon), 0.0);  // counter-clockwise
  // ENU: Unity z (0..3) becomes y.
  EXPECT_TRUE(s.task_box.min.isApprox(Eigen::Vector3d(0, 0, 0)));
  EXPECT_TRUE(s.task_box.max.isApprox(Eigen::Vector3d(4, 3, 2.5)));
  const auto floors = boxes_of(s, SurfaceKind::kFloor);
  ASSERT_EQ(floors.size(), 1u);
  EXPECT_TRUE(has_box(floors, {0, 0, -0.1}, {4, 3, 0}));
  EXPECT_TRUE(has_box(boxes_of(s, SurfaceKind::kCeiling), {0, 0, 2.5}, {4, 3, 2.6}));
}

TEST(Procthor, WallBoxesAtKnownPositions) {
  const Scene s = load_snippet();
  const auto walls = boxes_of(s, SurfaceKind::kWall);
  const double h = 0.005;  // half of the default 0.01 m wall thickness
  // Wall Unity x = 0, z 0..3 -> ENU x = 0, y 0..3, z 0..2.5: solid.
  EXPECT_TRUE(has_box(walls, {-h, 0, 0}, {h, 3, 2.5}));
  // Wall Unity z = 0 -> ENU y = 0, x 0..4.
  EXPECT_TRUE(has_box(walls, {0, -h, 0}, {4, h, 2.5}));
  // Wall ENU y = 3 (room side + coincident exterior side merged) with the door hole at
  // x 1..2 (from wall0's first point x = 0), 2.0 high: columns [0,1] and [2,4].
  EXPECT_TRUE(has_box(walls, {0, 3 - h, 0}, {1, 3 + h, 2.5}));
  EXPECT_TRUE(has_box(walls, {2, 3 - h, 0}, {4, 3 + h, 2.5}));
  const auto header = boxes_of(s, SurfaceKind::kDoorFrame);
  ASSERT_EQ(header.size(), 1u);
  EXPECT_TRUE(has_box(header, {1, 3 - h, 2.0}, {2, 3 + h, 2.5}));
  // Exterior door closed by a leaf by default.
  const auto leaf = boxes_of(s, SurfaceKind::kDoor);
  ASSERT_EQ(leaf.size(), 1u);
  EXPECT_NEAR(leaf[0].min.x(), 1.0, 1e-9);
  EXPECT_NEAR(leaf[0].max.z(), 2.0, 1e-9);
  // Window on wall ENU x = 4 whose wall0 runs from y = 3 to y = 0: u 0.5..1.5 -> y 2.5..1.5.
  const auto panes = boxes_of(s, SurfaceKind::kWindow);
  ASSERT_EQ(panes.size(), 1u);
  EXPECT_NEAR(panes[0].min.y(), 1.5, 1e-9);
  EXPECT_NEAR(panes[0].max.y(), 2.5, 1e-9);
  EXPECT_NEAR(panes[0].min.z(), 1.0, 1e-9);
  EXPECT_NEAR(panes[0].max.z(), 2.0, 1e-9);
  // 4 wall lines: x=0 (1 box), y=0 (1), y=3 (2 columns + header + leaf),
  // x=4 (2 columns, sill, header, pane) -> no duplicate from the exterior side.
  EXPECT_EQ(walls.size(), 1u + 1u + 2u + 4u);
  ASSERT_EQ(s.doorways.size(), 1u);
  EXPECT_EQ(s.doorways[0].room1, "exterior");
  EXPECT_TRUE(s.doorways[0].closed);
  EXPECT_NEAR(s.doorways[0].width, 1.0, 1e-9);
}

TEST(Procthor, OpenExteriorDoorOption) {
  ProcthorOptions opt;
  opt.close_exterior_doors = false;
  const Scene s = load_snippet(opt);
  EXPECT_TRUE(boxes_of(s, SurfaceKind::kDoor).empty());
  EXPECT_FALSE(s.doorways[0].closed);
}

TEST(Procthor, RotatedObjectBox) {
  const Scene s = load_snippet();
  ASSERT_EQ(s.objects.size(), 3u);  // table, its child, chair
  const SceneObject& table = s.objects[0];
  EXPECT_EQ(table.instance_id, 1);
  EXPECT_EQ(table.category, "DiningTable");
  EXPECT_EQ(table.asset_id, "TestTable");
  EXPECT_EQ(table.source_id, "DiningTable|1|0");
  // Unity (2, 0.4, 1.5) -> ENU (2, 1.5, 0.4).
  EXPECT_TRUE(table.bounds.center.isApprox(Eigen::Vector3d(2, 1.5, 0.4)));
  // Size Unity (x 2, y 0.8, z 1) -> box (2, 1, 0.8); Unity yaw +90 = ENU yaw -90: the box
  // x axis (2 m) points along -y.
  EXPECT_TRUE(table.bounds.half_extents.isApprox(Eigen::Vector3d(1.0, 0.5, 0.4)));
  EXPECT_TRUE(table.bounds.R_world_box.col(0).isApprox(Eigen::Vector3d(0, -1, 0), 1e-12));
  EXPECT_TRUE(table.bounds.R_world_box.col(2).isApprox(Eigen::Vector3d(0, 0, 1), 1e-12));
  const AxisAlignedBox a = aabb_of(table.bounds);
  EXPECT_TRUE(a.min.isApprox(Eigen::Vector3d(1.5, 0.5, 0.0), 1e-12));
  EXPECT_TRUE(a.max.isApprox(Eigen::Vector3d(2.5, 2.5, 0.8), 1e-12));
  // Compound table: top + 4 legs, all inside the bounds.
  EXPECT_EQ(table.parts.size(), 5u);
  for (const auto& p : table.parts) {
    const AxisAlignedBox pa = aabb_of(p);
    EXPECT_TRUE((pa.min.array() >= a.min.array() - 1e-9).all());
    EXPECT_TRUE((pa.max.array() <= a.max.array() + 1e-9).all());
  }
  // Child.
  const SceneObject& mug = s.objects[1];
  EXPECT_EQ(mug.category, "Mug");
  EXPECT_EQ(mug.parent_instance_id, 1);
  EXPECT_EQ(mug.room_id, "room|1");
  EXPECT_EQ(s.objects[2].category, "Chair");
  EXPECT_EQ(s.unknown_asset_count, 0);
}

TEST(Procthor, NoDatabaseUsesCategorySizes) {
  auto s = load_procthor_json(kRoomJson, "snippet.json", nullptr);
  ASSERT_TRUE(s.ok()) << s.error().message;
  const auto& table = s->objects[0];
  EXPECT_EQ(table.category, "DiningTable");  // from the id prefix
  // Typical DiningTable size from categories.yaml: 1.47 x 0.96 x 0.76.
  EXPECT_NEAR(2.0 * table.bounds.half_extents.x(), 1.47, 1e-9);
  EXPECT_NEAR(2.0 * table.bounds.half_extents.z(), 0.76, 1e-9);
  EXPECT_FALSE(s->warnings.empty());
}

TEST(Procthor, UnknownAssetFallsBackAndIsCounted) {
  auto db = AssetDatabase::parse(R"({"Chair": [{"assetId": "TestChair", "objectType": "Chair",
                                     "boundingBox": {"x": 0.5, "y": 0.9, "z": 0.6}}]})",
                                 "small-db");
  ASSERT_TRUE(db.ok());
  auto s = load_procthor_json(kRoomJson, "snippet.json", &*db);
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(s->unknown_asset_count, 2);  // TestTable, TestMug
  EXPECT_EQ(s->objects[0].category, "DiningTable");
  EXPECT_EQ(s->objects.size(), 3u);
}

TEST(Procthor, ErrorsNameFileAndJsonPath) {
  auto bad = load_procthor_json("{\"rooms\": [", "broken.json", nullptr);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("broken.json"), std::string::npos);
  EXPECT_NE(bad.error().message.find("malformed JSON"), std::string::npos);

  nlohmann::json j = nlohmann::json::parse(kRoomJson);
  j["objects"][1].erase("position");
  auto missing = load_procthor_json(j.dump(), "house.json", nullptr);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("house.json"), std::string::npos);
  EXPECT_NE(missing.error().message.find("/objects/1/position"), std::string::npos)
      << missing.error().message;

  j = nlohmann::json::parse(kRoomJson);
  j["walls"][2]["polygon"][1]["z"] = "oops";
  auto typed = load_procthor_json(j.dump(), "house.json", nullptr);
  ASSERT_FALSE(typed.ok());
  EXPECT_NE(typed.error().message.find("/walls/2/polygon/1/z"), std::string::npos)
      << typed.error().message;

  j = nlohmann::json::parse(kRoomJson);
  j["doors"][0]["wall0"] = "wall|nope";
  auto wall = load_procthor_json(j.dump(), "house.json", nullptr);
  ASSERT_FALSE(wall.ok());
  EXPECT_NE(wall.error().message.find("/doors/0/wall0"), std::string::npos);

  auto nofile = load_procthor_file("/nonexistent/house.json", "");
  ASSERT_FALSE(nofile.ok());
  EXPECT_NE(nofile.error().message.find("/nonexistent/house.json"), std::string::npos);
}

// ------------------------------------------------------------------ real ProcTHOR houses
std::filesystem::path procthor_dir() {
  return std::filesystem::path(SAGE_SHARED_DATA_DIR) / "procthor";
}

size_t count_objects(const nlohmann::json& list) {
  size_t n = 0;
  for (const auto& o : list) {
    ++n;
    if (o.contains("children")) n += count_objects(o["children"]);
  }
  return n;
}

void collect(const nlohmann::json& list, std::vector<const nlohmann::json*>& out) {
  for (const auto& o : list) {
    out.push_back(&o);
    if (o.contains("children")) collect(o["children"], out);
  }
}

TEST(ProcthorHouses, AllSharedHousesLoadWithAssetDatabase) {
  const auto dir = procthor_dir();
  if (!std::filesystem::exists(dir / "houses") ||
      !std::filesystem::exists(dir / "asset-database.json")) {
    GTEST_SKIP() << "ProcTHOR reference data not found at " << dir
                 << " (see ../shared/data/README.md)";
  }
  auto db = AssetDatabase::load((dir / "asset-database.json").string());
  ASSERT_TRUE(db.ok()) << db.error().message;
  EXPECT_EQ(db->size(), 1653u);
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir / "houses")) {
    if (e.path().extension() == ".json") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  ASSERT_FALSE(files.empty());
  for (const auto& f : files) {
    SCOPED_TRACE(f.string());
    std::ifstream in(f);
    std::stringstream ss;
    ss << in.rdbuf();
    const nlohmann::json j = nlohmann::json::parse(ss.str());
    auto s = load_procthor_json(ss.str(), f.string(), &*db);
    ASSERT_TRUE(s.ok()) << s.error().message;
    EXPECT_EQ(s->unknown_asset_count, 0);
    // Object count incl. children, and every size from the db.
    ASSERT_EQ(s->objects.size(), count_objects(j["objects"]));
    std::vector<const nlohmann::json*> flat;
    collect(j["objects"], flat);
    for (size_t i = 0; i < flat.size(); ++i) {
      const auto* asset = db->find((*flat[i])["assetId"].get<std::string>());
      ASSERT_NE(asset, nullptr);
      const Eigen::Vector3d want = thor_size_to_enu(asset->size_thor);
      EXPECT_TRUE((2.0 * s->objects[i].bounds.half_extents).isApprox(want, 1e-9));
      EXPECT_EQ(s->objects[i].source_id, (*flat[i])["id"].get<std::string>());
      EXPECT_EQ(s->objects[i].instance_id, static_cast<int32_t>(i) + 1);
    }
    EXPECT_EQ(s->rooms.size(), j["rooms"].size());
    EXPECT_EQ(s->doorways.size(), j["doors"].size());
    // Task box: covers all rooms; volume between the rooms' volume and 2x (L/hallway
    // shapes leave some of the bounding box outside the rooms).
    double room_volume = 0;
    for (const auto& r : s->rooms) room_volume += r.area() * r.ceiling_height;
    EXPECT_GE(s->task_box.volume(), room_volume - 1e-6);
    EXPECT_LE(s->task_box.volume(), 2.0 * room_volume);
    // Free interior volume: most of the rooms' volume (thin walls, furniture), up to the
    // voxel discretisation of the room outlines (+-2 %).
    const double free = explorable_volume(*s, 0.1);
    EXPECT_GT(free, 0.75 * room_volume);
    EXPECT_LT(free, 1.02 * room_volume);
    // Start candidates: present and free for a 0.3 m drone.
    ASSERT_FALSE(s->start_candidates.empty());
    for (const auto& st : s->start_candidates) {
      EXPECT_FALSE(collides(*s, st.position, 0.3)) << st.position.transpose();
      EXPECT_TRUE(s->task_box.contains(st.position));
    }
    // Most objects resolve to a known category.
    const auto& table = CategoryTable::default_table();
    for (const auto& o : s->objects) EXPECT_NE(table.find(o.category), nullptr) << o.category;
  }
}

}  // namespace
}  // namespace sage::sim
