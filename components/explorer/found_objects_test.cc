#include "components/explorer/found_objects.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "components/common/frames.h"
#include "components/semantics/testing/reference_semantic_memory.h"

namespace sage::explorer {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3i;
using semantics::PatchVoxel;
using semantics::testing::make_patches;
using semantics::testing::mix;
using semantics::testing::unit;

constexpr uint32_t kDim = 8;

struct Scene {
  mapping::VoxelMap map = [] {
    mapping::VoxelMapConfig cfg;
    cfg.resolution_m = 0.1;
    cfg.box_min_m = Vector3d(0, 0, 0);
    cfg.box_max_m = Vector3d(4, 2, 2);
    return std::move(mapping::VoxelMap::create(cfg)).value();
  }();
  std::vector<PatchVoxel> pairs(uint32_t patch, const Vector3i& lo, const Vector3i& hi) {
    mapping::VoxelBox b;
    b.min = lo;
    b.max = hi;
    map.set_state(b, mapping::VoxelState::kOccupied);
    std::vector<PatchVoxel> out;
    for (int z = lo.z(); z <= hi.z(); ++z)
      for (int y = lo.y(); y <= hi.y(); ++y)
        for (int x = lo.x(); x <= hi.x(); ++x)
          out.push_back({patch, static_cast<uint32_t>(map.linear_index(Vector3i(x, y, z)))});
    return out;
  }
};

// Two queries, a chair and a door: each is sighted once, by its own similarity and the
// absolute floor; reaching its box gives 1.5 m then 1 m, once, and only for the query it was
// sighted for.
TEST(FoundObjects, SightingsAndReachesAreReportedOncePerQuery) {
  Scene s;
  auto mem = std::move(semantics::SemanticMemory::create(
                           semantics::paper_faithful(semantics::SemanticMemoryConfig{})))
                 .value();
  ASSERT_TRUE(mem.add_query("chair", unit(kDim, 0), "test-model").ok());
  ASSERT_TRUE(mem.add_query("door", unit(kDim, 1), "test-model").ok());
  // Patch 0: the chair (box at x 0.2-0.4); patch 1: door-like 0.6 (x 2.2-2.4); patch 2: a
  // weak 0.2 door-like patch below the floor of 0.25 (x 3.2-3.4).
  const auto patches = make_patches(
      1, 3, kDim, 30, 10,
      {unit(kDim, 0), mix(kDim, 1, 2, std::acos(0.6)), mix(kDim, 1, 2, std::acos(0.2))});
  std::vector<PatchVoxel> pairs = s.pairs(0, {2, 2, 2}, {4, 4, 4});
  for (const auto& p : s.pairs(1, {22, 2, 2}, {24, 4, 4})) pairs.push_back(p);
  for (const auto& p : s.pairs(2, {32, 2, 2}, {34, 4, 4})) pairs.push_back(p);
  ASSERT_TRUE(
      mem.integrate_patch_voxels(patches, pairs, s.map, common::Time::from_seconds(3)).ok());
  ASSERT_EQ(mem.instances().size(), 2u);  // the weak one is below the door's gate (0.3)
  FoundObjectTracker t;
  const Vector3d far(2.0, 1.8, 1.9);
  auto ev = t.update(mem, far, 4.0, 0.75, 0.25);
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].kind, FoundKind::kSighted);
  EXPECT_EQ(ev[0].query, "chair");
  EXPECT_EQ(ev[0].instance_id, mem.instances()[0].id);
  EXPECT_NEAR(ev[0].similarity, 1.0, 1e-6);
  EXPECT_EQ(ev[0].seen, common::Time::from_seconds(3));
  EXPECT_DOUBLE_EQ(ev[0].elapsed_s, 4.0);
  EXPECT_EQ(ev[1].query, "door");
  EXPECT_NEAR(ev[1].similarity, 0.6, 1e-6);
  EXPECT_NEAR(ev[1].normalized_similarity, 1.0, 1e-6);
  EXPECT_TRUE(ev[1].box_m.contains(ev[1].centroid_m));
  EXPECT_TRUE(t.update(mem, far, 5.0, 0.75, 0.25).empty()) << "once";
  // A stricter floor would not have sighted the door (0.6 < 0.7): a fresh tracker shows it.
  FoundObjectTracker strict;
  EXPECT_EQ(strict.update(mem, far, 4.0, 0.75, 0.7).size(), 1u);
  // The vehicle 1.2 m from the chair's box, then 0.5 m: 1.5 m, then 1 m, once each.
  const double ymax = mem.instances()[0].box_m.max.y();  // beside the chair, away from the door
  ev = t.update(mem, Vector3d(0.35, ymax + 1.2, 0.35), 6.0, 0.75, 0.25);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, FoundKind::kReached1_5m);
  EXPECT_EQ(ev[0].query, "chair");
  ev = t.update(mem, Vector3d(0.35, ymax + 0.5, 0.35), 7.0, 0.75, 0.25);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0].kind, FoundKind::kReached1m);
  EXPECT_TRUE(t.update(mem, Vector3d(0.35, ymax + 0.5, 0.35), 8.0, 0.75, 0.25).empty());
  // Both thresholds at once: 1.5 m first.
  ev = t.update(mem, mem.instances()[1].centroid_m, 9.0, 0.75, 0.25);
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].kind, FoundKind::kReached1_5m);
  EXPECT_EQ(ev[1].kind, FoundKind::kReached1m);
  EXPECT_EQ(ev[1].query, "door");
  EXPECT_EQ(to_string(FoundKind::kReached1m), "reached 1 m");
}

common::PinholeIntrinsics camera() {
  common::PinholeIntrinsics K;
  K.width = 640;
  K.height = 480;
  K.fx = K.fy = 320.0;
  K.cx = 319.5;
  K.cy = 239.5;
  return K;
}

// A camera at the origin looking along world +x (optical z = world x).
Eigen::Isometry3d looking_along_x() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = common::R_body_from_optical();
  return T;
}

TEST(FoundObjects, ABoxProjectsToItsPixelRectangle) {
  const auto K = camera();
  common::AxisAlignedBox b;
  b.min = Vector3d(3.0, -0.5, -0.25);  // 1 m wide, 0.5 m tall, 3-3.4 m ahead
  b.max = Vector3d(3.4, 0.5, 0.25);
  const auto r = box_in_image(b, looking_along_x(), K, 0.0, 8);
  ASSERT_TRUE(r.has_value());
  // The nearest face spans u = 319.5 -+ 320 * 0.5 / 3 = [266.2, 372.8], v = 239.5 -+ 26.7.
  EXPECT_EQ(r->x, 266u);
  EXPECT_EQ(r->x + r->width, 373u);
  EXPECT_EQ(r->y, 212u);
  EXPECT_EQ(r->y + r->height, 267u);
  const auto padded = box_in_image(b, looking_along_x(), K, 0.5, 8);
  ASSERT_TRUE(padded.has_value());
  EXPECT_LT(padded->x, r->x);
  EXPECT_GT(padded->width, r->width);
  // Partly outside the image: clipped; behind the camera, too small or empty: none.
  common::AxisAlignedBox wide = b;
  wide.min.y() = -20.0;
  const auto clipped = box_in_image(wide, looking_along_x(), K, 0.0, 8);
  ASSERT_TRUE(clipped.has_value());
  EXPECT_EQ(clipped->x, 266u);
  EXPECT_EQ(clipped->x + clipped->width, 640u);
  common::AxisAlignedBox behind = b;
  behind.min.x() = -3.4;
  behind.max.x() = -3.0;
  EXPECT_FALSE(box_in_image(behind, looking_along_x(), K, 0.0, 8).has_value());
  EXPECT_FALSE(box_in_image(b, looking_along_x(), K, 0.0, 200).has_value());
  EXPECT_FALSE(box_in_image(common::AxisAlignedBox{}, looking_along_x(), K, 0.0, 8).has_value());
}

TEST(FoundObjects, CropCopiesTheRectangleAndRefusesBadInput) {
  common::Image img = common::Image::create(4, 3, common::Encoding::kRgb8);
  for (size_t i = 0; i < img.data.size(); ++i) img.data[i] = static_cast<uint8_t>(i);
  auto c = crop(img, {1, 1, 2, 2});
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->width, 2u);
  EXPECT_EQ(c->height, 2u);
  // Row 1, columns 1-2: bytes 12 + 3 .. 12 + 8; row 2: 24 + 3 ..
  EXPECT_EQ(std::vector<uint8_t>(c->data.begin(), c->data.begin() + 6),
            (std::vector<uint8_t>{15, 16, 17, 18, 19, 20}));
  EXPECT_EQ(c->data[6], 27);
  EXPECT_FALSE(crop(img, {3, 0, 2, 1}).ok());
  EXPECT_FALSE(crop(img, {0, 0, 0, 1}).ok());
  EXPECT_FALSE(crop(common::Image::create(4, 3, common::Encoding::kDepth16UC1), {0, 0, 1, 1}).ok());
}

}  // namespace
}  // namespace sage::explorer
