#include "sim/eval/topdown.h"

#include <cmath>
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "sim/scene/mesh_loader.h"

namespace sage::sim::eval {
namespace {

using common::Duration;
using common::Time;
using Eigen::Vector2d;
using Eigen::Vector3d;

Scene small_scene() {
  Scene scene;
  scene.task_box.min = Vector3d(0.0, 0.0, 0.0);
  scene.task_box.max = Vector3d(6.0, 4.0, 2.5);
  scene.structure = {OrientedBox::FromMinMax({0.0, 3.9, 0.0}, {6.0, 4.0, 2.5}),    // wall
                     OrientedBox::FromMinMax({0.0, 0.0, -0.1}, {6.0, 4.0, 0.0})};  // floor
  scene.structure_kind = {SurfaceKind::kWall, SurfaceKind::kFloor};
  SceneObject chair;
  chair.instance_id = 1;
  chair.category = "Chair";
  chair.bounds = OrientedBox::FromMinMax({4.0, 2.0, 0.0}, {4.5, 2.5, 0.9});
  chair.parts = {chair.bounds};
  SceneObject sofa;
  sofa.instance_id = 2;
  sofa.category = "Sofa";
  sofa.bounds = OrientedBox::FromMinMax({0.5, 0.5, 0.0}, {1.5, 1.0, 0.8});
  sofa.parts = {sofa.bounds};
  scene.objects = {chair, sofa};
  return scene;
}

Trajectory line(Time t0) {
  // (1, 2, 0.9) -> (3.5, 2, 0.9) over 10 s, 1 Hz: 1 m from the chair's -x face at x = 3, t = 8 s.
  Trajectory traj;
  for (int i = 0; i <= 10; ++i) {
    traj.push_back({t0 + Duration::from_seconds(i), Vector3d(1.0 + 0.25 * i, 2.0, 0.9)});
  }
  return traj;
}

// The colour the trajectory must have at the pixel containing world (x, 2): the time of the
// pixel centre's projection onto the line.
Rgb expected_trajectory_color(const TopDownView& view, double x) {
  const int i = static_cast<int>(view.to_px({x, 2.0}).x());
  const double xc = view.min_m.x() + (i + 0.5) * view.meters_per_pixel;
  return viridis((xc - 1.0) / 2.5);
}

bool near(Rgb a, Rgb b, int tol) {
  return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol;
}

TEST(EvalTopDown, LayersAndColours) {
  namespace col = topdown_colors;
  const Scene scene = small_scene();
  const std::vector<TargetObject> targets = relevant_targets(scene, {"Chair"});
  const Trajectory traj = line(Time::from_seconds(50.0));
  const ThresholdMetrics m1 = threshold_metrics(traj, targets, 1.0, traj.front().stamp);
  const std::vector<ThresholdMetrics> reach = {m1};
  auto pic = render_top_down(scene, targets, traj, reach);
  ASSERT_TRUE(pic.ok()) << pic.error().message;
  // Extent 7 x 5 m at 0.025 m/px plus the 16 px legend.
  EXPECT_EQ(pic->image.width, 280);
  EXPECT_EQ(pic->image.height, 200 + 16);
  auto px = [&](double x, double y) {
    const Vector2d p = pic->view.to_px({x, y});
    return pic->image.at(static_cast<int>(p.x()), static_cast<int>(p.y()));
  };
  EXPECT_TRUE(near(px(2.0, 2.01), expected_trajectory_color(pic->view, 2.0), 1));  // t ~ 4 s
  EXPECT_TRUE(near(px(2.6, 2.0), expected_trajectory_color(pic->view, 2.6), 1));   // t ~ 6.4 s
  EXPECT_TRUE(near(px(2.6, 2.0), viridis(0.64), 4));
  EXPECT_EQ(px(4.25, 2.25), col::kRelevant);
  EXPECT_EQ(px(1.0, 0.75), col::kObject);  // sofa: not relevant
  EXPECT_EQ(px(3.0, 3.95), col::kWall);
  EXPECT_EQ(px(5.5, 0.5), col::kTaskBox);  // the floor is not drawn
  EXPECT_EQ(px(-0.3, -0.3), col::kBackground);
  EXPECT_EQ(px(4.25, 2.5 + 1.0), col::kRing[0]);  // 1 m ring above the chair
  EXPECT_EQ(px(4.25, 2.0 - 1.5), col::kRing[1]);  // 1.5 m ring below it
  EXPECT_EQ(px(1.0, 2.0), col::kStartInner);
  // First reach at 1 m: x = 4.0 - 1.0 on the line (y and z are within the chair's extent).
  ASSERT_TRUE(m1.first_reach_position_m.has_value());
  EXPECT_NEAR(m1.first_reach_position_m->x(), 3.0, 1e-6);
  EXPECT_EQ(px(3.0, 2.0), col::kRing[0]);
  // Legend: viridis from left to right.
  EXPECT_EQ(pic->image.at(8, 208), viridis(0.5 / 264.0));
}

TEST(EvalTopDown, FoundInstancesAboveHalfTheMaxAreOutlined) {
  namespace col = topdown_colors;
  const Scene scene = small_scene();
  const std::vector<TargetObject> targets = relevant_targets(scene, {"Chair"});
  // A found box around the chair (a little larger, as a voxel hull is) and a weak one on the
  // sofa (below half the running max: not drawn).
  const std::vector<FoundObject> found = {{{3.9, 1.9, 0.0}, {4.6, 2.6, 0.9}, 1.0},
                                          {{0.5, 0.5, 0.0}, {1.5, 1.0, 0.8}, 0.49}};
  auto pic = render_top_down(scene, targets, {}, {}, {}, found);
  ASSERT_TRUE(pic.ok()) << pic.error().message;
  auto px = [&](double x, double y) {
    const Vector2d p = pic->view.to_px({x, y});
    return pic->image.at(static_cast<int>(p.x()), static_cast<int>(p.y()));
  };
  EXPECT_EQ(px(3.9, 2.25), col::kFound);   // left edge of the found box
  EXPECT_EQ(px(4.25, 2.6), col::kFound);   // top edge
  EXPECT_EQ(px(4.25, 2.25), col::kRelevant);  // inside: the ground-truth footprint
  EXPECT_EQ(px(0.5, 0.75), col::kObject);  // the sofa's weak instance is not drawn
  TopDownConfig all;
  all.found_min_normalized = 0.4;
  auto pic2 = render_top_down(scene, targets, {}, {}, all, found);
  ASSERT_TRUE(pic2.ok());
  const Vector2d p = pic2->view.to_px({0.5, 0.75});
  EXPECT_EQ(pic2->image.at(static_cast<int>(p.x()), static_cast<int>(p.y())), col::kFound);
}

TEST(EvalTopDown, WritesAndDecodesPng) {
  const Scene scene = small_scene();
  const std::vector<TargetObject> targets = relevant_targets(scene, {"Chair"});
  const Trajectory traj = line(Time::from_seconds(0.0));
  const std::string path = std::string(SAGE_BINARY_DIR) + "/sim_eval_test_out/topdown.png";
  ASSERT_TRUE(write_top_down_png(path, scene, targets, traj, {}).ok());
  auto img = read_png(path);
  ASSERT_TRUE(img.ok()) << img.error().message;
  EXPECT_EQ(img->width, 280);
  EXPECT_EQ(img->height, 216);
  auto pic = render_top_down(scene, targets, traj, {});
  ASSERT_TRUE(pic.ok());
  const Vector2d p = pic->view.to_px({2.0, 2.01});
  EXPECT_TRUE(near(img->at(static_cast<int>(p.x()), static_cast<int>(p.y())),
                   expected_trajectory_color(pic->view, 2.0), 1));
}

TEST(EvalTopDown, BoundedSize) {
  Scene scene = small_scene();
  scene.task_box.max = Vector3d(400.0, 10.0, 2.5);
  TopDownConfig config;
  config.max_side_px = 1000;
  auto pic = render_top_down(scene, {}, {}, {}, config);
  ASSERT_TRUE(pic.ok());
  EXPECT_LE(pic->image.width, 1000);
  EXPECT_LE(pic->image.height, 1000);
  config.meters_per_pixel = 0.0;
  EXPECT_FALSE(render_top_down(scene, {}, {}, {}, config).ok());
}

TEST(TopDown, DrawsMeshWallsAndObjects) {
  namespace col = topdown_colors;
  Scene scene;
  scene.meshes.push_back(box_surface_mesh({OrientedBox::FromMinMax({0, 0, 0}, {4, 4, 2.5})}));
  scene.meshes.push_back(
      box_surface_mesh({OrientedBox::FromMinMax({1, 1, 0}, {2, 2, 0.8})}, 1, SurfaceKind::kObject));
  scene.task_box.max = Vector3d(4, 4, 2.5);
  auto pic = render_top_down(scene, {}, {}, {});
  ASSERT_TRUE(pic.ok()) << pic.error().message;
  auto px = [&](double x, double y) {
    const Vector2d p = pic->view.to_px({x, y});
    return pic->image.at(static_cast<int>(p.x()), static_cast<int>(p.y()));
  };
  EXPECT_EQ(px(1.5, 1.5), col::kObject);
  EXPECT_EQ(px(3.0, 3.0), col::kTaskBox);  // floor and ceiling triangles are not drawn
  EXPECT_EQ(px(0.0, 2.0), col::kWall);     // zero-thickness wall, stroked
  EXPECT_EQ(px(2.0, 4.0), col::kWall);
}

}  // namespace
}  // namespace sage::sim::eval
