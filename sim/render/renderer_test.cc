#include "sim/render/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <stdexcept>

#include <gtest/gtest.h>

#include "sim/render/testing/reference_caster.h"
#include "sim/render/render_kernels.h"
#include "sim/render/synthetic_scenes.h"

namespace sage::sim::render {
namespace {

// A large wall whose near face is the plane x = x_face (world), spanning y, z in [-20, 20].
TriangleScene wall_at(double x_face, int32_t instance = 0) {
  TriangleScene s;
  s.add_box({x_face + 0.1, 0, 0}, Eigen::Matrix3d::Identity(), {0.1, 20, 20}, instance, 0);
  return s;
}

Eigen::Isometry3d pose(double x, double y, double z, double yaw = 0.0) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

TEST(Renderer, WallTwoMetresAhead) {
  const Renderer r(wall_at(2.0), RendererConfig{});
  const PinholeCamera cam = epee_camera();
  const DepthImages d = r.render_depth(cam, pose(0, 0, 0), 0);
  EXPECT_EQ(d.depth_mm.encoding, "16UC1");
  EXPECT_EQ(d.depth_m.encoding, "32FC1");
  ASSERT_EQ(d.depth_mm.width, 640);
  ASSERT_EQ(d.depth_mm.height, 480);
  EXPECT_EQ(d.depth_mm.at<uint16_t>(320, 240), 2000);
  EXPECT_NEAR(d.depth_m.at<float>(320, 240), 2.0F, 1e-5F);
  // Off-centre pixels: z-depth, not the ray length (the corner ray is 1.36x longer).
  for (const auto& [u, v] : {std::pair{0, 0}, std::pair{639, 479}, std::pair{100, 400}}) {
    EXPECT_EQ(d.depth_mm.at<uint16_t>(u, v), 2000) << u << "," << v;
    EXPECT_NEAR(d.depth_m.at<float>(u, v), 2.0F, 1e-5F) << u << "," << v;
  }
}

TEST(Renderer, NoReturnBeyondMaxAndBelowMinRange) {
  const PinholeCamera cam = epee_camera();  // 0.1 - 5 m
  for (const double x : {6.0, 5.01, 0.05}) {
    const Renderer r(wall_at(x), RendererConfig{});
    const DepthImages d = r.render_depth(cam, pose(0, 0, 0), 0);
    for (const auto& [u, v] : {std::pair{320, 240}, std::pair{0, 0}}) {
      EXPECT_EQ(d.depth_mm.at<uint16_t>(u, v), 0) << "wall at " << x;
      EXPECT_TRUE(std::isnan(d.depth_m.at<float>(u, v))) << "wall at " << x;
    }
  }
  const Renderer r(wall_at(4.99), RendererConfig{});
  const DepthImages d = r.render_depth(cam, pose(0, 0, 0), 0);
  EXPECT_EQ(d.depth_mm.at<uint16_t>(320, 240), 4990);
  // Empty scene: nothing anywhere.
  const Renderer empty(TriangleScene{}, RendererConfig{});
  const DepthImages e = empty.render_depth(cam, pose(0, 0, 0), 0);
  EXPECT_EQ(e.depth_mm.at<uint16_t>(10, 10), 0);
  EXPECT_EQ(empty.render_color(cam, pose(0, 0, 0)).instance.at<int32_t>(10, 10), kNoHitInstance);
}

TEST(Renderer, InstanceImage) {
  TriangleScene s = wall_at(3.0, 0);
  // A 0.4 m cube (instance 7, category 3) centred 2 m ahead.
  s.add_box({2.0, 0, 0}, Eigen::Matrix3d::Identity(), {0.2, 0.2, 0.2}, 7, 3);
  const Renderer r(s, RendererConfig{});
  const CameraRig rig = epee_rig();
  const ColorImages c = r.render_color(rig.color, pose(0, 0, 0));
  EXPECT_EQ(c.instance.encoding, "32SC1");
  EXPECT_EQ(c.rgb.encoding, "rgb8");
  EXPECT_EQ(c.instance.at<int32_t>(320, 240), 7);
  EXPECT_EQ(c.instance.at<int32_t>(0, 0), 0);  // the wall: structure
  // The cube's near face (x = 1.8, |y|,|z| <= 0.2) spans |u - cx| <= 320 * 0.2 / 1.8 = 35.6 px.
  EXPECT_EQ(c.instance.at<int32_t>(319 + 34, 240), 7);
  EXPECT_EQ(c.instance.at<int32_t>(319 + 38, 240), 0);
  // Object colour differs from the wall colour.
  EXPECT_NE(std::vector<uint8_t>(c.rgb.rgb_at(320, 240), c.rgb.rgb_at(320, 240) + 3),
            std::vector<uint8_t>(c.rgb.rgb_at(0, 240), c.rgb.rgb_at(0, 240) + 3));
  // Depth of the cube face.
  const DepthImages d = r.render_depth(rig.depth, pose(0, 0, 0), 0);
  EXPECT_EQ(d.depth_mm.at<uint16_t>(320, 240), 1800);
  EXPECT_EQ(d.depth_mm.at<uint16_t>(0, 0), 3000);
}

TEST(Renderer, ShadingHeadlightAndBackground) {
  RendererConfig config;
  config.ambient = 0.2;
  config.attenuation_per_m = 0.0;
  config.background_rgb = {1, 2, 3};
  config.category_rgb = {{200, 100, 50}};
  const Renderer r(wall_at(2.0), config);
  PinholeCamera cam = epee_camera();
  cam.cx = 320.0;
  cam.cy = 240.0;
  const ColorImages c = r.render_color(cam, pose(0, 0, 0));
  // Centre pixel faces the wall head-on: full brightness.
  EXPECT_EQ(c.rgb.rgb_at(320, 240)[0], 200);
  EXPECT_EQ(c.rgb.rgb_at(320, 240)[1], 100);
  EXPECT_EQ(c.rgb.rgb_at(320, 240)[2], 50);
  // At u = 0 the ray is 45 deg off the normal (v = cy): 0.2 + 0.8 cos(45 deg).
  EXPECT_NEAR(c.rgb.rgb_at(0, 240)[0], 200 * (0.2 + 0.8 * std::sqrt(0.5)), 1.0);
  // Looking away from the wall: background colour, id -1.
  const ColorImages away = r.render_color(cam, pose(0, 0, 0, 3.141592653589793));
  EXPECT_EQ(away.rgb.rgb_at(320, 240)[2], 3);
  EXPECT_EQ(away.instance.at<int32_t>(320, 240), kNoHitInstance);
}

TEST(Renderer, AttenuationDarkensWithDistance) {
  RendererConfig config;
  config.attenuation_per_m = 0.1;
  const PinholeCamera cam = epee_camera();
  const ColorImages near = Renderer(wall_at(1.0), config).render_color(cam, pose(0, 0, 0));
  const ColorImages far = Renderer(wall_at(4.0), config).render_color(cam, pose(0, 0, 0));
  EXPECT_GT(near.rgb.rgb_at(320, 240)[0], far.rgb.rgb_at(320, 240)[0]);
}

TEST(Renderer, StarlingRigExtrinsicsShiftDepth) {
  const CameraRig rig = starling2_rig();  // ToF 0.10 m ahead of the body origin
  const Renderer r(wall_at(2.0), RendererConfig{});
  const DepthImages d = r.render_depth(rig.depth, pose(0, 0, 0), 0);
  ASSERT_EQ(d.depth_mm.width, 240);
  ASSERT_EQ(d.depth_mm.height, 180);
  EXPECT_EQ(d.depth_mm.at<uint16_t>(120, 90), 1900);
  EXPECT_EQ(d.depth_mm.at<uint16_t>(0, 0), 1900);
  // Yawed by +90 deg the body looks along world +y: a wall at y = 2 is again 1.9 m away.
  TriangleScene side;
  side.add_box({0, 2.1, 0}, Eigen::Matrix3d::Identity(), {20, 0.1, 20}, 0, 0);
  const Renderer rs(side, RendererConfig{});
  const DepthImages dy = rs.render_depth(rig.depth, pose(0, 0, 0, 3.141592653589793 / 2), 0);
  EXPECT_EQ(dy.depth_mm.at<uint16_t>(120, 90), 1900);
  // The colour camera sits 3 cm right of / 1 cm above the ToF, at body (0.10, -0.03, 0.01).
  // A box occupying world y >= 0 with its near face at x = 1.7 (1.6 m ahead of the camera)
  // has its edge y = 0 at u = cx - 620 * 0.03 / 1.6 = cx - 11.6 px; its side face (seen
  // because the camera is 3 cm to the right) ends at u = cx - 620 * 0.03 / 1.8 = cx - 10.3.
  TriangleScene edge = wall_at(2.0, 0);
  edge.add_box({1.8, 1.0, 0}, Eigen::Matrix3d::Identity(), {0.1, 1.0, 1.0}, 5, 2);
  const ColorImages c = Renderer(edge, RendererConfig{}).render_color(rig.color, pose(0, 0, 0));
  const int row = 384;
  const int near_edge_u = static_cast<int>(rig.color.cx - 620.0 * 0.03 / 1.6);  // 499
  EXPECT_EQ(c.instance.at<int32_t>(near_edge_u - 1, row), 5);
  EXPECT_EQ(c.instance.at<int32_t>(near_edge_u + 1, row), 5);  // side face
  EXPECT_EQ(c.instance.at<int32_t>(near_edge_u + 3, row), 0);  // the wall behind
  // Without the offset (colour camera at the ToF position) the edge would be at cx.
  CameraRig centred = rig;
  centred.color.T_body_camera.translation() = rig.depth.T_body_camera.translation();
  const ColorImages c0 =
      Renderer(edge, RendererConfig{}).render_color(centred.color, pose(0, 0, 0));
  EXPECT_EQ(c0.instance.at<int32_t>(510, row), 5);
  EXPECT_EQ(c0.instance.at<int32_t>(513, row), 0);
}

TEST(Renderer, NoiseIsDeterministicPerSeedAndThreadCount) {
  RendererConfig config;
  config.noise_sigma_m_at_1m = 0.005;
  config.dropout_probability = 0.1;
  const PinholeCamera cam = epee_camera();
  const TriangleScene scene = wall_at(2.0);
  const Renderer r2(scene, config);
  config.threads = 1;
  const Renderer r1(scene, config);
  const DepthImages a = r2.render_depth(cam, pose(0, 0, 0), 42);
  const DepthImages b = r2.render_depth(cam, pose(0, 0, 0), 42);
  const DepthImages c = r1.render_depth(cam, pose(0, 0, 0), 42);
  const DepthImages other = r2.render_depth(cam, pose(0, 0, 0), 43);
  EXPECT_EQ(a.depth_mm.data, b.depth_mm.data);
  EXPECT_EQ(a.depth_mm.data, c.depth_mm.data);
  EXPECT_EQ(a.depth_m.data, c.depth_m.data);
  EXPECT_NE(a.depth_mm.data, other.depth_mm.data);
  // Statistics: sigma at 2 m = 0.005 * 4 = 20 mm; 10 % dropout.
  double sum = 0, sum_sq = 0;
  int valid = 0, dropped = 0;
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const double m = static_cast<double>(a.depth_m.at<float>(u, v));
      if (std::isnan(m)) {
        ++dropped;
        EXPECT_EQ(a.depth_mm.at<uint16_t>(u, v), 0);
        continue;
      }
      ++valid;
      EXPECT_NEAR(a.depth_mm.at<uint16_t>(u, v), 1000.0 * m, 0.5 + 1e-3);
      sum += m - 2.0;
      sum_sq += (m - 2.0) * (m - 2.0);
    }
  }
  const double n = cam.width * cam.height;
  EXPECT_NEAR(dropped / n, 0.1, 0.005);
  const double mean = sum / valid;
  EXPECT_NEAR(mean, 0.0, 0.001);
  EXPECT_NEAR(std::sqrt(sum_sq / valid - mean * mean), 0.020, 0.001);
}

TEST(RenderKernels, StandardNormalMoments) {
  double sum = 0, sum_sq = 0;
  int beyond_196 = 0;
  const int n = 400000;
  for (int i = 0; i < n; ++i) {
    const double g = internal::standard_normal(internal::mix64(static_cast<uint64_t>(i)));
    sum += g;
    sum_sq += g * g;
    beyond_196 += std::abs(g) > 1.96 ? 1 : 0;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum_sq / n, 1.0, 0.01);
  EXPECT_NEAR(static_cast<double>(beyond_196) / n, 0.05, 0.002);
}

TEST(Renderer, RejectsInvalidConfigAndCamera) {
  RendererConfig config;
  config.threads = 0;
  EXPECT_THROW(Renderer(TriangleScene{}, config), std::invalid_argument);
  config = RendererConfig{};
  config.tile_size_px = 10;
  EXPECT_THROW(Renderer(TriangleScene{}, config), std::invalid_argument);
  config = RendererConfig{};
  config.dropout_probability = 1.5;
  EXPECT_THROW(Renderer(TriangleScene{}, config), std::invalid_argument);
  TriangleScene bad = wall_at(2.0);
  bad.triangle_instance.pop_back();
  EXPECT_THROW(Renderer(bad, RendererConfig{}), std::invalid_argument);
  const Renderer r(wall_at(2.0), RendererConfig{});
  PinholeCamera cam = epee_camera();
  cam.fy = -1;
  EXPECT_THROW(r.render_depth(cam, pose(0, 0, 0), 0), std::invalid_argument);
}

// Counts pixels where two depth images disagree by more than 1 mm (or in validity).
struct Diff {
  int depth_mismatch = 0;
  int instance_mismatch = 0;
  int valid = 0;
  double max_m_error_agreeing = 0;  // over pixels that agree in mm
};

Diff compare(const DepthImages& a, const DepthImages& b, const ColorImages& ca,
             const ColorImages& cb) {
  Diff d;
  for (int v = 0; v < a.depth_mm.height; ++v) {
    for (int u = 0; u < a.depth_mm.width; ++u) {
      const int ma = a.depth_mm.at<uint16_t>(u, v);
      const int mb = b.depth_mm.at<uint16_t>(u, v);
      if (ma != 0) ++d.valid;
      if (std::abs(ma - mb) > 1 || ((ma == 0) != (mb == 0))) {
        ++d.depth_mismatch;
      } else if (ma != 0) {
        d.max_m_error_agreeing = std::max(d.max_m_error_agreeing,
                                          std::abs(static_cast<double>(a.depth_m.at<float>(u, v)) -
                                                   static_cast<double>(b.depth_m.at<float>(u, v))));
      }
      if (ca.instance.at<int32_t>(u, v) != cb.instance.at<int32_t>(u, v)) ++d.instance_mismatch;
    }
  }
  return d;
}

TEST(Renderer, MatchesBruteForceOnRandomBoxScenes) {
  PinholeCamera cam = epee_camera();
  cam.width = 128;
  cam.height = 96;
  cam.fx = cam.fy = 64.0;
  cam.cx = 63.5;
  cam.cy = 47.5;
  cam.max_range_m = 12.0;
  int worst_depth = 0, worst_instance = 0;
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    const TriangleScene scene = make_random_box_scene(seed, 40);
    const ReferenceCaster ref(scene, RendererConfig{});
    RendererConfig config;
    const Renderer packets(scene, config);
    config.use_ray_packets = false;
    const Renderer single(scene, config);
    for (const auto& T : random_poses(100 + seed, 3)) {
      DepthImages dr;
      ColorImages cr;
      ref.render(cam, T, 0, &dr, &cr);
      for (const Renderer* fast : {&packets, &single}) {
        const DepthImages df = fast->render_depth(cam, T, 0);
        const ColorImages cf = fast->render_color(cam, T);
        const Diff d = compare(df, dr, cf, cr);
        const int n = cam.width * cam.height;
        const bool p = fast->config().use_ray_packets;
        EXPECT_GT(d.valid, n / 2);
        // Only silhouette pixels (rays grazing a box edge) may differ: < 0.2 %.
        EXPECT_LE(d.depth_mismatch, n / 500) << "seed " << seed << " packets " << p;
        EXPECT_LE(d.instance_mismatch, n / 500) << "seed " << seed << " packets " << p;
        EXPECT_LT(d.max_m_error_agreeing, 1e-3);
        worst_depth = std::max(worst_depth, d.depth_mismatch);
        worst_instance = std::max(worst_instance, d.instance_mismatch);
      }
    }
  }
  std::cout << "worst frame: " << worst_depth << " depth / " << worst_instance
            << " instance mismatches of " << cam.width * cam.height << " px\n";
}

TEST(Renderer, PacketsAndSingleRaysAgree) {
  const TriangleScene scene = make_random_box_scene(9, 60);
  RendererConfig config;
  const Renderer packets(scene, config);
  config.use_ray_packets = false;
  config.threads = 1;
  config.tile_size_px = 8;
  const Renderer single(scene, config);
  PinholeCamera cam = epee_camera();
  cam.max_range_m = 20.0;
  for (const auto& T : random_poses(5, 3)) {
    const DepthImages a = packets.render_depth(cam, T, 0);
    const DepthImages b = single.render_depth(cam, T, 0);
    const Diff d = compare(a, b, packets.render_color(cam, T), single.render_color(cam, T));
    EXPECT_LE(d.depth_mismatch, 20);
    EXPECT_LE(d.instance_mismatch, 20);
  }
}

TEST(Renderer, ImageSizesNotMultipleOfTile) {
  const TriangleScene scene = make_random_box_scene(4, 20);
  PinholeCamera cam = epee_camera();
  cam.width = 37;
  cam.height = 23;
  cam.cx = 18;
  cam.cy = 11;
  cam.fx = cam.fy = 20;
  cam.max_range_m = 20;
  const Renderer fast(scene, RendererConfig{});
  const ReferenceCaster ref(scene, RendererConfig{});
  const auto T = random_poses(8, 1).front();
  const Diff d = compare(fast.render_depth(cam, T, 0), ref.render_depth(cam, T, 0),
                         fast.render_color(cam, T), ref.render_color(cam, T));
  EXPECT_LE(d.depth_mismatch, 3);
  EXPECT_GT(d.valid, 37 * 23 / 2);
}

TEST(Renderer, BoxHouseIsClosed) {
  const BoxHouse house = make_box_house(BoxHouseOptions{});
  EXPECT_EQ(house.waypoints.size(), 12U);
  const Renderer r(house.scene, RendererConfig{});
  const CameraRig rig = epee_rig();
  ColorImages c;
  DepthImages d;
  for (const auto& T : house_trajectory(house, 12)) {
    r.render_color(rig.color, T, &c);
    r.render_depth(rig.depth, T, 0, &d);
    int misses = 0, objects = 0, valid = 0;
    for (int v = 0; v < c.instance.height; ++v) {
      for (int u = 0; u < c.instance.width; ++u) {
        const int32_t id = c.instance.at<int32_t>(u, v);
        misses += id == kNoHitInstance ? 1 : 0;
        objects += id > 0 ? 1 : 0;
        valid += d.depth_mm.at<uint16_t>(u, v) != 0 ? 1 : 0;
      }
    }
    EXPECT_EQ(misses, 0) << T.translation().transpose();  // closed house: every colour ray hits
                                                          // something within 30 m
    EXPECT_GT(objects, 0);
    EXPECT_GT(valid, 640 * 480 / 2);
  }
}

}  // namespace
}  // namespace sage::sim::render
