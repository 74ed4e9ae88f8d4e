#include "sim/core/simulator.h"

#include <gtest/gtest.h>

#include "sim/core/scripted_tour.h"
#include "sim/render/renderer.h"
#include "sim/scene/mesh_loader.h"

namespace sage::sim {
namespace {

std::unique_ptr<Simulator> make(uint64_t seed, SimConfig config = {}) {
  auto scene = load_scene("builtin:apartment");
  EXPECT_TRUE(scene.ok()) << scene.error().message;
  auto start = seeded_start(scene.value(), seed, config.start_height_m);
  EXPECT_TRUE(start.ok());
  auto sim = Simulator::create(std::move(scene).value(), start.value(), config, seed);
  EXPECT_TRUE(sim.ok()) << sim.error().message;
  return std::move(sim).value();
}

TEST(Simulator, FirstStepIsTheStartStateAndCameraRunsAtHalfTheTickRate) {
  auto sim = make(3);
  const SimFrame f0 = sim->step();  // a copy: step() reuses its frame
  EXPECT_EQ(f0.tick, 0u);
  EXPECT_EQ(f0.stamp, Simulator::epoch());
  EXPECT_TRUE(f0.has_camera);
  EXPECT_EQ(f0.images.depth.depth_mm.width, 640);
  EXPECT_EQ(f0.images.depth.depth_mm.encoding, "16UC1");
  EXPECT_EQ(f0.images.color.instance.encoding, "32SC1");
  const auto p0 = f0.odometry.T_world_body.position;
  EXPECT_NEAR(p0.z(), 1.2, 1e-12);
  const SimFrame& f1 = sim->step();
  EXPECT_EQ(f1.tick, 1u);
  EXPECT_FALSE(f1.has_camera);
  EXPECT_NEAR((f1.stamp - f0.stamp).seconds(), 1.0 / 30.0, 1e-9);
  // No command: the vehicle hovers where it started.
  EXPECT_TRUE(f1.odometry.T_world_body.position.isApprox(p0, 1e-12));
  EXPECT_GT(sim->explored_gt_m3(), 1.0);
  EXPECT_GT(sim->reachable_m3(), 100.0);
}

TEST(Simulator, ColourOnEveryNthCameraFrameDepthOnAll) {
  SimConfig config;
  config.color_every_n_frames = 3;
  auto sim = make(3, config);
  auto reference = make(3);  // colour on every camera frame
  int camera = 0, colour = 0;
  for (int tick = 0; tick < 13; ++tick) {
    const SimFrame f = sim->step();
    const SimFrame& r = reference->step();
    EXPECT_EQ(f.has_camera, tick % 2 == 0) << tick;
    EXPECT_EQ(f.has_color, tick % 6 == 0) << tick;  // camera frames 0, 3, 6 (ticks 0, 6, 12)
    EXPECT_EQ(r.has_color, r.has_camera) << tick;
    if (!f.has_camera) continue;
    ++camera;
    // Depth is the same whether or not colour was rendered with it.
    EXPECT_EQ(f.images.depth.depth_mm.data, r.images.depth.depth_mm.data) << tick;
    if (f.has_color) {
      ++colour;
      EXPECT_EQ(f.images.color.rgb.data, r.images.color.rgb.data) << tick;
      EXPECT_EQ(f.images.color.instance.data, r.images.color.instance.data) << tick;
    }
  }
  EXPECT_EQ(camera, 7);
  EXPECT_EQ(colour, 3);
  config.color_every_n_frames = 0;
  auto scene = load_scene("builtin:apartment");
  ASSERT_TRUE(scene.ok());
  auto start = seeded_start(scene.value(), 3, config.start_height_m);
  ASSERT_TRUE(start.ok());
  EXPECT_FALSE(Simulator::create(std::move(scene).value(), start.value(), config, 3).ok());
}

TEST(Simulator, AnIndependentColourCameraHasItsOwnTicks) {
  SimConfig config;
  config.camera_every_n_ticks = 3;
  config.color_every_n_frames = 2;
  config.color_offset_ticks = 1;
  auto sim = make(3, config);
  SimConfig same = config;
  same.color_offset_ticks = 0;
  auto reference = make(3, same);
  int colour = 0;
  for (int tick = 0; tick < 14; ++tick) {
    const SimFrame f = sim->step();
    const SimFrame& r = reference->step();
    EXPECT_EQ(f.has_camera, tick % 3 == 0) << tick;
    // Colour one tick after every second camera frame: ticks 1, 7, 13; never with depth.
    EXPECT_EQ(f.has_color, tick % 6 == 1) << tick;
    if (f.has_camera) {
      EXPECT_EQ(f.images.depth.depth_mm.data, r.images.depth.depth_mm.data) << tick;
    }
    if (f.has_color) {
      ++colour;
      EXPECT_EQ(f.images.color.rgb.width, sim->rig().color.width);
      EXPECT_FALSE(f.images.color.instance.data.empty());
    }
  }
  EXPECT_EQ(colour, 3);
  config.color_offset_ticks = 3;  // not below camera_every_n_ticks
  auto scene = load_scene("builtin:apartment");
  ASSERT_TRUE(scene.ok());
  auto start = seeded_start(scene.value(), 3, config.start_height_m);
  ASSERT_TRUE(start.ok());
  EXPECT_FALSE(Simulator::create(std::move(scene).value(), start.value(), config, 3).ok());
}

TEST(Simulator, SameSeedSameFramesAndTrajectory) {
  SimConfig c;
  c.depth_noise_sigma_m_at_1m = 0.01;
  c.depth_dropout_probability = 0.01;
  auto a = make(7, c), b = make(7, c);
  for (int i = 0; i < 6; ++i) {
    const SimFrame& fa = a->step();
    const SimFrame& fb = b->step();
    ASSERT_EQ(fa.odometry.T_world_body.position, fb.odometry.T_world_body.position);
    if (fa.has_camera) {
      ASSERT_EQ(fa.images.depth.depth_mm.data, fb.images.depth.depth_mm.data);
      ASSERT_EQ(fa.images.color.rgb.data, fb.images.color.rgb.data);
    }
  }
  EXPECT_EQ(a->explored_gt_m3(), b->explored_gt_m3());
  auto c2 = make(8, c);
  EXPECT_NE(c2->step().odometry.T_world_body.position,
            make(7, c)->step().odometry.T_world_body.position);
}

TEST(Simulator, FollowsACommandedTrajectoryAndCoverageGrows) {
  auto sim = make(1);
  const SimFrame& f0 = sim->step();
  const double before = sim->explored_gt_m3();
  const auto p0 = f0.odometry.T_world_body.position;
  const double yaw = common::yaw_from_quaternion(f0.odometry.T_world_body.orientation);
  // Hover in place but turn 180 degrees over 3 s (yaw rate 60 deg/s < 90 deg/s).
  PolyTrajectory t;
  t.t0 = f0.stamp;
  t.id = 1;
  PolySegment s;
  s.duration_s = 3.0;
  s.cx = {p0.x()};
  s.cy = {p0.y()};
  s.cz = {p0.z()};
  s.cyaw = {yaw, common::kPi / 3.0};
  t.segments.push_back(s);
  ASSERT_TRUE(sim->command(t).ok());
  for (int i = 0; i < 90; ++i) sim->step();
  EXPECT_EQ(sim->collisions(), 0);
  EXPECT_NEAR(
      std::abs(common::wrap_angle(
          common::yaw_from_quaternion(sim->step().odometry.T_world_body.orientation) - yaw)),
      common::kPi, 0.05);
  EXPECT_GT(sim->explored_gt_m3(), before * 1.3);
  EXPECT_EQ(sim->trajectory().size(), 92u);
}

}  // namespace
}  // namespace sage::sim

namespace sage::sim {
namespace {

// The scripted tour, chunked as the scripted planner sends it, flies every room of a
// built-in house without a collision, within the vehicle limits, and ends where planned.
TEST(ScriptedTour, FliesTheHouseWithoutCollision) {
  SimConfig config;
  config.camera_every_n_ticks = 30;  // coverage is not under test: render rarely
  auto sim = make(1, config);
  const SimFrame f0 = sim->step();
  auto tour = plan_tour(sim->scene(), f0.odometry.T_world_body.position, 1, TourConfig{});
  ASSERT_TRUE(tour.ok()) << tour.error().message;
  EXPECT_GE(tour->size(), sim->scene().rooms.size());
  const auto chunks = tour_trajectories(
      tour.value(), common::yaw_from_quaternion(f0.odometry.T_world_body.orientation), f0.stamp, 1,
      TourConfig{});
  ASSERT_GE(chunks.size(), 1u);
  size_t next = 0;
  double max_speed = 0;
  while (sim->now() < chunks.back().end_time() + common::Duration::from_seconds(0.5)) {
    while (next < chunks.size() && (next == 0 || sim->now() >= chunks[next - 1].t0)) {
      ASSERT_TRUE(sim->command(chunks[next++]).ok());
    }
    const SimFrame& f = sim->step();
    max_speed = std::max(max_speed, sim->vehicle().state().velocity.norm());
    ASSERT_EQ(sim->collisions(), 0) << "at t = " << f.stamp.seconds() << " position "
                                    << f.odometry.T_world_body.position.transpose();
  }
  EXPECT_LE(max_speed, 1.0 + 1e-6);
  EXPECT_LT((sim->vehicle().state().position - tour->back()).norm(), 1e-3);
  EXPECT_GT(sim->vehicle().path_length_m(), 10.0);
}

TEST(Simulator, MeshSceneRendersCollidesAndIsScored) {
  // A zero-thickness mesh room [0, 4]^2 x [0, 2.5] with a mesh chair, written as OBJ + sidecar
  // and loaded through the scene spec like a user's scan.
  Scene src;
  src.meshes.push_back(box_surface_mesh({OrientedBox::FromMinMax({0, 0, 0}, {4, 4, 2.5})}));
  src.meshes.push_back(box_surface_mesh({OrientedBox::FromMinMax({0.5, 2.5, 0}, {1.0, 3.0, 0.9})},
                                        3, SurfaceKind::kObject));
  SceneObject chair;
  chair.instance_id = 3;
  chair.category = "Chair";
  src.objects.push_back(chair);
  const std::string dir = ::testing::TempDir();
  ASSERT_TRUE(write_mesh_scene(src, dir + "/sim_room.obj", dir + "/sim_room.json").ok());
  auto scene = load_scene("mesh:" + dir + "/sim_room.obj,labels=" + dir + "/sim_room.json");
  ASSERT_TRUE(scene.ok()) << scene.error().message;
  ASSERT_EQ(scene->objects.size(), 1u);

  // Renderer input: mesh triangles with instance ids and the chair's category index.
  const render::TriangleScene tris = triangle_scene(*scene);
  EXPECT_EQ(tris.num_triangles(), 24u);
  EXPECT_EQ(tris.validation_error(), "");
  EXPECT_EQ(std::count(tris.triangle_instance.begin(), tris.triangle_instance.end(), 3), 12);
  // Depth of the wall x = 4 seen from x = 2: 2000 mm at the centre pixel.
  const render::Renderer r(tris, render::RendererConfig{});
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(2.0, 1.5, 1.2);
  const render::DepthImages d = r.render_depth(render::epee_camera(), T, 0);
  EXPECT_EQ(d.depth_mm.at<uint16_t>(320, 240), 2000);
  // Looking north (+y) at the chair (x 0.5..1, y 2.5..3) from (0.75, 1).
  T.linear() = Eigen::AngleAxisd(common::kPi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.75, 1.0, 0.5);
  const render::ColorImages c = r.render_color(render::epee_camera(), T);
  EXPECT_EQ(c.instance.at<int32_t>(c.instance.width / 2, c.instance.height / 2), 3);

  // Full simulator: ground truth, vehicle and renderer on the mesh scene.
  SimConfig config;
  auto start = seeded_start(*scene, 1, config.start_height_m);
  ASSERT_TRUE(start.ok()) << start.error().message;
  auto sim = Simulator::create(std::move(scene).value(), start.value(), config, 1);
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  const SimFrame& f = (*sim)->step();
  EXPECT_TRUE(f.has_camera);
  EXPECT_GT((*sim)->explored_gt_m3(), 1.0);
  // Reachable: the eroded interior minus the grown chair. The grid origin is the mesh corner,
  // so the centres 0.15 m from the walls are exactly at the radius and count as clear:
  // 3.8^2 x 2.3 m^3.
  EXPECT_NEAR((*sim)->reachable_m3(), 3.8 * 3.8 * 2.3 - 0.8 * 0.8 * 1.05, 0.5);
}

}  // namespace
}  // namespace sage::sim
