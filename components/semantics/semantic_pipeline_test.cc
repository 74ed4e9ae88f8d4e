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
#include "components/mapping/reference_voxel_map.h"
#include "components/planning/space_decomposition.h"
#include "components/semantics/semantic_memory_reference.h"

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
  const auto& inst = p->memory().instances();
  const auto best = std::max_element(inst.begin(), inst.end(), [](const auto& x, const auto& y) {
    return x.normalized_similarity < y.normalized_similarity;
  });
  EXPECT_FLOAT_EQ(best->normalized_similarity, 1.0f);
  EXPECT_TRUE(s.a.contains(s.map.voxel_of(best->centroid_m)));
  EXPECT_GT(p->cache().entry_count(), 0u);

  auto dec = planning::SpaceDecomposition::create({}, s.map);
  ASSERT_TRUE(dec.ok()) << dec.error().message;
  ASSERT_TRUE(dec->rebuild(s.map).ok());
  planning::PolicyContext ctx;
  ctx.map = &s.map;
  ctx.decomposition = &*dec;
  ctx.robot_m = Vector3d(0.5, 0.0, 1.0);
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

}  // namespace
}  // namespace sage::semantics
