// SemanticPipeline on a hand-built scene: two boxes in front of a camera, the patches over
// box A carry the query direction, those over box B an orthogonal one. observe() must fill
// the memory and the cache, on_cycle_begin() must score the free zone next to box A with
// s_R = 1 and leave far zones at e_R = 0, on_sop_done() must empty the cache, and bad
// input must change nothing.
#include "components/semantics/semantic_pipeline.h"

#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "components/common/frames.h"
#include "components/mapping/testing/reference_voxel_map.h"
#include "components/planning/space_decomposition.h"
#include "components/semantics/testing/reference_semantic_memory.h"

namespace sage::semantics {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3i;
using mapping::VoxelBox;
using mapping::VoxelMap;
using mapping::VoxelState;
using testing::make_patches;
using testing::unit;

constexpr uint32_t kDim = 8;

struct Scene {
  VoxelMap map = [] {
    mapping::VoxelMapConfig cfg;
    cfg.resolution_m = 0.1;
    cfg.box_min_m = Vector3d(0, -3, 0);
    cfg.box_max_m = Vector3d(12, 3, 3);
    return std::move(VoxelMap::create(cfg)).value();
  }();
  VoxelBox a, b;
  DepthFrame frame;

  Scene() {
    VoxelBox all;
    all.min = Vector3i::Zero();
    all.max = map.dims() - Vector3i::Ones();
    map.set_state(all, VoxelState::kFree);
    a.min = {30, 36, 1};  // x 3.0-3.6, y 0.6-1.2, z 0.1-0.8
    a.max = {35, 41, 7};
    b.min = {30, 15, 1};  // y -1.5 .. -0.9
    b.max = {35, 20, 7};
    map.set_state(a, VoxelState::kOccupied);
    map.set_state(b, VoxelState::kOccupied);
    map.update_esdf();
    mapping::testing::Scene s;
    s.solids = {{map.center_of(a.min), map.center_of(a.max)},
                {map.center_of(b.min), map.center_of(b.max)}};
    common::PinholeIntrinsics K;
    K.width = 640;
    K.height = 480;
    K.fx = K.fy = 320.0;
    K.cx = 319.5;
    K.cy = 239.5;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = common::R_body_from_optical();
    T.translation() = Vector3d(0.5, 0.0, 1.0);
    frame.depth = mapping::testing::render_depth(s, K, T);
    frame.depth_K = K;
    frame.color_K = K;
    frame.T_world_depth = T;
  }
};

// 2 x 4 grid: box A is seen by column 1 of the lower row, box B by columns 2-3.
std::shared_ptr<const clip::PatchEmbeddings> patches() {
  std::vector<std::vector<float>> per(8, unit(kDim, 1));
  per[4 + 1] = unit(kDim, 0);  // row 1, col 1: box A, the query direction
  per[0 + 1] = unit(kDim, 0);
  return std::make_shared<const clip::PatchEmbeddings>(make_patches(2, 4, kDim, 640, 480, per));
}

clip::TextEmbedding query() { return {"test-model", "chair", unit(kDim, 0)}; }

std::shared_ptr<SemanticPipeline> make(SemanticPipelineConfig cfg = {}) {
  cfg.memory.pixel_stride = 1;
  cfg.memory.min_component_voxels = 1;
  cfg.cache.pixel_stride = 4;
  auto p = SemanticPipeline::create(cfg);
  EXPECT_TRUE(p.ok()) << p.error().message;
  return p.ok() ? *p : nullptr;
}

// The instance most similar to the query.
const ObjectInstance& most_similar(const SemanticPipeline& p) {
  const auto& inst = p.memory().instances();
  return *std::max_element(inst.begin(), inst.end(), [](const auto& x, const auto& y) {
    return x.normalized_similarity < y.normalized_similarity;
  });
}

// A replanning cycle's context on the scene's map and `dec`, the robot at the camera.
planning::PolicyContext context(const Scene& s, const planning::SpaceDecomposition& dec) {
  planning::PolicyContext ctx;
  ctx.map = &s.map;
  ctx.decomposition = &dec;
  ctx.robot_m = Vector3d(0.5, 0.0, 1.0);
  return ctx;
}

TEST(SemanticPipeline, ObserveFillsMemoryAndCacheAndScoresZones) {
  Scene s;
  auto p = make();
  ASSERT_TRUE(p);
  EXPECT_FALSE(p->observe(patches(), s.frame, s.map, common::Time::from_seconds(1)).ok())
      << "no query yet";
  ASSERT_TRUE(p->set_query(query()).ok());
  ASSERT_TRUE(p->observe(patches(), s.frame, s.map, common::Time::from_seconds(1)).ok());
  EXPECT_EQ(p->frames_observed(), 1u);
  // Box A is the only instance above half the running max (box B's patches are orthogonal).
  ASSERT_FALSE(p->memory().instances().empty());
  const ObjectInstance* best = &most_similar(*p);
  EXPECT_FLOAT_EQ(best->normalized_similarity, 1.0f);
  EXPECT_TRUE(s.a.contains(s.map.voxel_of(best->centroid_m)));
  EXPECT_GT(p->cache().entry_count(), 0u);

  auto dec = planning::SpaceDecomposition::create({}, s.map);
  ASSERT_TRUE(dec.ok()) << dec.error().message;
  ASSERT_TRUE(dec->rebuild(s.map).ok());
  const planning::PolicyContext ctx = context(s, *dec);
  p->on_cycle_begin(ctx);
  EXPECT_GT(p->last_cycle().free_zones, 1u);
  EXPECT_GE(p->last_cycle().zones_with_objects, 1u);
  // Every zone with objects in range scores >= 0 (only box A's instance passed the gate);
  // a zone beyond r of every instance has e_R = 0 (nullopt: s_R = 0 -> m_TSP 1.556).
  int scored = 0, unscored = 0;
  for (const auto& cell : dec->cells()) {
    for (const auto& z : cell.zones) {
      if (z.kind != planning::ZoneKind::kFree) continue;
      const auto sr = p->region_similarity(z.id);
      const double d = (z.centre_m - best->centroid_m).norm();
      if (d > p->memory().config().region_epsilon_m + 2.5 + 1.0) {
        EXPECT_FALSE(sr.has_value()) << "zone " << z.id << " at " << d << " m";
        ++unscored;
      }
      if (sr) {
        EXPECT_GE(*sr, -1.0);
        EXPECT_LE(*sr, 1.0);
        ++scored;
      }
    }
  }
  EXPECT_GE(scored, 1);
  EXPECT_GE(unscored, 1);
  // Object similarity by instance id; unknown ids are nullopt.
  EXPECT_NEAR(*p->object_similarity(best->id), 1.0, 1e-6);
  EXPECT_FALSE(p->object_similarity(999999).has_value());
  // The cache is reset after the SOP.
  p->on_sop_done();
  EXPECT_EQ(p->cache().frames_since_reset(), 0u);
  EXPECT_GT(p->footprint_bytes(), 0u);
}

// One query, weighted or not, set or added: exactly the single-query pipeline (s_R of every
// zone, s_F / c_F of every frontier, the object viewpoints and their similarities).
TEST(SemanticPipeline, OneWeightedQueryIsExactlyTheSingleQueryPipeline) {
  Scene s;
  auto one = make();
  auto weighted = make();
  ASSERT_TRUE(one && weighted);
  ASSERT_TRUE(one->set_query(query()).ok());
  ASSERT_TRUE(weighted->add_query(query(), 2.5).ok());
  for (auto* p : {one.get(), weighted.get()}) {
    ASSERT_TRUE(p->observe(patches(), s.frame, s.map, common::Time::from_seconds(1)).ok());
  }
  auto dec = planning::SpaceDecomposition::create({}, s.map);
  ASSERT_TRUE(dec.ok() && dec->rebuild(s.map).ok());
  const planning::PolicyContext ctx = context(s, *dec);
  one->on_cycle_begin(ctx);
  weighted->on_cycle_begin(ctx);
  int zones = 0;
  for (const auto& cell : dec->cells()) {
    for (const auto& z : cell.zones) {
      EXPECT_EQ(one->region_similarity(z.id), weighted->region_similarity(z.id));
      zones += one->region_similarity(z.id).has_value();
    }
  }
  EXPECT_GE(zones, 1);
  const auto va = one->object_viewpoints(ctx);
  const auto vb = weighted->object_viewpoints(ctx);
  ASSERT_EQ(va.size(), vb.size());
  for (size_t k = 0; k < va.size(); ++k) {
    EXPECT_EQ(va[k].tag, vb[k].tag);
    EXPECT_EQ(va[k].position_m, vb[k].position_m);
    EXPECT_EQ(one->object_similarity(va[k].tag), weighted->object_similarity(vb[k].tag));
  }
}

// Two queries, chair (box A) and sofa (box B), sofa weighted twice: both boxes become
// instances, the sofa's scores 1 and the chair's 0.5 (the weighted max); removing the sofa
// brings the chair back to 1. A vehicle's reach survives adding a query.
TEST(SemanticPipeline, TwoQueriesSteerByTheWeightedMax) {
  Scene s;
  auto p = make();
  ASSERT_TRUE(p);
  ASSERT_TRUE(p->add_query(query(), 1.0).ok());
  ASSERT_TRUE(p->add_query({"test-model", "sofa", unit(kDim, 1)}, 2.0).ok());
  EXPECT_FALSE(p->add_query({"test-model", "", unit(kDim, 2)}, 1.0).ok()) << "a text is needed";
  ASSERT_TRUE(p->observe(patches(), s.frame, s.map, common::Time::from_seconds(1)).ok());
  const ObjectInstance* chair = nullptr;
  const ObjectInstance* sofa = nullptr;
  for (const ObjectInstance& i : p->memory().instances()) {
    if (s.a.contains(s.map.voxel_of(i.centroid_m)) && i.normalized_similarities[0] > 0.99f) {
      chair = &i;
    }
    if (s.b.contains(s.map.voxel_of(i.centroid_m)) && i.normalized_similarities[1] > 0.99f) {
      sofa = &i;
    }
  }
  ASSERT_NE(chair, nullptr);
  ASSERT_NE(sofa, nullptr);
  EXPECT_NEAR(*p->object_similarity(chair->id), 0.5, 1e-6);
  EXPECT_NEAR(*p->object_similarity(sofa->id), 1.0, 1e-6);
  const uint64_t chair_id = chair->id;
  p->on_vehicle_position(chair->centroid_m);  // the vehicle reaches the chair
  ASSERT_EQ(p->visited_instances().count(chair_id), 1u);
  ASSERT_TRUE(p->add_query({"test-model", "lamp", unit(kDim, 3)}, 1.0).ok());
  EXPECT_EQ(p->visited_instances().count(chair_id), 1u) << "adding a query keeps the reach";
  ASSERT_TRUE(p->remove_query("sofa").ok());
  ASSERT_TRUE(p->remove_query("lamp").ok());
  EXPECT_FALSE(p->remove_query("sofa").ok());
  EXPECT_NEAR(*p->object_similarity(chair_id), 1.0, 1e-6);
}

TEST(SemanticPipeline, BadInputChangesNothing) {
  Scene s;
  auto p = make();
  ASSERT_TRUE(p);
  ASSERT_TRUE(p->set_query(query()).ok());
  // Patches of another model.
  auto other = std::make_shared<clip::PatchEmbeddings>(*patches());
  other->model_id = "another-model";
  EXPECT_FALSE(p->observe(other, s.frame, s.map, common::Time::from_seconds(1)).ok());
  // A NaN pose.
  DepthFrame bad = s.frame;
  bad.T_world_depth.translation().x() = std::nan("");
  EXPECT_FALSE(p->observe(patches(), bad, s.map, common::Time::from_seconds(1)).ok());
  EXPECT_FALSE(p->observe(nullptr, s.frame, s.map, common::Time::from_seconds(1)).ok());
  EXPECT_TRUE(p->memory().instances().empty());
  EXPECT_EQ(p->cache().entry_count(), 0u);
  EXPECT_EQ(p->frames_observed(), 0u);
  // A query of another model once instances exist is refused.
  ASSERT_TRUE(p->observe(patches(), s.frame, s.map, common::Time::from_seconds(1)).ok());
  EXPECT_FALSE(p->set_query({"another-model", "chair", unit(kDim, 0)}).ok());
  // A changed query of the same model re-scores (the running max restarts).
  ASSERT_TRUE(p->set_query({"test-model", "sofa", unit(kDim, 1)}).ok());
  EXPECT_FALSE(p->memory().has_running_max());
}

TEST(SemanticPipeline, WithoutQueryOrContextNothingIsScored) {
  auto p = make();
  ASSERT_TRUE(p);
  planning::PolicyContext ctx;
  p->on_cycle_begin(ctx);
  EXPECT_EQ(p->last_cycle().free_zones, 0u);
  EXPECT_FALSE(p->region_similarity(10).has_value());
  EXPECT_EQ(p->frontier_semantics(3).confidence, 0.0);
  EXPECT_TRUE(p->object_viewpoints(ctx).empty());
}

// Beyond the paper: a deferred instance (its approach ended in unknown space) gets no object
// viewpoint for the given number of cycles, is withheld as "deferred", then comes back.
TEST(SemanticPipeline, DeferredInstancesComeBackAfterTheirCycles) {
  Scene s;
  auto p = make(paper_faithful(SemanticPipelineConfig{}));
  ASSERT_TRUE(p);
  ASSERT_TRUE(p->set_query(query()).ok());
  ASSERT_TRUE(p->observe(patches(), s.frame, s.map, common::Time::from_seconds(1)).ok());
  auto dec = planning::SpaceDecomposition::create({}, s.map);
  ASSERT_TRUE(dec.ok()) << dec.error().message;
  ASSERT_TRUE(dec->rebuild(s.map).ok());
  const planning::PolicyContext ctx = context(s, *dec);
  p->on_cycle_begin(ctx);
  auto offered = [&](uint64_t id) {
    for (const auto& v : p->object_viewpoints(ctx)) {
      if (v.tag == id) return true;
    }
    return false;
  };
  auto withheld_as = [&](uint64_t id) {
    for (const auto& w : p->withheld()) {
      if (w.instance_id == id) return w.reason;
    }
    return Withheld::kOffered;
  };
  const uint64_t best = most_similar(*p).id;
  ASSERT_TRUE(offered(best));
  p->defer_object(best, 2);
  EXPECT_FALSE(offered(best));
  EXPECT_EQ(withheld_as(best), Withheld::kDeferred);
  EXPECT_FALSE(offered(best));
  EXPECT_TRUE(offered(best));
  EXPECT_EQ(withheld_as(best), Withheld::kOffered);
  p->defer_object(best, 0);  // nothing
  EXPECT_TRUE(offered(best));
  EXPECT_TRUE(p->visited_instances().empty());
}

// Beyond the paper: an instance counts as visited once the vehicle came within
// object_reach_m of its box (not only of its viewpoint).
TEST(SemanticPipeline, InstancesWithinReachOfTheVehicleAreVisited) {
  SemanticPipelineConfig cfg;
  cfg.object_reach_m = 1.0;
  auto p = SemanticPipeline::create(cfg).value();
  ASSERT_TRUE(p->set_query({"m", "q", testing::unit(8, 0)}).ok());
  mapping::VoxelMapConfig mc;
  mc.box_min_m = Eigen::Vector3d(0, 0, 0);
  mc.box_max_m = Eigen::Vector3d(4, 4, 2);
  auto map = mapping::VoxelMap::create(mc).value();
  mapping::VoxelBox all;
  all.min = Eigen::Vector3i::Zero();
  all.max = map.dims() - Eigen::Vector3i::Ones();
  map.set_state(all, mapping::VoxelState::kOccupied);
  // One instance over voxels x 20..21 (2.0 - 2.2 m).
  std::vector<PatchVoxel> pairs;
  for (int i = 20; i <= 21; ++i) {
    for (int j = 10; j <= 11; ++j) {
      for (int k = 5; k <= 6; ++k) {
        pairs.push_back({0, static_cast<uint32_t>(map.linear_index(Eigen::Vector3i(i, j, k)))});
      }
    }
  }
  auto& mem = const_cast<SemanticMemory&>(p->memory());
  ASSERT_TRUE(
      mem.integrate_patch_voxels(testing::make_patches(1, 1, 8, 4, 4, {testing::unit(8, 0)}, "m"),
                                 pairs, map, common::Time::from_seconds(1))
          .ok());
  ASSERT_EQ(p->memory().instances().size(), 1u);
  const uint64_t id = p->memory().instances()[0].id;
  p->on_vehicle_position(Eigen::Vector3d(0.5, 1.05, 0.55));  // 1.5 m from the box (x 2.0)
  EXPECT_EQ(p->visited_instances().count(id), 0u);
  p->on_vehicle_position(Eigen::Vector3d(1.2, 1.05, 0.55));  // 0.8 m
  EXPECT_EQ(p->visited_instances().count(id), 1u);
  // Off (the paper): never by distance.
  auto q = SemanticPipeline::create(paper_faithful(cfg)).value();
  q->on_vehicle_position(Eigen::Vector3d(2.1, 1.05, 0.55));
  EXPECT_TRUE(q->visited_instances().empty());
}

}  // namespace
}  // namespace sage::semantics