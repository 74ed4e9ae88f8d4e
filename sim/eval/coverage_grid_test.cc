#include "sim/eval/coverage_grid.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/eval/metrics.h"
#include "sim/eval/topdown.h"
#include "sim/scene/mesh_loader.h"

namespace sage::sim::eval {
namespace {

using Eigen::Vector3d;

// A closed room with interior [0, x] x [0, y] x [0, h], shell thickness t, shifted by o.
std::vector<OrientedBox> closed_room(const Vector3d& o, double x, double y, double h,
                                     double t = 0.1) {
  auto box = [&](Vector3d a, Vector3d b) { return OrientedBox::FromMinMax(o + a, o + b); };
  return {box({-t, -t, -t}, {x + t, y + t, 0}),     // floor
          box({-t, -t, h}, {x + t, y + t, h + t}),  // ceiling
          box({-t, -t, 0}, {0, y + t, h}),          // x-
          box({x, -t, 0}, {x + t, y + t, h}),       // x+
          box({0, -t, 0}, {x, 0, h}),               // y-
          box({0, y, 0}, {x, y + t, h})};           // y+
}

AxisAlignedBox task_box(const Vector3d& min, const Vector3d& max) {
  AxisAlignedBox b;
  b.min = min;
  b.max = max;
  return b;
}

TEST(EvalGroundTruthGrid, EmptyRoomReachableIsTheErodedInterior) {
  // Grid origin -0.52: voxel centres at 0.03 + 0.1 k, so the eroded boundary (0.15 m from
  // the walls) never falls on a centre and the voxel count is exact:
  // (4 - 0.3) * (4 - 0.3) * (2.5 - 0.3) = 30.118 m^3.
  const std::vector<OrientedBox> solids = closed_room(Vector3d::Zero(), 4.0, 4.0, 2.5);
  const AxisAlignedBox tb = task_box(Vector3d::Constant(-0.52), {4.5, 4.5, 3.0});
  auto g = GroundTruthGrid::build(solids, tb, {2.0, 2.0, 1.2}, CoverageGridConfig{});
  ASSERT_TRUE(g.ok()) << g.error().message;
  EXPECT_NEAR(g->reachable_m3(), 3.7 * 3.7 * 2.2, 1e-6);
  EXPECT_EQ(g->geometry().dims, Eigen::Vector3i(51, 51, 36));
  EXPECT_TRUE(g->reachable(g->geometry().voxel_of({2.0, 2.0, 1.2})));
  EXPECT_TRUE(g->occupied(g->geometry().voxel_of({-0.05, 2.0, 1.2})));   // wall
  EXPECT_FALSE(g->reachable(g->geometry().voxel_of({-0.3, 2.0, 1.2})));  // outside the room
}

TEST(EvalGroundTruthGrid, EmptyRoomWithinVoxelToleranceForAnyAlignment) {
  const double analytic = 3.7 * 3.7 * 2.2;
  const double surface = 2.0 * (3.7 * 3.7 + 2.0 * 3.7 * 2.2);
  for (double offset : {0.0, 0.013, 0.037, 0.05, 0.071, 0.094}) {
    const Vector3d o = Vector3d::Constant(offset);
    auto g =
        GroundTruthGrid::build(closed_room(o, 4.0, 4.0, 2.5),
                               task_box(o - Vector3d::Constant(0.5), o + Vector3d(4.5, 4.5, 3.0)),
                               o + Vector3d(2.0, 2.0, 1.2), CoverageGridConfig{});
    ASSERT_TRUE(g.ok()) << g.error().message;
    // Each face of the eroded box moves by at most half a voxel (plus edge terms).
    EXPECT_NEAR(g->reachable_m3(), analytic, 0.5 * surface * 0.1 + 0.2) << "offset " << offset;
  }
}

TEST(EvalGroundTruthGrid, SealedInteriorBoxIsNotReachableFromOutside) {
  // 6 x 6 x 2.5 room containing a sealed hollow box: interior [3.6, 5.4]^2 x [0.6, 1.9].
  const Vector3d origin = Vector3d::Constant(-0.52);
  std::vector<OrientedBox> solids = closed_room(Vector3d::Zero(), 6.0, 6.0, 2.5);
  const std::vector<OrientedBox> shell = closed_room({3.6, 3.6, 0.6}, 1.8, 1.8, 1.3);
  solids.insert(solids.end(), shell.begin(), shell.end());
  const AxisAlignedBox tb = task_box(origin, {6.5, 6.5, 3.0});
  auto outside = GroundTruthGrid::build(solids, tb, {1.5, 1.5, 1.2}, CoverageGridConfig{});
  auto inside = GroundTruthGrid::build(solids, tb, {4.5, 4.5, 1.2}, CoverageGridConfig{});
  ASSERT_TRUE(outside.ok()) << outside.error().message;
  ASSERT_TRUE(inside.ok()) << inside.error().message;
  const Eigen::Vector3i centre = outside->geometry().voxel_of({4.5, 4.5, 1.2});
  EXPECT_TRUE(outside->clear(centre));
  EXPECT_FALSE(outside->reachable(centre));
  // From inside, exactly the eroded sealed interior: 1.5 * 1.5 * 1.0.
  EXPECT_NEAR(inside->reachable_m3(), 2.25, 1e-6);
  EXPECT_FALSE(inside->reachable(outside->geometry().voxel_of({1.5, 1.5, 1.2})));
  // Outer room eroded minus the shell grown by the radius.
  const double room = 5.7 * 5.7 * 2.2;
  const double shell_grown = 2.3 * 2.3 * 1.8;
  EXPECT_NEAR(outside->reachable_m3(), room - shell_grown, 0.5);
}

TEST(EvalGroundTruthGrid, ThinPaneSeparatesHalvesEvenWithZeroRadius) {
  std::vector<OrientedBox> solids = closed_room(Vector3d::Zero(), 4.0, 4.0, 2.5);
  solids.push_back(OrientedBox::FromMinMax({1.995, 0.0, 0.0}, {2.005, 4.0, 2.5}));  // 1 cm
  CoverageGridConfig config;
  config.drone_radius_m = 0.0;
  auto g = GroundTruthGrid::build(solids, task_box(Vector3d::Constant(-0.52), {4.5, 4.5, 3.0}),
                                  {1.0, 2.0, 1.2}, config);
  ASSERT_TRUE(g.ok()) << g.error().message;
  EXPECT_FALSE(g->reachable(g->geometry().voxel_of({3.0, 2.0, 1.2})));
  EXPECT_TRUE(g->reachable(g->geometry().voxel_of({1.9, 2.0, 1.2})));
  EXPECT_TRUE(g->occupied(g->geometry().voxel_of({2.0, 2.0, 1.2})));
}

TEST(EvalGroundTruthGrid, RejectsBadStarts) {
  const std::vector<OrientedBox> solids = closed_room(Vector3d::Zero(), 4.0, 4.0, 2.5);
  const AxisAlignedBox tb = task_box(Vector3d::Constant(-0.52), {4.5, 4.5, 3.0});
  EXPECT_FALSE(GroundTruthGrid::build(solids, tb, {9.0, 2.0, 1.2}, {}).ok());   // outside
  EXPECT_FALSE(GroundTruthGrid::build(solids, tb, {0.05, 2.0, 1.2}, {}).ok());  // at the wall
  CoverageGridConfig bad;
  bad.resolution_m = 0.0;
  EXPECT_FALSE(GroundTruthGrid::build(solids, tb, {2.0, 2.0, 1.2}, bad).ok());
}

TEST(EvalGroundTruthGrid, BuildsFromAScene) {
  Scene scene;
  scene.structure = closed_room(Vector3d::Zero(), 4.0, 4.0, 2.5);
  scene.structure_kind.assign(scene.structure.size(), SurfaceKind::kWall);
  SceneObject table;
  table.instance_id = 1;
  table.category = "DiningTable";
  table.parts = {OrientedBox::FromMinMax({1.0, 1.0, 0.0}, {2.0, 2.0, 0.8})};
  table.bounds = table.parts[0];
  scene.objects.push_back(table);
  scene.task_box = task_box(Vector3d::Constant(-0.52), {4.5, 4.5, 3.0});
  auto g = GroundTruthGrid::build(scene, {3.0, 3.0, 1.2}, CoverageGridConfig{});
  ASSERT_TRUE(g.ok()) << g.error().message;
  EXPECT_TRUE(g->occupied(g->geometry().voxel_of({1.5, 1.5, 0.4})));
  EXPECT_LT(g->reachable_m3(), 3.7 * 3.7 * 2.2 - 0.9);  // the table (grown) is not reachable
}

// ---- Mesh scenes. ----

TEST(EvalGroundTruthGrid, MeshRoomReachableIsTheErodedInterior) {
  // Zero-thickness triangle room [0, 4]^2 x [0, 2.5]: same analytic value as the box room
  // (clearance is the distance to the inner surfaces either way).
  Scene scene;
  scene.meshes.push_back(box_surface_mesh({OrientedBox::FromMinMax({0, 0, 0}, {4, 4, 2.5})}));
  scene.task_box = task_box(Vector3d::Constant(-0.52), {4.5, 4.5, 3.0});
  auto g = GroundTruthGrid::build(scene, {2.0, 2.0, 1.2}, CoverageGridConfig{});
  ASSERT_TRUE(g.ok()) << g.error().message;
  EXPECT_NEAR(g->reachable_m3(), 3.7 * 3.7 * 2.2, 1e-6);
  EXPECT_TRUE(g->occupied(g->geometry().voxel_of({0.0, 2.0, 1.2})));   // wall triangles
  EXPECT_TRUE(g->occupied(g->geometry().voxel_of({2.0, 2.0, 0.01})));  // floor triangles
  EXPECT_FALSE(g->occupied(g->geometry().voxel_of({0.2, 2.0, 1.2})));
  EXPECT_FALSE(g->reachable(g->geometry().voxel_of({-0.3, 2.0, 1.2})));  // outside
  // Any alignment: within the voxel tolerance of the box-room test.
  const double surface = 2.0 * (3.7 * 3.7 + 2.0 * 3.7 * 2.2);
  for (double offset : {0.0, 0.013, 0.05, 0.094}) {
    const Vector3d o = Vector3d::Constant(offset);
    Scene shifted;
    shifted.meshes.push_back(
        box_surface_mesh({OrientedBox::FromMinMax(o, o + Vector3d(4, 4, 2.5))}));
    shifted.task_box = task_box(o - Vector3d::Constant(0.5), o + Vector3d(4.5, 4.5, 3.0));
    auto h = GroundTruthGrid::build(shifted, o + Vector3d(2.0, 2.0, 1.2), CoverageGridConfig{});
    ASSERT_TRUE(h.ok()) << h.error().message;
    EXPECT_NEAR(h->reachable_m3(), 3.7 * 3.7 * 2.2, 0.5 * surface * 0.1 + 0.2) << offset;
  }
}

TEST(EvalGroundTruthGrid, MeshThinWallIsWatertightWithZeroRadius) {
  // A single vertical quad splitting a closed mesh room; drone radius 0: the triangles alone
  // must seal it at any alignment.
  for (double x : {2.0, 2.03, 2.05, 2.0999}) {
    Scene scene;
    scene.meshes.push_back(box_surface_mesh({OrientedBox::FromMinMax({0, 0, 0}, {4, 4, 2.5})}));
    MeshSurface pane;
    pane.vertices = {{x, -0.5, -0.5}, {x + 0.3, 4.5, -0.5}, {x + 0.3, 4.5, 3.0}, {x, -0.5, 3.0}};
    pane.triangles = {{0, 1, 2}, {0, 2, 3}};
    scene.meshes.push_back(pane);
    scene.task_box = task_box({0.0, 0.0, 0.0}, {4.0, 4.0, 2.5});
    CoverageGridConfig c;
    c.drone_radius_m = 0.0;
    auto g = GroundTruthGrid::build(scene, {0.5, 2.0, 1.2}, c);
    ASSERT_TRUE(g.ok()) << g.error().message;
    EXPECT_FALSE(g->reachable(g->geometry().voxel_of({3.8, 2.0, 1.2}))) << x;
    EXPECT_LT(g->reachable_m3(), 0.6 * 4.0 * 4.0 * 2.5) << x;
  }
}

TEST(EvalGroundTruthGrid, MeshSceneMatchesTheEquivalentBoxScene) {
  // The box room with a table, exported as triangles and reloaded as a mesh: the same
  // reachable volume within a voxel tolerance (float vertices flip a few boundary voxels).
  Scene box;
  box.name = "box room";
  box.structure = closed_room(Vector3d::Zero(), 4.0, 4.0, 2.5);
  box.structure_kind.assign(box.structure.size(), SurfaceKind::kWall);
  SceneObject table;
  table.instance_id = 1;
  table.category = "DiningTable";
  table.parts = {OrientedBox::FromMinMax({1.0, 1.0, 0.0}, {2.0, 2.0, 0.8})};
  table.bounds = table.parts[0];
  box.objects.push_back(table);
  box.task_box = task_box(Vector3d::Constant(-0.52), {4.5, 4.5, 3.0});
  const std::string dir = ::testing::TempDir();
  ASSERT_TRUE(write_mesh_scene(box, dir + "/eval_box_room.obj", dir + "/eval_box_room.json").ok());
  auto mesh =
      load_scene("mesh:" + dir + "/eval_box_room.obj,labels=" + dir + "/eval_box_room.json");
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  ASSERT_EQ(mesh->objects.size(), 1u);
  EXPECT_TRUE(mesh->objects[0].bounds.center.isApprox(table.bounds.center, 1e-6));
  auto gb = GroundTruthGrid::build(box, {3.0, 3.0, 1.2}, CoverageGridConfig{});
  auto gm = GroundTruthGrid::build(*mesh, {3.0, 3.0, 1.2}, CoverageGridConfig{});
  ASSERT_TRUE(gb.ok() && gm.ok());
  EXPECT_NEAR(gm->reachable_m3(), gb->reachable_m3(), 0.01);
  RecordProperty("box_reachable_m3", std::to_string(gb->reachable_m3()));
  RecordProperty("mesh_reachable_m3", std::to_string(gm->reachable_m3()));

  // Same for a whole built-in house.
  auto house = load_scene("builtin:apartment");
  ASSERT_TRUE(house.ok());
  ASSERT_TRUE(
      write_mesh_scene(*house, dir + "/eval_apartment.obj", dir + "/eval_apartment.json").ok());
  auto house_mesh = load_mesh_file(dir + "/eval_apartment.obj", dir + "/eval_apartment.json");
  ASSERT_TRUE(house_mesh.ok()) << house_mesh.error().message;
  const Vector3d start = house->start_candidates.front().position;
  // The built-in house is on a 0.05 m lattice, so many voxel centres lie exactly at the
  // drone radius from a wall; the mesh's float vertices would flip whole layers of them.
  // A generic grid origin avoids such ties (the geometry itself is unchanged).
  for (Scene* s : {&*house, &*house_mesh}) s->task_box.min += Vector3d(0.013, 0.027, 0.011);
  auto hb = GroundTruthGrid::build(*house, start, CoverageGridConfig{});
  auto hm = GroundTruthGrid::build(*house_mesh, start, CoverageGridConfig{});
  ASSERT_TRUE(hb.ok() && hm.ok());
  const double tol = 0.001 * hb->reachable_m3();
  EXPECT_NEAR(hm->reachable_m3(), hb->reachable_m3(), tol);
  RecordProperty("apartment_box_reachable_m3", std::to_string(hb->reachable_m3()));
  RecordProperty("apartment_mesh_reachable_m3", std::to_string(hm->reachable_m3()));
}

// ---- Observed volume. ----

// Camera at the origin looking along +x (optical z -> world x, x -> -y, y -> -z).
Eigen::Isometry3d camera_looking_along_x() {
  Eigen::Matrix3d R;
  R.col(0) = Vector3d(0, -1, 0);
  R.col(1) = Vector3d(0, 0, -1);
  R.col(2) = Vector3d(1, 0, 0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  return T;
}

DepthCameraModel epee_like_camera() {
  DepthCameraModel c;
  c.width = 640;
  c.height = 480;
  c.fx = c.fy = 320.0;
  c.cx = 319.5;
  c.cy = 239.5;
  c.min_range_m = 0.1;
  c.max_range_m = 5.0;
  return c;
}

TEST(EvalObservedVolume, AxisRayMarksTheVoxelsItCrosses) {
  const std::vector<OrientedBox> none;
  auto g = GroundTruthGrid::build(none, task_box(Vector3d::Zero(), {1.0, 1.0, 1.0}),
                                  {0.55, 0.55, 0.55}, CoverageGridConfig{});
  ASSERT_TRUE(g.ok()) << g.error().message;
  ObservedVolume obs(*g, {});
  obs.add_ray({0.05, 0.05, 0.05}, {0.55, 0.05, 0.05}, false);
  EXPECT_EQ(obs.observed_count(), 5);
  obs.add_ray({0.05, 0.05, 0.05}, {0.55, 0.05, 0.05}, true);
  EXPECT_EQ(obs.observed_count(), 6);
  // A ray from outside the grid is clipped; it crosses the whole row.
  obs.add_ray({-2.0, 0.35, 0.05}, {3.0, 0.35, 0.05}, true);
  EXPECT_EQ(obs.observed_count(), 16);
  EXPECT_NEAR(obs.explored_gt_m3(), 16e-3, 1e-12);
}

TEST(EvalObservedVolume, WallAtFourMetresCoversTheFrustum) {
  // Wall x in [4, 4.5]. Grid 0.05 m with origin -0.513 (no ties at the wall face): the voxel
  // layer holding the hit points is [3.987, 4.037) (centres 4.012, inside the wall, so
  // occupied). The marked set is the frustum up to that layer's far face, V = h^3 for this
  // 90 x 73.7 deg camera (base 2h x 1.5h), plus the partly covered voxels along its sides.
  const Vector3d origin(-0.513, -4.513, -3.513);
  const std::vector<OrientedBox> wall = {
      OrientedBox::FromMinMax({4.0, -5.0, -4.0}, {4.5, 5.0, 4.0})};
  CoverageGridConfig config;
  config.resolution_m = 0.05;
  auto g = GroundTruthGrid::build(wall, task_box(origin, {4.6, 4.6, 3.6}), {0.0, 0.0, 0.0}, config);
  ASSERT_TRUE(g.ok()) << g.error().message;
  const DepthCameraModel cam = epee_like_camera();
  const std::vector<float> depth(640 * 480, 4.0f);
  ObservedVolume obs(*g, {.pixel_stride = 1});
  ASSERT_TRUE(obs.add_depth_frame(camera_looking_along_x(), cam, depth).ok());
  const double h = 4.037;
  const double expected = h * h * h;
  RecordProperty("explored_gt_m3", std::to_string(obs.explored_gt_m3()));
  RecordProperty("frustum_m3", std::to_string(expected));
  EXPECT_NEAR(obs.explored_gt_m3() / expected, 1.0, 0.05) << obs.explored_gt_m3();
  // The occupied observed voxels are the hit layer: 8 m x 6 m at 0.05 m.
  EXPECT_NEAR(obs.observed_occupied_count() / (8.0 * 6.0 / 0.0025), 1.0, 0.05)
      << obs.observed_occupied_count();
  // Stride 2 loses less than 2 % at this range.
  ObservedVolume strided(*g, {.pixel_stride = 2});
  ASSERT_TRUE(strided.add_depth_frame(camera_looking_along_x(), cam, depth).ok());
  EXPECT_NEAR(strided.explored_gt_m3() / obs.explored_gt_m3(), 1.0, 0.02);
}

TEST(EvalObservedVolume, NoReturnPolicyAndRangeTruncation) {
  const std::vector<OrientedBox> none;
  auto g = GroundTruthGrid::build(none, task_box({-0.513, -3.013, -3.013}, {6.0, 3.0, 3.0}),
                                  {0.0, 0.0, 0.0}, CoverageGridConfig{});
  ASSERT_TRUE(g.ok()) << g.error().message;
  DepthCameraModel cam = epee_like_camera();
  cam.width = 64;
  cam.height = 48;
  cam.fx = cam.fy = 32.0;
  cam.cx = 31.5;
  cam.cy = 23.5;
  cam.max_range_m = 2.0;
  const std::vector<float> nan(64 * 48, std::numeric_limits<float>::quiet_NaN());
  ObservedVolume skip(*g, {});
  ASSERT_TRUE(skip.add_depth_frame(camera_looking_along_x(), cam, nan).ok());
  EXPECT_EQ(skip.observed_count(), 0);
  ObservedVolume free_to_max(*g, {.no_return_is_free_to_max_range = true});
  ASSERT_TRUE(free_to_max.add_depth_frame(camera_looking_along_x(), cam, nan).ok());
  // A reading beyond max range is truncated there: same set as the no-return policy.
  const std::vector<float> far(64 * 48, 9.0f);
  ObservedVolume truncated(*g, {});
  ASSERT_TRUE(truncated.add_depth_frame(camera_looking_along_x(), cam, far).ok());
  EXPECT_GT(free_to_max.observed_count(), 0);
  EXPECT_EQ(truncated.observed_count(), free_to_max.observed_count());
  EXPECT_FALSE(truncated.observed(g->geometry().voxel_of({2.5, 0.0, 0.0})));
  // Wrong image size is an error.
  EXPECT_FALSE(
      truncated.add_depth_frame(camera_looking_along_x(), cam, std::vector<float>(10, 1.0f)).ok());
}

TEST(EvalGroundTruthGrid, BuiltinApartment) {
  auto scene = load_scene("builtin:apartment");
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  ASSERT_FALSE(scene->start_candidates.empty());
  const auto t0 = std::chrono::steady_clock::now();
  auto g =
      GroundTruthGrid::build(*scene, scene->start_candidates[0].position, CoverageGridConfig{});
  const auto t1 = std::chrono::steady_clock::now();
  ASSERT_TRUE(g.ok()) << g.error().message;
  const double explorable = explorable_volume(*scene, 0.1);
  RecordProperty("build_ms",
                 std::to_string(std::chrono::duration<double, std::milli>(t1 - t0).count()));
  RecordProperty("reachable_m3", std::to_string(g->reachable_m3()));
  RecordProperty("explorable_m3", std::to_string(explorable));
  // Every room is connected by doors, so the reachable volume is the explorable volume eroded
  // by the drone radius: smaller, but most of it.
  EXPECT_LT(g->reachable_m3(), explorable);
  EXPECT_GT(g->reachable_m3(), 0.6 * explorable);
  // Starting in another room gives the same component.
  auto g2 =
      GroundTruthGrid::build(*scene, scene->start_candidates.back().position, CoverageGridConfig{});
  ASSERT_TRUE(g2.ok());
  EXPECT_EQ(g2->reachable_count(), g->reachable_count());

  // One EPEE frame from the start, looking along the start yaw.
  const StartPose& start = scene->start_candidates[0];
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = start.position;
  T.linear() = Eigen::AngleAxisd(start.yaw, Vector3d::UnitZ()).toRotationMatrix() *
               camera_looking_along_x().linear();
  const std::vector<float> depth(640 * 480, 3.0f);
  ObservedVolume obs(*g, {.pixel_stride = 1});
  const auto t2 = std::chrono::steady_clock::now();
  ASSERT_TRUE(obs.add_depth_frame(T, epee_like_camera(), depth).ok());
  const auto t3 = std::chrono::steady_clock::now();
  RecordProperty("frame_ms",
                 std::to_string(std::chrono::duration<double, std::milli>(t3 - t2).count()));
  EXPECT_GT(obs.explored_gt_m3(), 0.0);
  // Pixel stride 4 (6 cm between rays at 5 m for fx = 320): nearly the same set, 16x fewer rays.
  ObservedVolume strided(*g, {.pixel_stride = 4});
  const auto t4 = std::chrono::steady_clock::now();
  ASSERT_TRUE(strided.add_depth_frame(T, epee_like_camera(), depth).ok());
  const auto t5 = std::chrono::steady_clock::now();
  RecordProperty("frame_stride4_ms",
                 std::to_string(std::chrono::duration<double, std::milli>(t5 - t4).count()));
  RecordProperty("stride4_ratio", std::to_string(strided.explored_gt_m3() / obs.explored_gt_m3()));
  EXPECT_GT(strided.explored_gt_m3(), 0.97 * obs.explored_gt_m3());

  // Top-down picture with a polyline through the start candidates (an eyeball artefact).
  Trajectory traj;
  for (size_t i = 0; i < scene->start_candidates.size(); ++i) {
    traj.push_back({common::Time::from_seconds(2.0 * static_cast<double>(i)),
                    scene->start_candidates[i].position});
  }
  const std::vector<TargetObject> chairs = relevant_targets(*scene, {"Chair"});
  auto m = threshold_metrics(traj, chairs, 1.0, traj.front().stamp);
  auto m15 = threshold_metrics(traj, chairs, 1.5, traj.front().stamp);
  const std::vector<ThresholdMetrics> reach = {m, m15};
  EXPECT_TRUE(
      write_top_down_png(std::string(SAGE_BINARY_DIR) + "/sim_eval_test_out/apartment_chair.png",
                         *scene, chairs, traj, reach)
          .ok());
}

}  // namespace
}  // namespace sage::sim::eval
