// The FTU object map on synthetic RGB-D frames of a wall: association by mask IoU, d_min,
// "finished" at 90 % observed within d*, the background blocks, the pose-history mask.
#include "components/ftu/object_map.h"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "components/common/config.h"

namespace sage::ftu {
namespace {

// A camera at (x, 0, 0) looking along +x (optical z = world x, x = -y, y = -z) at a wall at
// x = 3.05 (a voxel centre plane); 64 x 48 px, hfov 90 deg.
semantics::DepthFrame wall_frame(double camera_x, float depth_value_m = -1.0f) {
  semantics::DepthFrame f;
  f.depth_K = common::PinholeIntrinsics::from_horizontal_fov(64, 48, std::numbers::pi / 2).value();
  f.color_K = f.depth_K;
  f.depth = common::Image::create(64, 48, common::Encoding::kDepth32FC1);
  const float z = depth_value_m >= 0 ? depth_value_m : static_cast<float>(3.05 - camera_x);
  for (uint32_t v = 0; v < 48; ++v)
    for (uint32_t u = 0; u < 64; ++u) f.depth.set<float>(u, v, z);
  Eigen::Matrix3d R;
  R.col(0) = Eigen::Vector3d(0, -1, 0);
  R.col(1) = Eigen::Vector3d(0, 0, -1);
  R.col(2) = Eigen::Vector3d(1, 0, 0);
  f.T_world_depth.linear() = R;
  f.T_world_depth.translation() = Eigen::Vector3d(camera_x, 0, 0);
  return f;
}

detection::DetectionFrame detections(std::vector<detection::Box2d> boxes) {
  detection::DetectionFrame d;
  d.image_width = 64;
  d.image_height = 48;
  for (const auto& b : boxes) {
    detection::Detection x;
    x.label = "chair";
    x.confidence = 0.9f;
    x.box = b;
    x.mask_rle = {0, static_cast<uint32_t>(b.area())};  // the whole box
    d.detections.push_back(x);
  }
  return d;
}

mapping::VoxelMap room() {
  mapping::VoxelMapConfig c;
  c.box_min_m = {-1, -4, -3};
  c.box_max_m = {6, 4, 3};
  return std::move(mapping::VoxelMap::create(c)).value();
}

ObjectMapConfig one_px() {
  ObjectMapConfig c;
  c.pixel_stride = 1;
  return c;
}

TEST(FtuObjectMap, ADetectionFoundsAnObjectAndTheSameDetectionJoinsIt) {
  auto map = room();
  auto om = ObjectMap::create(one_px()).value();
  const auto frame = wall_frame(0.0);
  auto r = om.integrate(frame, detections({{28, 20, 8, 8}}), map);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->founded, 1u);
  EXPECT_EQ(r->samples, 64u * 48u);
  ASSERT_EQ(om.objects().size(), 1u);
  const auto& o = om.objects()[0];
  EXPECT_EQ(o.label, "chair");
  EXPECT_FALSE(o.finished);
  EXPECT_NEAR(o.centroid_m.x(), 3.05, 1e-9);  // the wall plane
  EXPECT_NEAR(o.centroid_m.y(), 0.0, 0.1);
  for (const auto& [index, d] : o.d_min) {
    EXPECT_GE(d, 3.05f - 1e-4f);
    EXPECT_LE(d, 3.2f);
  }
  r = om.integrate(frame, detections({{28, 20, 8, 8}}), map);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->joined, 1u);
  EXPECT_EQ(om.objects().size(), 1u);
  EXPECT_EQ(om.objects()[0].detections, 2u);
  // A detection elsewhere on the wall: a second object (IoU 0 with the first).
  r = om.integrate(frame, detections({{2, 2, 8, 8}}), map);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->founded, 1u);
  EXPECT_EQ(om.objects().size(), 2u);
  EXPECT_GT(om.background_blocks(), 0u);
}

TEST(FtuObjectMap, LowOverlapFoundsANewObject) {
  auto map = room();
  auto om = ObjectMap::create(one_px()).value();
  const auto frame = wall_frame(0.0);
  ASSERT_TRUE(om.integrate(frame, detections({{20, 20, 10, 10}}), map).ok());
  // Overlap 5 x 10 = 50 of the union 150 px -> IoU 1/3 > 0.25: joins.
  auto r = om.integrate(frame, detections({{25, 20, 10, 10}}), map);
  EXPECT_EQ(r->joined, 1u);
  // A detection overlapping little of the (now wider) object: IoU < 0.25, a new object.
  r = om.integrate(frame, detections({{36, 20, 10, 10}}), map);
  EXPECT_EQ(r->founded, 1u);
}

TEST(FtuObjectMap, AnObjectIsFinishedWhenSeenFromCloseEnough) {
  auto map = room();
  auto om = ObjectMap::create(one_px()).value();
  ASSERT_TRUE(om.integrate(wall_frame(0.0), detections({{28, 20, 8, 8}}), map).ok());
  EXPECT_EQ(om.unfinished().size(), 1u);
  EXPECT_NEAR(om.objects()[0].observed_fraction, 0.0, 1e-12);
  // 0.6 m from the wall, no detection: the object's voxels in view get their d_min
  // (<= sqrt(0.6^2 + 0.38^2 + 0.26^2) < 1 m).
  ASSERT_TRUE(om.integrate(wall_frame(2.45), detections({}), map).ok());
  EXPECT_GT(om.objects()[0].observed_fraction, 0.9);
  EXPECT_TRUE(om.objects()[0].finished);
  EXPECT_TRUE(om.unfinished().empty());
}

TEST(FtuObjectMap, ObservationDistancesForTheGains) {
  auto map = room();
  auto om = ObjectMap::create(one_px()).value();
  ASSERT_TRUE(om.integrate(wall_frame(0.0), detections({{28, 20, 8, 8}}), map).ok());
  const Eigen::Vector3i on_object = map.voxel_of({3.05, 0.02, 0.02});
  const auto d = om.object_min_distance(on_object);
  ASSERT_TRUE(d.has_value());
  EXPECT_NEAR(*d, 3.05, 0.02);
  // The map's surface voxel in front of it (x - 1) is found through the neighbour rule.
  EXPECT_TRUE(om.object_min_distance(on_object - Eigen::Vector3i(1, 0, 0)).has_value());
  const Eigen::Vector3i wall = map.voxel_of({3.05, 2.5, 1.5});
  EXPECT_FALSE(om.object_min_distance(wall).has_value());
  const auto b = om.background_min_distance(wall);
  ASSERT_TRUE(b.has_value());
  EXPECT_GT(*b, 3.0);
  EXPECT_FALSE(om.background_min_distance(map.voxel_of({0.5, -3.5, -2.5})).has_value());
}

TEST(FtuObjectMap, BadFramesAreErrorsAndChangeNothing) {
  auto map = room();
  auto om = ObjectMap::create(one_px()).value();
  auto d = detections({{28, 20, 8, 8}});
  d.image_width = 32;
  EXPECT_FALSE(om.integrate(wall_frame(0.0), d, map).ok());
  auto bad = wall_frame(0.0);
  bad.T_world_depth.translation().x() = std::nan("");
  EXPECT_FALSE(om.integrate(bad, detections({{28, 20, 8, 8}}), map).ok());
  EXPECT_TRUE(om.objects().empty());
  ObjectMapConfig c;
  c.iou_threshold = 2.0;
  EXPECT_FALSE(ObjectMap::create(c).ok());
}

TEST(FtuPoseHistory, NoReturnRaysAreMaskedInTheirCell) {
  GainConfig g;                                    // 36 x 10
  const double vfov = 2 * std::atan(24.0 / 32.0);  // the camera's (hfov 90 deg, 4:3)
  PoseHistory h(0.5, g, vfov, 1);
  h.observe(wall_frame(0.0, 0.0f));  // every pixel without a return, looking along +x
  const auto mask = h.mask_at({0.1, 0.1, 0.1});
  ASSERT_EQ(mask.size(), 360u);
  EXPECT_TRUE(mask[5 * 36 + 0]);    // straight ahead (azimuth 0)
  EXPECT_FALSE(mask[5 * 36 + 18]);  // behind
  const double share = h.masked_share({0.1, 0.1, 0.1});
  EXPECT_GT(share, 0.05);
  EXPECT_LT(share, 0.5);
  EXPECT_EQ(h.masked_share({3, 3, 1}), 0.0);  // another cell
  EXPECT_TRUE(h.mask_at({3, 3, 1}).empty());
  // Returns everywhere: nothing masked.
  PoseHistory seen(0.5, g, vfov, 1);
  seen.observe(wall_frame(0.0));
  EXPECT_EQ(seen.masked_share({0.1, 0.1, 0.1}), 0.0);
}

}  // namespace
}  // namespace sage::ftu

namespace sage::ftu {
namespace {

TEST(FtuObjectMap, AnObjectVisitedWithoutProgressIsGivenUpOn) {
  auto map = room();
  auto om = ObjectMap::create(one_px()).value();
  ASSERT_TRUE(om.integrate(wall_frame(0.0), detections({{28, 20, 8, 8}}), map).ok());
  const uint64_t id = om.objects()[0].id;
  om.record_visit(id);  // 0 -> 0: stalled 1
  om.record_visit(id);  // stalled 2
  EXPECT_EQ(om.unfinished().size(), 1u);
  om.record_visit(id);  // stalled 3 = max: given up
  EXPECT_TRUE(om.objects()[0].abandoned);
  EXPECT_TRUE(om.unfinished().empty());
  // Progress resets the count.
  auto fresh = ObjectMap::create(one_px()).value();
  ASSERT_TRUE(fresh.integrate(wall_frame(0.0), detections({{28, 20, 8, 8}}), map).ok());
  const uint64_t f = fresh.objects()[0].id;
  fresh.record_visit(f);
  fresh.record_visit(f);
  ASSERT_TRUE(fresh.integrate(wall_frame(2.45), detections({}), map).ok());  // seen close
  fresh.record_visit(f);
  EXPECT_FALSE(fresh.objects()[0].abandoned);
  EXPECT_EQ(fresh.objects()[0].stalled_visits, 0);
  fresh.record_visit(999);  // unknown id: nothing
}

}  // namespace
}  // namespace sage::ftu
