#include "components/semantics/object_frontiers.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "components/planning/testing/hand_built_maps.h"
#include "components/semantics/testing/reference_semantic_memory.h"

namespace sage::semantics {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3i;
using mapping::VoxelBox;
using mapping::VoxelMap;
using mapping::VoxelState;
using planning::SpaceDecomposition;
using planning::ZoneId;
using planning::testing::fill_free;
using planning::testing::make_map;

VoxelBox vbox(const Vector3i& lo, const Vector3i& hi) {
  VoxelBox b;
  b.min = lo;
  b.max = hi;
  return b;
}

// 10 x 5 x 3 m, two 5 m cells (zone 0: x < 5, zone 10: x >= 5), everything FREE.
struct World {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(10, 5, 3));
  std::optional<SpaceDecomposition> dec;

  explicit World(const std::vector<VoxelBox>& occupied = {},
                 const std::vector<VoxelBox>& unknown = {}) {
    fill_free(map);
    for (const VoxelBox& b : occupied) map.set_state(b, VoxelState::kOccupied);
    for (const VoxelBox& b : unknown) map.set_state(b, VoxelState::kUnknown);
    map.update_esdf();
    planning::SpaceDecompositionConfig cfg;
    cfg.free_clearance_m = 0.3;
    auto d = SpaceDecomposition::create(cfg, map);
    EXPECT_TRUE(d.ok());
    dec.emplace(std::move(d).value());
    auto r = dec->rebuild(map);
    EXPECT_TRUE(r.ok()) << r.error().message;
  }
};

ObjectInstance instance(uint64_t id, const Vector3d& centroid, double zmin, double zmax,
                        float similarity) {
  ObjectInstance i;
  i.id = id;
  i.centroid_m = centroid;
  i.box_m.min = Vector3d(centroid.x() - 0.2, centroid.y() - 0.2, zmin);
  i.box_m.max = Vector3d(centroid.x() + 0.2, centroid.y() + 0.2, zmax);
  i.similarity = similarity;
  i.similarities = {similarity};  // one query
  return i;
}

// The geometry tests walk FREE voxels only (clearance 0); clearance has its own tests.
// The paper's rules (sage's filters and ring viewpoints have tests of their own below).
ObjectFrontierConfig geometric() {
  ObjectFrontierConfig c = paper_faithful(ObjectFrontierConfig{});
  c.min_clearance_m = 0.0;
  return c;
}

ObjectFrontiers make(ObjectFrontierConfig cfg = geometric()) {
  auto r = ObjectFrontiers::create(cfg);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return std::move(r).value();
}

TEST(ObjectFrontierConfig, Validation) {
  EXPECT_TRUE(ObjectFrontiers::create({}).ok());
  ObjectFrontierConfig c = geometric();
  c.max_objects_per_zone = 0;
  EXPECT_FALSE(ObjectFrontiers::create(c).ok());
  c = {};
  c.r_obj_m = 0.0;
  EXPECT_FALSE(ObjectFrontiers::create(c).ok());
  c = {};
  c.rays_per_object = 0;
  EXPECT_FALSE(ObjectFrontiers::create(c).ok());
  c = {};
  c.min_separation_m = -1.0;
  EXPECT_FALSE(ObjectFrontiers::create(c).ok());
}

TEST(ObjectFrontiers, WorldHasTheExpectedZones) {
  World w;
  ASSERT_NE(w.dec->zone(0), nullptr);
  ASSERT_NE(w.dec->zone(10), nullptr);
  EXPECT_NEAR(w.dec->zone(0)->centre_m.x(), 2.45, 1e-9);
  EXPECT_NEAR(w.dec->zone(0)->centre_m.y(), 2.45, 1e-9);
  EXPECT_NEAR(w.dec->zone(10)->centre_m.x(), 7.45, 1e-9);
}

TEST(ObjectFrontiers, CurrentAndNextZones) {
  // Cell 1 partly UNKNOWN (x 7.5-10): a free zone 10 and an unknown zone 11.
  World w({}, {vbox({75, 0, 0}, {99, 49, 29})});
  ASSERT_NE(w.dec->zone(11), nullptr);
  ASSERT_EQ(w.dec->zone(11)->kind, planning::ZoneKind::kUnknown);
  const ObjectFrontiers of = make();
  const Vector3d in0(1, 1, 1);
  using Z = std::vector<ZoneId>;
  EXPECT_EQ(of.zones(*w.dec, Z{10}, in0), (Z{0, 10}));
  EXPECT_EQ(of.zones(*w.dec, Z{}, in0), (Z{0}));
  EXPECT_EQ(of.zones(*w.dec, Z{11, 10}, in0), (Z{0, 10}));  // unknown zones skipped
  EXPECT_EQ(of.zones(*w.dec, Z{10, 0}, in0), (Z{0}));       // nothing free after the current
  EXPECT_EQ(of.zones(*w.dec, Z{0, 11, 10}, in0), (Z{0, 10}));
  EXPECT_EQ(of.zones(*w.dec, Z{55, 10}, in0), (Z{0, 10}));  // unknown id skipped
  // The robot in no free zone (outside the box / in the unknown part): the path's first free.
  EXPECT_EQ(of.zones(*w.dec, Z{11, 10, 0}, Vector3d(-5, 1, 1)), (Z{10, 0}));
  EXPECT_EQ(of.zones(*w.dec, Z{11, 10}, Vector3d(9, 2, 1)), (Z{10}));
  EXPECT_TRUE(of.zones(*w.dec, Z{11}, Vector3d(9, 2, 1)).empty());
}

TEST(ObjectFrontiers, SelectionGatesRangesAndSeparates) {
  const ObjectFrontiers of = make();  // r 5 m, fraction 0.5, 3 per zone, 1 m apart
  const Vector3d centre(2.45, 2.45, 1.05);
  std::vector<ObjectInstance> inst = {
      instance(1, {2.0, 2.0, 1.0}, 0.5, 1.5, 0.30f),
      instance(2, {2.5, 2.0, 1.0}, 0.5, 1.5, 0.29f),  // 0.5 m from 1: skipped
      instance(3, {3.5, 2.0, 1.0}, 0.5, 1.5, 0.28f),
      instance(4, {1.0, 4.0, 1.0}, 0.5, 1.5, 0.14f),  // below 0.5 x 0.3
      instance(5, {1.0, 1.0, 1.0}, 0.5, 1.5, 0.20f),
      instance(6, {9.9, 4.9, 1.0}, 0.5, 1.5, 0.29f),  // 7.8 m away
      instance(7, {4.0, 4.0, 1.0}, 0.5, 1.5, 0.16f),  // qualifies, but 3 are taken
  };
  const std::vector<size_t> got = of.select(inst, 0.3f, centre);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(inst[got[0]].id, 1u);
  EXPECT_EQ(inst[got[1]].id, 3u);
  EXPECT_EQ(inst[got[2]].id, 5u);
  // Order does not matter; ties go to the lower id.
  std::vector<ObjectInstance> tie = {instance(9, {1, 1, 1}, 0, 1, 0.2f),
                                     instance(4, {3, 3, 1}, 0, 1, 0.2f)};
  const auto t = of.select(tie, 0.3f, centre);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(tie[t[0]].id, 4u);
  // No positive running max: nothing.
  EXPECT_TRUE(of.select(inst, 0.0f, centre).empty());
  EXPECT_TRUE(of.select(inst, -0.2f, centre).empty());
  // Separation 0: the two close ones are both taken.
  ObjectFrontierConfig c = geometric();
  c.min_separation_m = 0.0;
  const auto all = make(c).select(inst, 0.3f, centre);
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(inst[all[1]].id, 2u);
}

TEST(ObjectFrontiers, OpenRayStopsShortOfTheObjectAndFacesIt) {
  World w;
  const ObjectFrontiers of = make();
  const ObjectInstance obj = instance(1, {4.02, 2.45, 1.0}, 0.6, 1.5, 0.3f);
  const auto heights = of.ray_heights(w.map, *w.dec, 0, obj);
  ASSERT_EQ(heights.size(), 3u);
  EXPECT_NEAR(heights[0], 0.75, 1e-9);
  EXPECT_NEAR(heights[1], 1.05, 1e-9);
  EXPECT_NEAR(heights[2], 1.35, 1e-9);
  const auto vps = of.compute(std::vector<ObjectInstance>{obj}, 0.3f, w.map, *w.dec,
                              std::vector<ZoneId>{}, Vector3d(1, 1, 1));
  ASSERT_EQ(vps.size(), 1u);
  const ObjectViewpoint& v = vps[0];
  EXPECT_EQ(v.zone, 0u);
  EXPECT_EQ(v.viewpoint.tag, 1u);
  EXPECT_EQ(v.instance_id, 1u);
  // Travel 1.57 - 0.5 = 1.07 m along +x from x 2.45: the last centre within it is 3.45.
  EXPECT_NEAR(v.viewpoint.position_m.x(), 3.45, 1e-9);
  EXPECT_NEAR(v.viewpoint.position_m.y(), 2.45, 1e-9);
  // Layers 0.75 / 1.05 / 1.35 m: the middle one is nearest the centroid (z 1.0).
  EXPECT_EQ(v.ray, 1);
  EXPECT_NEAR(v.viewpoint.position_m.z(), 1.05, 1e-9);
  EXPECT_NEAR(v.distance_to_object_m, std::hypot(0.57, 0.05), 1e-9);
  EXPECT_NEAR(v.viewpoint.yaw_rad, 0.0, 1e-9);
  // Facing: from an object up-left the yaw points there.
  const ObjectInstance up = instance(2, {1.45, 4.45, 1.0}, 0.5, 1.5, 0.3f);
  const auto vu = of.compute(std::vector<ObjectInstance>{up}, 0.3f, w.map, *w.dec,
                             std::vector<ZoneId>{}, Vector3d(1, 1, 1));
  ASSERT_EQ(vu.size(), 1u);
  const Vector3d e = vu[0].viewpoint.position_m;
  EXPECT_NEAR(vu[0].viewpoint.yaw_rad, std::atan2(4.45 - e.y(), 1.45 - e.x()), 1e-12);
  EXPECT_GT(vu[0].viewpoint.yaw_rad, 1.5);
  EXPECT_GE(std::hypot(1.45 - e.x(), 4.45 - e.y()), 0.5);
}

TEST(ObjectFrontiers, TheCollisionFreeEndpointNearestTheObjectWins) {
  // A low bar (z 0.3-0.6, x 3.0-3.2) across the path blocks only the lowest ray (0.45 m),
  // which is the one at the centroid's height.
  World w({vbox({30, 20, 3}, {31, 28, 5})});
  const ObjectFrontiers of = make();
  const ObjectInstance obj = instance(1, {4.02, 2.45, 0.45}, 0.25, 1.45, 0.3f);
  const auto h = of.ray_heights(w.map, *w.dec, 0, obj);
  const Vector3d c = w.dec->zone(0)->centre_m;
  const auto r0 = of.cast_ray(w.map, *w.dec, 0, c, h[0], obj.centroid_m);
  const auto r1 = of.cast_ray(w.map, *w.dec, 0, c, h[1], obj.centroid_m);
  ASSERT_TRUE(r0 && r1);
  EXPECT_NEAR(r0->position_m.x(), 2.95, 1e-9);  // stopped before the bar
  EXPECT_NEAR(r0->position_m.z(), 0.45, 1e-9);
  EXPECT_NEAR(r1->position_m.x(), 3.45, 1e-9);  // passes over it
  const auto vps = of.compute(std::vector<ObjectInstance>{obj}, 0.3f, w.map, *w.dec,
                              std::vector<ZoneId>{}, Vector3d(1, 1, 1));
  ASSERT_EQ(vps.size(), 1u);
  EXPECT_EQ(vps[0].ray, 1);
  EXPECT_NEAR(vps[0].distance_to_object_m, std::hypot(0.57, 0.4), 1e-9);
  // Every voxel of the winning ray is FREE.
  for (double x = c.x(); x <= vps[0].viewpoint.position_m.x() + 1e-9; x += 0.1) {
    EXPECT_EQ(w.map.state_at(Vector3d(x, c.y(), vps[0].viewpoint.position_m.z())),
              VoxelState::kFree);
  }
}

TEST(ObjectFrontiers, HeightsAreClampedAndBlockedStartsGiveNothing) {
  // A low slab (z 0-0.5) over the whole of cell 0: the zone is above it (slice at 1 m).
  World w({vbox({0, 0, 0}, {49, 49, 4})});
  const ObjectFrontiers of = make();
  // An object above the map top: all heights clamp to the top voxel centre (2.95 m).
  const ObjectInstance high = instance(1, {4.0, 2.45, 3.2}, 2.9, 3.5, 0.3f);
  for (double z : of.ray_heights(w.map, *w.dec, 0, high)) EXPECT_NEAR(z, 2.95, 1e-9);
  for (double z : of.ray_heights(w.map, *w.dec, 12345, high)) EXPECT_NEAR(z, 2.95, 1e-9);
  const auto vh = of.compute(std::vector<ObjectInstance>{high}, 0.3f, w.map, *w.dec,
                             std::vector<ZoneId>{}, Vector3d(1, 1, 1.5));
  ASSERT_EQ(vh.size(), 1u);
  EXPECT_NEAR(vh[0].viewpoint.position_m.z(), 2.95, 1e-9);
  // An object inside the slab's height: every ray starts in an OCCUPIED voxel -> nothing.
  const ObjectInstance low = instance(2, {4.0, 2.45, 0.25}, 0.1, 0.4, 0.3f);
  EXPECT_FALSE(of.cast_ray(w.map, *w.dec, 0, w.dec->zone(0)->centre_m, 0.25, low.centroid_m));
  EXPECT_TRUE(of.compute(std::vector<ObjectInstance>{low}, 0.3f, w.map, *w.dec,
                         std::vector<ZoneId>{}, Vector3d(1, 1, 1.5))
                  .empty());
}

TEST(ObjectFrontiers, RaysStayInsideTheZone) {
  World w;
  const ObjectFrontiers of = make();
  // In cell 1 but within r_obj of zone 0's centre.
  const ObjectInstance obj = instance(7, {7.0, 2.45, 1.0}, 0.5, 1.5, 0.3f);
  const auto vps = of.compute(std::vector<ObjectInstance>{obj}, 0.3f, w.map, *w.dec,
                              std::vector<ZoneId>{10}, Vector3d(1, 1, 1));
  ASSERT_EQ(vps.size(), 2u);  // from zone 0 and from the next zone 10
  EXPECT_EQ(vps[0].zone, 0u);
  EXPECT_NEAR(vps[0].viewpoint.position_m.x(), 4.95, 1e-9);  // the last voxel of cell 0
  EXPECT_EQ(w.dec->zone_of(vps[0].viewpoint.position_m), std::optional<ZoneId>(0));
  EXPECT_EQ(vps[1].zone, 10u);
  // Zone 10's centre (7.45) is within 0.5 m of the object: the ray does not move.
  EXPECT_NEAR(vps[1].viewpoint.position_m.x(), 7.45, 1e-9);
  EXPECT_EQ(vps[0].viewpoint.tag, 7u);
  EXPECT_EQ(vps[1].viewpoint.tag, 7u);
}

TEST(ObjectFrontiers, UpToThreePerZoneWithSeparation) {
  World w;
  const ObjectFrontiers of = make();
  std::vector<ObjectInstance> inst;
  for (int i = 0; i < 8; ++i) {
    // A ring of 8 objects 1.5 m around zone 0's centre (neighbours 1.15 m apart).
    const double a = 2.0 * 3.14159265358979 * i / 8.0 + 0.1;
    inst.push_back(instance(static_cast<uint64_t>(i + 1),
                            {2.45 + 1.5 * std::cos(a), 2.45 + 1.5 * std::sin(a), 1.0}, 0.5, 1.5,
                            0.3f - 0.01f * static_cast<float>(i)));
  }
  const auto vps =
      of.compute(inst, 0.3f, w.map, *w.dec, std::vector<ZoneId>{10}, Vector3d(1, 1, 1));
  std::vector<uint64_t> zone0, zone10;
  for (const ObjectViewpoint& v : vps) (v.zone == 0 ? zone0 : zone10).push_back(v.instance_id);
  EXPECT_EQ(zone0, (std::vector<uint64_t>{1, 2, 3}));  // 1.15 m >= 1 m apart: best three
  EXPECT_LE(zone10.size(), 3u);
  ObjectFrontierConfig c = geometric();
  c.min_separation_m = 1.2;  // neighbours now too close: 1, 3, 5
  const auto sep =
      make(c).compute(inst, 0.3f, w.map, *w.dec, std::vector<ZoneId>{}, Vector3d(1, 1, 1));
  ASSERT_EQ(sep.size(), 3u);
  EXPECT_EQ(sep[0].instance_id, 1u);
  EXPECT_EQ(sep[1].instance_id, 3u);
  EXPECT_EQ(sep[2].instance_id, 5u);
  for (const ObjectViewpoint& v : sep) {
    EXPECT_EQ(w.map.state_at(v.viewpoint.position_m), VoxelState::kFree);
    EXPECT_EQ(w.dec->zone_of(v.viewpoint.position_m), std::optional<ZoneId>(0));
  }
}

TEST(ObjectFrontiers, RaysMatchTheBruteForceOnRandomMaps) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  ObjectFrontierConfig cfg = paper_faithful(ObjectFrontierConfig{});
  cfg.min_clearance_m = 0.15;
  const ObjectFrontiers of = make(cfg);
  int rays = 0, moved = 0, blocked_early = 0;
  for (int trial = 0; trial < 6; ++trial) {
    std::vector<VoxelBox> occ;
    for (int b = 0; b < 12; ++b) {
      const Vector3i lo(static_cast<int>(rng() % 95), static_cast<int>(rng() % 45),
                        static_cast<int>(rng() % 25));
      occ.push_back(
          vbox(lo, lo + Vector3i(1 + static_cast<int>(rng() % 4), 1 + static_cast<int>(rng() % 4),
                                 1 + static_cast<int>(rng() % 5))));
    }
    World w(occ);
    for (const planning::Cell& cell : w.dec->cells()) {
      for (const planning::Zone& z : cell.zones) {
        if (z.kind != planning::ZoneKind::kFree) continue;
        auto passable = [&](const Vector3i& v) {
          if (!w.map.is_in_box(v) || w.map.state(v) != VoxelState::kFree) return false;
          if (!(static_cast<double>(w.map.esdf_at(v)) >= cfg.min_clearance_m)) return false;
          return w.dec->zone_of(w.map.center_of(v)) == std::optional<ZoneId>(z.id);
        };
        for (int k = 0; k < 40; ++k) {
          const Vector3d target(10.0 * u01(rng), 5.0 * u01(rng), 0.0);
          const double zh = 0.2 + 2.6 * u01(rng);
          const auto got = of.cast_ray(w.map, *w.dec, z.id, z.centre_m, zh, target);
          const auto want = testing::brute_force_ray_end(w.map, z.centre_m, zh, target,
                                                         cfg.min_object_distance_m, passable);
          ASSERT_EQ(got.has_value(), want.has_value());
          ++rays;
          if (!got) continue;
          EXPECT_EQ(got->voxel, *want) << "trial " << trial << " zone " << z.id;
          EXPECT_TRUE(passable(got->voxel));
          moved += got->steps > 0;
          const Vector3d s =
              w.map.center_of(w.map.voxel_of(Vector3d(z.centre_m.x(), z.centre_m.y(), zh)));
          const double full = std::hypot(target.x() - s.x(), target.y() - s.y());
          const double went = std::hypot(got->position_m.x() - s.x(), got->position_m.y() - s.y());
          blocked_early += went + 0.2 < full - cfg.min_object_distance_m;
        }
      }
    }
  }
  EXPECT_GT(rays, 200);
  EXPECT_GT(moved, rays / 4);
  EXPECT_GT(blocked_early, 10);
}

TEST(ObjectFrontiers, FromTheSemanticMemory) {
  // An object box in the map, stored by the memory; its viewpoint faces it.
  const VoxelBox box = vbox({38, 20, 0}, {41, 29, 9});  // x 3.8-4.2, y 2-3, z 0-1
  World w({box});
  auto mem = SemanticMemory::create({});
  ASSERT_TRUE(mem.ok());
  ASSERT_TRUE(mem->set_query(testing::unit(8, 0), "m").ok());
  std::vector<PatchVoxel> pairs;
  for (int z = box.min.z(); z <= box.max.z(); ++z) {
    for (int y = box.min.y(); y <= box.max.y(); ++y) {
      pairs.push_back({0, static_cast<uint32_t>(w.map.linear_index(Vector3i(38, y, z)))});
    }
  }
  ASSERT_TRUE(
      mem->integrate_patch_voxels(testing::make_patches(1, 1, 8, 4, 4, {testing::unit(8, 0)}, "m"),
                                  pairs, w.map, common::Time::from_seconds(1.0))
          .ok());
  ASSERT_EQ(mem->instances().size(), 1u);
  const ObjectFrontiers of = make();
  const auto vps = of.viewpoints(*mem, w.map, *w.dec, std::vector<ZoneId>{10}, Vector3d(1, 1, 1));
  ASSERT_EQ(vps.size(), 2u);  // from zone 0 (in front of it) and zone 10 (behind it)
  const Vector3d c = mem->instances()[0].centroid_m;
  for (const planning::ExtraViewpoint& v : vps) {
    EXPECT_EQ(v.tag, 1u);
    EXPECT_EQ(w.map.state_at(v.position_m), VoxelState::kFree);
    EXPECT_NEAR(v.yaw_rad, std::atan2(c.y() - v.position_m.y(), c.x() - v.position_m.x()), 1e-12);
  }
  EXPECT_LT(vps[0].position_m.x(), 3.8);
  EXPECT_EQ(w.dec->zone_of(vps[0].position_m), std::optional<ZoneId>(0));
  EXPECT_GT(vps[1].position_m.x(), 4.2);
  EXPECT_EQ(w.dec->zone_of(vps[1].position_m), std::optional<ZoneId>(10));
  // Without a running max (new query): no object viewpoints.
  ASSERT_TRUE(mem->set_query(testing::unit(8, 1), "m").ok());
  EXPECT_TRUE(
      of.viewpoints(*mem, w.map, *w.dec, std::vector<ZoneId>{10}, Vector3d(1, 1, 1)).empty());
}

// Beyond the paper: viewpoints that do not reach or see their object, and tiny or once-seen
// instances, get no viewpoint.
TEST(ObjectFrontiers, FiltersKeepOnlyViewpointsThatReachAndSeeTheirObject) {
  // The object at x 3.8-4.2, y 2-3 in zone 0 (x < 5).
  const VoxelBox box = vbox({38, 20, 0}, {41, 29, 9});
  ObjectInstance inst = instance(1, {4.0, 2.5, 0.5}, 0.0, 1.0, 0.3f);
  inst.box_voxels = box;
  inst.box_m.min = Vector3d(3.8, 2.0, 0.0);
  inst.box_m.max = Vector3d(4.2, 3.0, 1.0);
  inst.observations = 3;
  inst.voxels.assign(40, 0);  // only the count matters for selection
  const std::vector<ObjectInstance> insts = {inst};
  {
    World w({box});
    // Unfiltered: the endpoint stops 0.5 m short (in xy) of the centroid, x ~3.5 -> within
    // 0.3 m of the box, in sight.
    const auto all =
        make().compute(insts, 0.3f, w.map, *w.dec, std::vector<ZoneId>{0}, Vector3d(1, 1, 1));
    ASSERT_EQ(all.size(), 1u);
    ObjectFrontierConfig c = geometric();
    c.max_box_distance_m = 1.0;
    c.require_line_of_sight = true;
    EXPECT_EQ(make(c)
                  .compute(insts, 0.3f, w.map, *w.dec, std::vector<ZoneId>{0}, Vector3d(1, 1, 1))
                  .size(),
              1u);
    // Tiny / once-seen: filtered.
    c.min_instance_voxels = 41;
    EXPECT_TRUE(make(c)
                    .compute(insts, 0.3f, w.map, *w.dec, std::vector<ZoneId>{0}, Vector3d(1, 1, 1))
                    .empty());
    c.min_instance_voxels = 0;
    c.min_instance_observations = 4;
    EXPECT_TRUE(make(c)
                    .compute(insts, 0.3f, w.map, *w.dec, std::vector<ZoneId>{0}, Vector3d(1, 1, 1))
                    .empty());
  }
  {
    // A pillar between the viewpoint and the object (x 3.6, y 2.0 .. 3.0, z 0 .. 3): the
    // endpoint still comes within 1 m, but it does not see the object.
    World w({box, vbox({36, 15, 0}, {36, 34, 29})});
    ObjectFrontierConfig c = geometric();
    const auto unfiltered =
        make(c).compute(insts, 0.3f, w.map, *w.dec, std::vector<ZoneId>{0}, Vector3d(1, 1, 1));
    ASSERT_EQ(unfiltered.size(), 1u);
    EXPECT_FALSE(ObjectFrontiers::sees(w.map, unfiltered[0].viewpoint.position_m, inst));
    c.require_line_of_sight = true;
    EXPECT_TRUE(make(c)
                    .compute(insts, 0.3f, w.map, *w.dec, std::vector<ZoneId>{0}, Vector3d(1, 1, 1))
                    .empty());
    // The endpoint is 0.2+ m from the box (the pillar stops the ray at x ~3.5): a 0.1 m
    // distance limit drops it too.
    ObjectFrontierConfig d = geometric();
    d.max_box_distance_m = 0.1;
    EXPECT_TRUE(make(d)
                    .compute(insts, 0.3f, w.map, *w.dec, std::vector<ZoneId>{0}, Vector3d(1, 1, 1))
                    .empty());
  }
}

// Beyond the paper: when the rays end far from the object (here a pillar between the zone
// centre and the object stops them), a viewpoint on the ring around the object's box, in
// sight of it.
TEST(ObjectFrontiers, RingViewpointWhenTheRaysEndFarFromTheObject) {
  const VoxelBox box = vbox({40, 22, 0}, {43, 27, 7});  // x 4.0-4.4, y 2.2-2.8, z 0-0.8
  // The pillar: x 3.0 - 3.2, y 1.5 - 3.6, full height, between the zone centre (2.45, 2.45)
  // and the object.
  const VoxelBox pillar = vbox({30, 15, 0}, {31, 35, 29});
  World w({box, pillar});
  ObjectInstance inst = instance(1, {4.2, 2.5, 0.4}, 0.0, 0.8, 0.3f);
  inst.box_voxels = box;
  inst.box_m.min = Vector3d(4.0, 2.2, 0.0);
  inst.box_m.max = Vector3d(4.4, 2.8, 0.8);
  const std::vector<ObjectInstance> insts = {inst};
  ObjectFrontierConfig c = geometric();
  const auto rays =
      make(c).compute(insts, 0.3f, w.map, *w.dec, std::vector<ZoneId>{0}, Vector3d(1, 1, 1));
  double ray_d = 1e9;
  for (const auto& v : rays) {
    const Vector3d q = v.viewpoint.position_m.cwiseMax(inst.box_m.min).cwiseMin(inst.box_m.max);
    ray_d = std::min(ray_d, (v.viewpoint.position_m - q).norm());
  }
  EXPECT_GT(ray_d, 1.0);  // the paper's rays stay far from it (or give nothing)
  c.ring_viewpoints = true;
  c.max_box_distance_m = 1.0;
  const auto ring =
      make(c).compute(insts, 0.3f, w.map, *w.dec, std::vector<ZoneId>{0}, Vector3d(1, 1, 1));
  ASSERT_EQ(ring.size(), 1u);
  const Vector3d p = ring[0].viewpoint.position_m;
  const Vector3d q = p.cwiseMax(inst.box_m.min).cwiseMin(inst.box_m.max);
  EXPECT_LE((p - q).norm(), 1.0 + 1e-9);
  EXPECT_EQ(ring[0].ray, -1);
  EXPECT_EQ(w.map.state_at(p), VoxelState::kFree);
  EXPECT_TRUE(ObjectFrontiers::sees(w.map, p, inst));
  EXPECT_NEAR(ring[0].viewpoint.yaw_rad,
              std::atan2(inst.centroid_m.y() - p.y(), inst.centroid_m.x() - p.x()), 1e-12);
  EXPECT_GE(p.z(), 0.6 - 0.05);  // the ring's minimum height (voxel centre)
}

// Why instances got no viewpoint: the furthest stage each reached.
TEST(ObjectFrontiers, WithheldReasonsNameTheStageEachInstanceStoppedAt) {
  const VoxelBox box = vbox({38, 20, 0}, {41, 29, 9});
  World w({box, vbox({36, 15, 0}, {36, 34, 29})});  // a pillar hides instance 1
  ObjectInstance hidden = instance(1, {4.0, 2.5, 0.5}, 0.0, 1.0, 0.3f);
  hidden.box_voxels = box;
  hidden.box_m.min = Vector3d(3.8, 2.0, 0.0);
  hidden.box_m.max = Vector3d(4.2, 3.0, 1.0);
  hidden.voxels.assign(40, 0);
  ObjectInstance weak = instance(2, {1.0, 1.0, 1.0}, 0.5, 1.5, 0.1f);  // below 0.5 x 0.3
  ObjectInstance tiny = instance(3, {1.0, 4.0, 1.0}, 0.5, 1.5, 0.3f);  // no voxels
  ObjectInstance far = instance(4, {9.9, 4.9, 1.0}, 0.5, 1.5, 0.3f);   // 7.8 m away
  const std::vector<ObjectInstance> insts = {hidden, weak, tiny, far};
  ObjectFrontierConfig c = geometric();
  c.require_line_of_sight = true;
  c.min_instance_voxels = 10;
  std::vector<Withheld> why;
  const auto out =
      make(c).compute(insts, 0.3f, w.map, *w.dec, std::vector<ZoneId>{0}, Vector3d(1, 1, 1), &why);
  EXPECT_TRUE(out.empty());
  ASSERT_EQ(why.size(), 4u);
  EXPECT_EQ(why[0], Withheld::kNoLineOfSight);
  EXPECT_EQ(why[1], Withheld::kBelowGate);
  EXPECT_EQ(why[2], Withheld::kTooSmall);
  EXPECT_EQ(why[3], Withheld::kOutOfRange);
  c.require_line_of_sight = false;
  const auto offered =
      make(c).compute(insts, 0.3f, w.map, *w.dec, std::vector<ZoneId>{0}, Vector3d(1, 1, 1), &why);
  ASSERT_EQ(offered.size(), 1u);
  EXPECT_EQ(why[0], Withheld::kOffered);
  EXPECT_EQ(to_string(Withheld::kCrowded), "crowded out");
}

}  // namespace
// Several queries: an instance qualifies when it passes the gate of any one query (each query
// by its own running max); ranking is by the combined normalised similarity.
TEST(ObjectFrontiers, AnInstanceQualifiesByAnyQuerysGate) {
  const auto of = make();
  const Vector3d centre(1, 1, 1);
  ObjectInstance a = instance(1, Vector3d(1.2, 1, 1), 0.5, 1.0, 0.1f);
  a.similarities = {0.1f, 0.5f};  // weak for query 0, 0.5 for query 1
  const std::vector<ObjectInstance> inst{a};
  const std::vector<float> both{1.0f, 0.6f};  // gates 0.5 and 0.3: query 1 passes it
  EXPECT_TRUE(of.above_gate(a, both));
  EXPECT_EQ(of.select(inst, both, centre), std::vector<size_t>{0});
  const std::vector<float> strict{1.0f, 1.2f};  // gates 0.5 and 0.6: none
  EXPECT_FALSE(of.above_gate(a, strict));
  EXPECT_TRUE(of.select(inst, strict, centre).empty());
  const std::vector<float> unset{1.0f, 0.0f};  // query 1 has no running max yet
  EXPECT_FALSE(of.above_gate(a, unset));
  // Ranking: the higher combined normalised similarity first, whatever the raw values.
  ObjectInstance b = instance(2, Vector3d(-1, 1, 1), 0.5, 1.0, 0.9f);
  b.similarities = {0.9f, 0.0f};
  b.normalized_similarity = 0.45f;  // query 0 weighted 0.5
  ObjectInstance c = instance(3, Vector3d(1, -1, 1), 0.5, 1.0, 0.5f);
  c.similarities = {0.0f, 0.5f};
  c.normalized_similarity = 0.8f;
  const std::vector<ObjectInstance> two{b, c};
  EXPECT_EQ(of.select(two, both, centre), (std::vector<size_t>{1, 0}));
}

}  // namespace sage::semantics