#include "components/semantics/semantic_memory.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "components/common/config.h"
#include "components/common/frames.h"
#include "components/mapping/testing/reference_voxel_map.h"
#include "components/semantics/requery.h"
#include "components/semantics/testing/reference_semantic_memory.h"

namespace sage::semantics {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3i;
using mapping::VoxelBox;
using mapping::VoxelMap;
using mapping::VoxelState;
using testing::make_patches;
using testing::mix;
using testing::unit;

constexpr uint32_t kDim = 8;
constexpr double kPi = 3.14159265358979323846;

VoxelMap make_map(const Vector3d& lo, const Vector3d& hi, double res = 0.1) {
  mapping::VoxelMapConfig cfg;
  cfg.resolution_m = res;
  cfg.box_min_m = lo;
  cfg.box_max_m = hi;
  return std::move(VoxelMap::create(cfg)).value();
}

void fill(VoxelMap& map, const Vector3i& lo, const Vector3i& hi, VoxelState s) {
  VoxelBox b;
  b.min = lo;
  b.max = hi;
  map.set_state(b, s);
}

void fill_all(VoxelMap& map, VoxelState s) {
  fill(map, Vector3i::Zero(), map.dims() - Vector3i::Ones(), s);
}

VoxelBox vbox(const Vector3i& lo, const Vector3i& hi) {
  VoxelBox b;
  b.min = lo;
  b.max = hi;
  return b;
}

// World box spanning the centres of voxels lo..hi (faces on voxel-centre planes, so every
// surface point of the rendered box falls inside one of its voxels).
mapping::testing::Box centre_box(const VoxelMap& map, const Vector3i& lo, const Vector3i& hi) {
  return {map.center_of(lo), map.center_of(hi)};
}

// The paper's memory unless a test turns a rule beyond it on.
SemanticMemory make_memory(SemanticMemoryConfig cfg = paper_faithful(SemanticMemoryConfig{})) {
  auto r = SemanticMemory::create(cfg);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return std::move(r).value();
}

common::PinholeIntrinsics intrinsics(int w, int h, double f) {
  common::PinholeIntrinsics K;
  K.width = w;
  K.height = h;
  K.fx = K.fy = f;
  K.cx = (w - 1) / 2.0;
  K.cy = (h - 1) / 2.0;
  return K;
}

// Level camera at p looking along world +x rotated by yaw.
Eigen::Isometry3d camera(const Vector3d& p, double yaw = 0.0) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() =
      Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix() * common::R_body_from_optical();
  T.translation() = p;
  return T;
}

std::vector<PatchVoxel> pairs_for(uint32_t patch, const VoxelMap& map, const VoxelBox& b) {
  std::vector<PatchVoxel> out;
  for (int z = b.min.z(); z <= b.max.z(); ++z) {
    for (int y = b.min.y(); y <= b.max.y(); ++y) {
      for (int x = b.min.x(); x <= b.max.x(); ++x) {
        out.push_back({patch, static_cast<uint32_t>(map.linear_index(Vector3i(x, y, z)))});
      }
    }
  }
  return out;
}

std::vector<PatchVoxel> concat(std::vector<PatchVoxel> a, const std::vector<PatchVoxel>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

const common::Time kT0 = common::Time::from_seconds(1.0);
const common::Time kT1 = common::Time::from_seconds(2.0);

// ---------------------------------------------------------------- config and rules

TEST(SemanticMemoryConfig, DefaultsValidAndBadValuesRejected) {
  EXPECT_TRUE(SemanticMemory::create({}).ok());
  SemanticMemoryConfig c;
  c.alpha_min = 0.6;  // > alpha_max 0.5
  EXPECT_FALSE(SemanticMemory::create(c).ok());
  c = {};
  c.alpha_max = 1.0;
  EXPECT_FALSE(SemanticMemory::create(c).ok());
  c = {};
  c.min_depth_m = 6.0;
  EXPECT_FALSE(SemanticMemory::create(c).ok());
  c = {};
  c.pixel_stride = 0;
  EXPECT_FALSE(SemanticMemory::create(c).ok());
  c = {};
  c.gate_fraction = std::nan("");
  EXPECT_FALSE(SemanticMemory::create(c).ok());
  EXPECT_NE(common::describe_config(SemanticMemoryConfig{}).find("association_cosine"),
            std::string::npos);
}

TEST(ConnectedComponents, HandBuilt) {
  const Vector3i dims(10, 10, 10);
  auto lin = [&](int x, int y, int z) { return static_cast<uint32_t>(x + 10 * (y + 10 * z)); };
  // A diagonal chain (26-connected only), a separate pair, a lone voxel at the grid corner,
  // and a voxel at x = 9 next to one at x = 0 of the following row (not neighbours).
  std::vector<uint32_t> v = {lin(1, 1, 1), lin(2, 2, 2), lin(3, 3, 3), lin(6, 1, 1),
                             lin(7, 1, 1), lin(9, 9, 9), lin(9, 4, 0), lin(0, 5, 0)};
  std::sort(v.begin(), v.end());
  const auto comps = connected_components(v, dims);
  ASSERT_EQ(comps.size(), 5u);
  std::set<std::vector<uint32_t>> got(comps.begin(), comps.end());
  EXPECT_TRUE(got.count({lin(1, 1, 1), lin(2, 2, 2), lin(3, 3, 3)}));
  EXPECT_TRUE(got.count({lin(6, 1, 1), lin(7, 1, 1)}));
  EXPECT_TRUE(got.count({lin(9, 9, 9)}));
  EXPECT_TRUE(got.count({lin(9, 4, 0)}));
  EXPECT_TRUE(got.count({lin(0, 5, 0)}));
  for (size_t i = 1; i < comps.size(); ++i) EXPECT_LT(comps[i - 1][0], comps[i][0]);
  EXPECT_TRUE(connected_components({}, dims).empty());
}

TEST(ConnectedComponents, MatchesUnionFindOnRandomSets) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const Vector3i dims(3 + static_cast<int>(rng() % 8), 3 + static_cast<int>(rng() % 8),
                        1 + static_cast<int>(rng() % 6));
    const uint32_t n = static_cast<uint32_t>(dims.prod());
    const double density = 0.05 + 0.3 * (rng() % 100) / 100.0;
    std::vector<uint32_t> v;
    for (uint32_t i = 0; i < n; ++i) {
      if ((rng() % 1000) / 1000.0 < density) v.push_back(i);
    }
    EXPECT_EQ(connected_components(v, dims), testing::union_find_components(v, dims))
        << "trial " << trial;
  }
}

TEST(AssociationRules, VerticalOverlapIsAFractionOfTheLargerExtent) {
  // Floor slab z 0..0 against an object z 0..9: 1 / 10.
  EXPECT_DOUBLE_EQ(
      vertical_overlap_fraction(vbox({0, 0, 0}, {50, 50, 0}), vbox({5, 5, 0}, {7, 7, 9})), 0.1);
  // Object z 2..9 vs partial view z 5..8: 4 / 8.
  EXPECT_DOUBLE_EQ(
      vertical_overlap_fraction(vbox({0, 0, 2}, {1, 1, 9}), vbox({0, 0, 5}, {1, 1, 8})), 0.5);
  EXPECT_DOUBLE_EQ(
      vertical_overlap_fraction(vbox({0, 0, 0}, {1, 1, 3}), vbox({0, 0, 4}, {1, 1, 8})), 0.0);
  EXPECT_DOUBLE_EQ(vertical_overlap_fraction(VoxelBox{}, vbox({0, 0, 0}, {1, 1, 1})), 0.0);
}

TEST(AssociationRules, AlphaFormulaAndMonotone) {
  SemanticMemoryConfig c;  // alpha_max 0.5, alpha_min 0.05, ref 100
  EXPECT_DOUBLE_EQ(fusion_alpha(c, 0), 0.5);
  EXPECT_DOUBLE_EQ(fusion_alpha(c, 100), 0.25);
  EXPECT_DOUBLE_EQ(fusion_alpha(c, 300), 0.125);
  EXPECT_DOUBLE_EQ(fusion_alpha(c, 900), 0.05);     // exactly the floor
  EXPECT_DOUBLE_EQ(fusion_alpha(c, 100000), 0.05);  // clamped
  double prev = 1.0;
  for (size_t n = 0; n < 5000; n += 7) {
    const double a = fusion_alpha(c, n);
    EXPECT_LE(a, prev);
    EXPECT_GE(a, c.alpha_min);
    EXPECT_LE(a, c.alpha_max);
    prev = a;
  }
}

TEST(AssociationRules, FuseEmbeddingIsTheNormalisedMixture) {
  std::vector<float> e = {1.0f, 0.0f, 0.0f};
  const std::vector<float> p = {0.0f, 1.0f, 0.0f};
  ASSERT_TRUE(fuse_embedding(e, p, 0.25));
  const double n = std::sqrt(0.75 * 0.75 + 0.25 * 0.25);
  EXPECT_NEAR(e[0], 0.75 / n, 1e-7);
  EXPECT_NEAR(e[1], 0.25 / n, 1e-7);
  EXPECT_EQ(e[2], 0.0f);
  std::vector<float> a = {1.0f, 0.0f};
  const std::vector<float> b = {-1.0f, 0.0f};
  EXPECT_FALSE(fuse_embedding(a, b, 0.5));  // zero mixture: unchanged
  EXPECT_EQ(a[0], 1.0f);
}

// ---------------------------------------------------------------- projection

TEST(SemanticMemoryProjection, MatchesBruteForceWithASeparateColourCamera) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (int trial = 0; trial < 6; ++trial) {
    VoxelMap map = make_map(Vector3d(0, -3, 0), Vector3d(6, 3, 3));
    // Random occupancy: each voxel of a thick random box region occupied with 60 %.
    fill_all(map, VoxelState::kFree);
    for (int k = 0; k < map.dims().z(); ++k) {
      for (int j = 0; j < map.dims().y(); ++j) {
        for (int i = 20; i < map.dims().x(); ++i) {
          if (u01(rng) < 0.6) map.set_state(Vector3i(i, j, k), VoxelState::kOccupied);
        }
      }
    }
    mapping::testing::Scene scene;
    for (int b = 0; b < 5; ++b) {
      const Vector3d c(2.5 + 3.0 * u01(rng), -2.0 + 4.0 * u01(rng), 0.5 + 2.0 * u01(rng));
      scene.solids.push_back({c - Vector3d(0.3, 0.4, 0.5), c + Vector3d(0.3, 0.4, 0.5)});
    }
    scene.room = mapping::testing::Box{Vector3d(-1, -2.93, 0.07), Vector3d(5.91, 2.93, 2.94)};
    const common::PinholeIntrinsics Kd = intrinsics(96, 72, 50.0 + 20.0 * u01(rng));
    common::PinholeIntrinsics Kc = intrinsics(120, 80, 60.0 + 20.0 * u01(rng));
    Kc.cx += 3.3;
    Kc.cy -= 2.1;
    DepthFrame f;
    const common::Image depth32 =
        mapping::testing::render_depth(scene, Kd, camera(Vector3d(0.3, 0.1 * trial, 1.4), 0.1));
    const common::Image depth16 = mapping::testing::to_16uc1(depth32);
    f.depth = trial % 2 ? depth16 : depth32;
    f.depth_K = Kd;
    f.color_K = Kc;
    f.T_world_depth = camera(Vector3d(0.3, 0.1 * trial, 1.4), 0.1);
    f.T_color_depth = Eigen::Isometry3d::Identity();
    f.T_color_depth.linear() =
        Eigen::AngleAxisd(0.05 * u01(rng), Vector3d(u01(rng), u01(rng), 1).normalized())
            .toRotationMatrix();
    f.T_color_depth.translation() = Vector3d(0.05 * u01(rng) - 0.025, 0.02, 0.01);
    clip::PatchEmbeddings patches = make_patches(5, 7, kDim, 120, 80, {unit(kDim, 0)});
    patches.crop = clip::grid_crop(120, 80, clip::CropMode::kCenter);  // x 20, 80 x 80
    patches.rows = 5;
    patches.cols = 7;
    SemanticMemoryConfig cfg = paper_faithful(SemanticMemoryConfig{});
    cfg.pixel_stride = 1 + trial % 3;
    cfg.max_depth_m = 4.5;
    SemanticMemory mem = make_memory(cfg);
    auto got = mem.project(patches, f, map);
    ASSERT_TRUE(got.ok()) << got.error().message;
    const auto want = testing::brute_force_project(patches, f, map, cfg.pixel_stride,
                                                   cfg.min_depth_m, cfg.max_depth_m);
    EXPECT_GT(want.size(), 100u);
    EXPECT_EQ(got.value(), want) << "trial " << trial;
    // A mask keeps exactly the wanted patches' pairs.
    std::vector<uint8_t> mask(35, 0);
    mask[17] = mask[3] = 1;
    auto masked = mem.project(patches, f, map, mask);
    ASSERT_TRUE(masked.ok());
    std::vector<PatchVoxel> want_masked;
    for (const PatchVoxel& p : want) {
      if (mask[p.patch]) want_masked.push_back(p);
    }
    EXPECT_EQ(masked.value(), want_masked);
  }
}

// ---------------------------------------------------------------- hand-built scenes

struct TwoBoxScene {
  VoxelMap map = make_map(Vector3d(0, -3, 0), Vector3d(6, 3, 3));
  VoxelBox a = vbox({30, 36, 1}, {35, 41, 7});  // x 3.0-3.6, y 0.6-1.2, z 0.1-0.8
  VoxelBox b = vbox({30, 15, 1}, {35, 20, 7});  // y -1.5 .. -0.9
  // 640 x 480 so that even the grazing inner side faces are sampled densely (< 1 voxel).
  common::PinholeIntrinsics K = intrinsics(640, 480, 320.0);
  Eigen::Isometry3d T = camera(Vector3d(0.5, 0.0, 1.0));
  DepthFrame frame;

  TwoBoxScene() {
    fill_all(map, VoxelState::kFree);
    map.set_state(a, VoxelState::kOccupied);
    map.set_state(b, VoxelState::kOccupied);
    mapping::testing::Scene scene;
    scene.solids = {centre_box(map, a.min, a.max), centre_box(map, b.min, b.max)};
    frame.depth = mapping::testing::render_depth(scene, K, T);
    frame.depth_K = K;
    frame.color_K = K;
    frame.T_world_depth = T;
  }
};

TEST(SemanticMemory, TwoBoxesGiveTwoInstancesWithTheirBoxes) {
  TwoBoxScene s;
  SemanticMemoryConfig cfg = paper_faithful(SemanticMemoryConfig{});
  cfg.pixel_stride = 1;
  cfg.min_component_voxels = 1;
  SemanticMemory mem = make_memory(cfg);
  ASSERT_TRUE(mem.set_query(mix(kDim, 0, 1, 1.2), "test-model").ok());
  // 2 x 4 grid; the boxes are below the horizon (row 1), box A in column 1, box B across
  // columns 2 and 3 (so its two components are fused into one instance).
  const auto patches = make_patches(2, 4, kDim, 640, 480, {unit(kDim, 0)});
  auto r = mem.integrate(patches, s.frame, s.map, kT0);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->gated_patches, 8u);  // equal similarities: every patch is the max
  EXPECT_EQ(r->created, 2u);
  EXPECT_GE(r->fused, 1u);
  ASSERT_EQ(mem.instances().size(), 2u);
  const ObjectInstance& ia = mem.instances()[0];
  const ObjectInstance& ib = mem.instances()[1];
  EXPECT_EQ(ia.id, 1u);
  EXPECT_EQ(ib.id, 2u);
  // Visible faces: front (x = 30), inner side and top: the whole voxel box.
  EXPECT_EQ(ia.box_voxels.min, s.a.min);
  EXPECT_EQ(ia.box_voxels.max, s.a.max);
  EXPECT_EQ(ib.box_voxels.min, s.b.min);
  EXPECT_EQ(ib.box_voxels.max, s.b.max);
  EXPECT_NEAR(ia.box_m.min.x(), 3.0, 1e-9);
  EXPECT_NEAR(ia.box_m.max.y(), 1.2, 1e-9);
  EXPECT_NEAR(ib.box_m.min.y(), -1.5, 1e-9);
  EXPECT_NEAR(ia.box_m.max.z(), 0.8, 1e-9);
  // Stored voxels are exactly the voxels the pixels hit (brute force), per box.
  const auto want = testing::brute_force_project(patches, s.frame, s.map, 1, 0.1, 5.0);
  std::set<uint32_t> in_a, in_b;
  for (const PatchVoxel& p : want) {
    (s.a.contains(s.map.voxel_of_index(p.voxel)) ? in_a : in_b).insert(p.voxel);
  }
  EXPECT_EQ(ia.voxels, std::vector<uint32_t>(in_a.begin(), in_a.end()));
  EXPECT_EQ(ib.voxels, std::vector<uint32_t>(in_b.begin(), in_b.end()));
  Vector3d centroid = Vector3d::Zero();
  for (uint32_t v : in_a) centroid += s.map.center_of(s.map.voxel_of_index(v));
  EXPECT_LT((ia.centroid_m - centroid / static_cast<double>(in_a.size())).norm(), 1e-9);
  EXPECT_EQ(ia.first_seen, kT0);
  EXPECT_EQ(ia.embedding, unit(kDim, 0));
  EXPECT_NEAR(ia.similarity, std::cos(1.2), 1e-6);
  EXPECT_FLOAT_EQ(ia.normalized_similarity, 1.0f);
  EXPECT_FLOAT_EQ(mem.running_max(), static_cast<float>(std::cos(1.2)));
}

TEST(SemanticMemory, OnePatchOverTwoSeparatedSurfacesGivesTwoComponents) {
  TwoBoxScene s;
  SemanticMemory mem = make_memory();
  ASSERT_TRUE(mem.set_query(unit(kDim, 0), "test-model").ok());
  const auto patches = make_patches(1, 1, kDim, 640, 480, {unit(kDim, 0)});
  auto r = mem.integrate(patches, s.frame, s.map, kT0);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->components, 2u);
  EXPECT_EQ(r->created, 2u);
  ASSERT_EQ(mem.instances().size(), 2u);
  EXPECT_TRUE(s.b.contains(mem.instances()[0].box_voxels.min));  // B has the smaller y index
  EXPECT_TRUE(s.a.contains(mem.instances()[1].box_voxels.max));
}

TEST(SemanticMemory, IntegratedTsdfMapGivesInstancesOnTheBoxes) {
  // The map from the depth itself (TSDF integration) instead of set_state. Faces off the
  // voxel planes (a face on a plane puts its points on the FREE side).
  VoxelMap map = make_map(Vector3d(0, -3, 0), Vector3d(6, 3, 3));
  const mapping::testing::Box a{Vector3d(3.03, 0.63, 0.63), Vector3d(3.63, 1.23, 1.43)};
  const mapping::testing::Box b{Vector3d(3.03, -1.47, 0.63), Vector3d(3.63, -0.87, 1.23)};
  mapping::testing::Scene scene;
  scene.solids = {a, b};
  scene.room = mapping::testing::Box{Vector3d(-1, -5, -1), Vector3d(8, 5, 5)};  // outside the map
  const auto K = intrinsics(640, 480, 320.0);
  const common::Image depth = mapping::testing::render_depth(scene, K, camera({0.5, 0, 1.0}));
  ASSERT_TRUE(map.integrate_depth(depth, K, camera({0.5, 0, 1.0})).ok());
  DepthFrame f;
  f.depth = depth;
  f.depth_K = K;
  f.color_K = K;
  f.T_world_depth = camera({0.5, 0, 1.0});
  // The grazing inner side faces are thin in the TSDF: a voxel of them can be FREE, which
  // splits a side face from the front face by a one-voxel gap. With the default one-voxel
  // margin such a fragment is its own instance; a two-voxel margin bridges the gap.
  for (int margin : {1, 2}) {
    SemanticMemoryConfig cfg = paper_faithful(SemanticMemoryConfig{});
    cfg.association_margin_voxels = margin;
    SemanticMemory mem = make_memory(cfg);
    ASSERT_TRUE(mem.set_query(unit(kDim, 0), "test-model").ok());
    auto r = mem.integrate(make_patches(3, 4, kDim, 640, 480, {unit(kDim, 0)}), f, map, kT0);
    ASSERT_TRUE(r.ok()) << r.error().message;
    if (margin == 2) {
      EXPECT_EQ(mem.instances().size(), 2u);
    } else {
      EXPECT_GE(mem.instances().size(), 2u);
      EXPECT_LE(mem.instances().size(), 4u);
    }
    // Every instance lies on one box (within two voxels); together they span each box.
    common::AxisAlignedBox cover[2];
    for (const ObjectInstance& inst : mem.instances()) {
      const int which = inst.centroid_m.y() > 0 ? 0 : 1;
      const mapping::testing::Box& truth = which == 0 ? a : b;
      EXPECT_TRUE((inst.box_m.min.array() >= truth.min.array() - 0.21).all()) << inst.id;
      EXPECT_TRUE((inst.box_m.max.array() <= truth.max.array() + 0.21).all()) << inst.id;
      cover[which].expand(inst.box_m);
    }
    for (int w = 0; w < 2; ++w) {
      const mapping::testing::Box& truth = w == 0 ? a : b;
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(cover[w].min[k], truth.min[k], 0.21) << "box " << w << " axis " << k;
        EXPECT_NEAR(cover[w].max[k], truth.max[k], 0.21) << "box " << w << " axis " << k;
      }
    }
  }
}

// ---------------------------------------------------------------- gating, association, EMA

struct VoxelFixture {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(4, 4, 2));
  VoxelFixture() { fill_all(map, VoxelState::kOccupied); }
};

TEST(SemanticMemory, GateIsHalfTheRunningMax) {
  VoxelFixture fx;
  SemanticMemory mem = make_memory();
  ASSERT_TRUE(mem.set_query(unit(kDim, 0), "test-model").ok());
  EXPECT_FALSE(mem.has_running_max());
  // Four patches with similarities 0.8, 0.41, 0.39, 0.2 on separated boxes.
  const std::vector<double> sims = {0.8, 0.41, 0.39, 0.2};
  std::vector<std::vector<float>> emb;
  for (double c : sims) emb.push_back(mix(kDim, 0, 1, std::acos(c)));
  const auto patches = make_patches(1, 4, kDim, 40, 10, emb);
  std::vector<PatchVoxel> pairs;
  for (uint32_t p = 0; p < 4; ++p) {
    pairs = concat(pairs, pairs_for(p, fx.map,
                                    vbox({2 + 8 * static_cast<int>(p), 2, 2},
                                         {4 + 8 * static_cast<int>(p), 4, 4})));
  }
  auto r = mem.integrate_patch_voxels(patches, pairs, fx.map, kT0);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_NEAR(mem.running_max(), 0.8, 1e-6);
  EXPECT_EQ(r->gated_patches, 2u);  // 0.8 and 0.41 >= 0.4
  EXPECT_EQ(r->created, 2u);
  ASSERT_EQ(mem.instances().size(), 2u);
  EXPECT_NEAR(mem.instances()[1].similarity, 0.41, 1e-6);
  EXPECT_NEAR(mem.instances()[1].normalized_similarity, 0.41 / 0.8, 1e-6);
  // A weaker frame: its own max is 0.39 but the running max stays 0.8 -> nothing passes.
  const auto weak = make_patches(1, 4, kDim, 40, 10, {mix(kDim, 0, 1, std::acos(0.39))});
  auto r2 = mem.integrate_patch_voxels(weak, pairs, fx.map, kT1);
  ASSERT_TRUE(r2.ok());
  EXPECT_EQ(r2->gated_patches, 0u);
  EXPECT_EQ(mem.instances().size(), 2u);
  EXPECT_NEAR(r2->frame_max_similarity, 0.39, 1e-6);
  EXPECT_NEAR(mem.running_max(), 0.8, 1e-6);
  // A frame with a better patch raises the max first, then gates its own patches by it.
  std::vector<std::vector<float>> strong = emb;
  strong[3] = unit(kDim, 0);  // 1.0 -> gate 0.5: only 0.8 and 1.0 pass
  auto r3 =
      mem.integrate_patch_voxels(make_patches(1, 4, kDim, 40, 10, strong), pairs, fx.map, kT1);
  ASSERT_TRUE(r3.ok());
  EXPECT_FLOAT_EQ(mem.running_max(), 1.0f);
  EXPECT_EQ(r3->gated_patches, 2u);
  EXPECT_NEAR(mem.instances()[1].normalized_similarity, 0.41, 1e-6);  // re-normalised
}

TEST(SemanticMemory, NothingIsStoredWhileTheRunningMaxIsNotPositive) {
  VoxelFixture fx;
  SemanticMemory mem = make_memory();
  ASSERT_TRUE(mem.set_query(unit(kDim, 0), "test-model").ok());
  const auto patches = make_patches(1, 1, kDim, 10, 10, {mix(kDim, 0, 1, 2.0)});  // cos < 0
  auto r = mem.integrate_patch_voxels(patches, pairs_for(0, fx.map, vbox({1, 1, 1}, {3, 3, 3})),
                                      fx.map, kT0);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->gated_patches, 0u);
  EXPECT_TRUE(mem.instances().empty());
  EXPECT_LT(mem.running_max(), 0.0f);
  EXPECT_EQ(mem.normalized(0.3f), 0.0f);
}

TEST(SemanticMemory, AssociationNeedsTheCosineThreshold) {
  VoxelFixture fx;
  SemanticMemory mem = make_memory();  // association_cosine 0.8
  ASSERT_TRUE(mem.set_query(unit(kDim, 0), "test-model").ok());
  const auto first = make_patches(1, 1, kDim, 10, 10, {unit(kDim, 0)});
  const VoxelBox obj = vbox({5, 5, 2}, {9, 9, 8});
  ASSERT_TRUE(mem.integrate_patch_voxels(first, pairs_for(0, fx.map, obj), fx.map, kT0).ok());
  ASSERT_EQ(mem.instances().size(), 1u);
  // Same place, cosine 0.75 < 0.8: a new instance.
  const auto far = make_patches(1, 1, kDim, 10, 10, {mix(kDim, 0, 1, std::acos(0.75))});
  auto r = mem.integrate_patch_voxels(far, pairs_for(0, fx.map, vbox({6, 6, 3}, {9, 9, 8})), fx.map,
                                      kT1);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->created, 1u);
  EXPECT_EQ(mem.instances().size(), 2u);
  // Cosine 0.85 to instance 1 and cos(acos .85 - acos .75) = 0.986 to instance 2: both pass,
  // the better one (2) takes it.
  const auto near = make_patches(1, 1, kDim, 10, 10, {mix(kDim, 0, 1, std::acos(0.85))});
  auto r2 = mem.integrate_patch_voxels(near, pairs_for(0, fx.map, vbox({6, 6, 3}, {8, 8, 7})),
                                       fx.map, kT1);
  ASSERT_TRUE(r2.ok());
  EXPECT_EQ(r2->fused, 1u);
  EXPECT_EQ(mem.instances().size(), 2u);
  EXPECT_EQ(mem.instances()[1].observations, 2u);
  EXPECT_EQ(mem.instances()[0].observations, 1u);
}

TEST(SemanticMemory, AssociationNeedsBoxContactWithinTheMargin) {
  for (int margin : {0, 1}) {
    VoxelFixture fx;
    SemanticMemoryConfig cfg = paper_faithful(SemanticMemoryConfig{});
    cfg.association_margin_voxels = margin;
    SemanticMemory mem = make_memory(cfg);
    ASSERT_TRUE(mem.set_query(unit(kDim, 0), "test-model").ok());
    const auto p = make_patches(1, 1, kDim, 10, 10, {unit(kDim, 0)});
    ASSERT_TRUE(
        mem.integrate_patch_voxels(p, pairs_for(0, fx.map, vbox({2, 2, 2}, {5, 5, 8})), fx.map, kT0)
            .ok());
    // Face-adjacent (x 6..9): touches only with the one-voxel margin.
    ASSERT_TRUE(
        mem.integrate_patch_voxels(p, pairs_for(0, fx.map, vbox({6, 2, 2}, {9, 5, 8})), fx.map, kT1)
            .ok());
    EXPECT_EQ(mem.instances().size(), margin == 0 ? 2u : 1u) << "margin " << margin;
    // Two voxels away: never.
    ASSERT_TRUE(mem.integrate_patch_voxels(p, pairs_for(0, fx.map, vbox({12, 2, 2}, {14, 5, 8})),
                                           fx.map, kT1)
                    .ok());
    EXPECT_EQ(mem.instances().size(), margin == 0 ? 3u : 2u);
  }
}

TEST(SemanticMemory, VerticalOverlapKeepsObjectsOutOfTheFloor) {
  VoxelFixture fx;
  SemanticMemory mem = make_memory();
  ASSERT_TRUE(mem.set_query(unit(kDim, 0), "test-model").ok());
  const auto p = make_patches(1, 1, kDim, 10, 10, {unit(kDim, 0)});  // identical embeddings
  // The floor: a flat slab z 0..0 over the whole map.
  ASSERT_TRUE(
      mem.integrate_patch_voxels(p, pairs_for(0, fx.map, vbox({0, 0, 0}, {39, 39, 0})), fx.map, kT0)
          .ok());
  // An object standing on it, z 0..9: overlap 1 / 10 < 0.3 -> its own instance.
  auto r = mem.integrate_patch_voxels(p, pairs_for(0, fx.map, vbox({10, 10, 0}, {13, 13, 9})),
                                      fx.map, kT1);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->created, 1u);
  ASSERT_EQ(mem.instances().size(), 2u);
  EXPECT_EQ(mem.instances()[0].box_voxels.max.z(), 0);  // the floor did not grow
  // More floor seen next to the object (z 0..0) joins the floor, not the object.
  auto r2 = mem.integrate_patch_voxels(p, pairs_for(0, fx.map, vbox({14, 10, 0}, {20, 13, 0})),
                                       fx.map, kT1);
  ASSERT_TRUE(r2.ok());
  EXPECT_EQ(r2->fused, 1u);
  EXPECT_EQ(mem.instances()[0].observations, 2u);
  EXPECT_EQ(mem.instances()[1].observations, 1u);
  // A partial view of the object (z 4..9, overlap 6 / 10) joins the object.
  ASSERT_TRUE(mem.integrate_patch_voxels(p, pairs_for(0, fx.map, vbox({10, 10, 4}, {12, 12, 9})),
                                         fx.map, kT1)
                  .ok());
  EXPECT_EQ(mem.instances()[1].observations, 2u);
  EXPECT_EQ(mem.instances().size(), 2u);
}

TEST(SemanticMemory, FusionFollowsTheEmaEquationExactly) {
  VoxelFixture fx;
  SemanticMemoryConfig cfg = paper_faithful(SemanticMemoryConfig{});
  cfg.association_cosine = 0.5;
  SemanticMemory mem = make_memory(cfg);
  ASSERT_TRUE(mem.set_query(mix(kDim, 0, 2, 0.3), "test-model").ok());
  const std::vector<float> p1 = unit(kDim, 0);
  const std::vector<float> p2 = mix(kDim, 0, 1, 0.6);  // cos 0.825 to p1
  const VoxelBox b1 = vbox({4, 4, 2}, {8, 8, 6});      // 125 voxels
  const VoxelBox b2 = vbox({7, 7, 3}, {10, 9, 7});     // overlaps b1
  ASSERT_TRUE(mem.integrate_patch_voxels(make_patches(1, 1, kDim, 10, 10, {p1}),
                                         pairs_for(0, fx.map, b1), fx.map, kT0)
                  .ok());
  ASSERT_TRUE(mem.integrate_patch_voxels(make_patches(1, 1, kDim, 10, 10, {p2}),
                                         pairs_for(0, fx.map, b2), fx.map, kT1)
                  .ok());
  ASSERT_EQ(mem.instances().size(), 1u);
  const ObjectInstance& inst = mem.instances()[0];
  const double a = 0.5 * 100.0 / (100.0 + 125.0);  // alpha for n = 125
  EXPECT_DOUBLE_EQ(fusion_alpha(cfg, 125), a);
  std::vector<double> want(kDim);
  double n2 = 0.0;
  for (size_t k = 0; k < kDim; ++k) {
    want[k] = (1 - a) * static_cast<double>(p1[k]) + a * static_cast<double>(p2[k]);
    n2 += want[k] * want[k];
  }
  for (size_t k = 0; k < kDim; ++k) EXPECT_NEAR(inst.embedding[k], want[k] / std::sqrt(n2), 1e-6);
  // Union of the voxel sets, box, centroid, stamps, counts.
  std::set<uint32_t> all;
  for (const PatchVoxel& p : concat(pairs_for(0, fx.map, b1), pairs_for(0, fx.map, b2))) {
    all.insert(p.voxel);
  }
  EXPECT_EQ(inst.voxels, std::vector<uint32_t>(all.begin(), all.end()));
  EXPECT_EQ(inst.box_voxels.min, Vector3i(4, 4, 2));
  EXPECT_EQ(inst.box_voxels.max, Vector3i(10, 9, 7));
  Vector3d c = Vector3d::Zero();
  for (uint32_t v : all) c += fx.map.center_of(fx.map.voxel_of_index(v));
  EXPECT_LT((inst.centroid_m - c / static_cast<double>(all.size())).norm(), 1e-12);
  EXPECT_EQ(inst.first_seen, kT0);
  EXPECT_EQ(inst.last_seen, kT1);
  EXPECT_EQ(inst.observations, 2u);
  EXPECT_NEAR(inst.similarity, clip::dot(inst.embedding, mem.query()), 1e-7);
}

TEST(SemanticMemory, LargeInstancesMoveLess) {
  // The same new observation moves a small instance's embedding more than a large one's.
  double moved[2];
  int i = 0;
  for (const VoxelBox& b : {vbox({4, 4, 2}, {5, 5, 3}), vbox({2, 2, 1}, {20, 20, 10})}) {
    VoxelFixture fx;
    SemanticMemory mem = make_memory();
    ASSERT_TRUE(mem.set_query(unit(kDim, 0), "test-model").ok());
    ASSERT_TRUE(mem.integrate_patch_voxels(make_patches(1, 1, kDim, 10, 10, {unit(kDim, 0)}),
                                           pairs_for(0, fx.map, b), fx.map, kT0)
                    .ok());
    ASSERT_TRUE(
        mem.integrate_patch_voxels(
               make_patches(1, 1, kDim, 10, 10, {mix(kDim, 0, 1, 0.5)}),
               pairs_for(0, fx.map, vbox(b.min, Vector3i(b.min.x() + 1, b.min.y() + 1, b.max.z()))),
               fx.map, kT1)
            .ok());
    ASSERT_EQ(mem.instances().size(), 1u);
    moved[i++] = std::acos(std::min(1.0f, mem.instances()[0].embedding[0]));
  }
  EXPECT_GT(moved[0], 2.0 * moved[1]);
  EXPECT_GT(moved[1], 0.0);
}

TEST(SemanticMemory, VoxelSetIsCappedButTheBoxKeepsGrowing) {
  VoxelFixture fx;
  SemanticMemoryConfig cfg = paper_faithful(SemanticMemoryConfig{});
  cfg.max_voxels_per_instance = 50;
  SemanticMemory mem = make_memory(cfg);
  ASSERT_TRUE(mem.set_query(unit(kDim, 0), "test-model").ok());
  const auto p = make_patches(1, 1, kDim, 10, 10, {unit(kDim, 0)});
  ASSERT_TRUE(
      mem.integrate_patch_voxels(p, pairs_for(0, fx.map, vbox({0, 0, 0}, {9, 9, 0})), fx.map, kT0)
          .ok());
  ASSERT_EQ(mem.instances()[0].voxel_count(), 50u);  // the 50 lowest indices
  EXPECT_EQ(mem.instances()[0].voxels.back(), fx.map.linear_index(Vector3i(9, 4, 0)));
  ASSERT_TRUE(
      mem.integrate_patch_voxels(p, pairs_for(0, fx.map, vbox({5, 5, 0}, {19, 9, 0})), fx.map, kT1)
          .ok());
  ASSERT_EQ(mem.instances().size(), 1u);
  EXPECT_EQ(mem.instances()[0].voxel_count(), 50u);
  EXPECT_EQ(mem.instances()[0].box_voxels.max, Vector3i(19, 9, 0));
}

TEST(SemanticMemory, SmallComponentsAreDropped) {
  VoxelFixture fx;
  SemanticMemory mem = make_memory();  // min 3 voxels
  ASSERT_TRUE(mem.set_query(unit(kDim, 0), "test-model").ok());
  const auto p = make_patches(1, 1, kDim, 10, 10, {unit(kDim, 0)});
  auto r = mem.integrate_patch_voxels(p,
                                      concat(pairs_for(0, fx.map, vbox({1, 1, 1}, {2, 1, 1})),
                                             pairs_for(0, fx.map, vbox({10, 10, 1}, {12, 10, 1}))),
                                      fx.map, kT0);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->small_components, 1u);
  EXPECT_EQ(r->components, 1u);
  ASSERT_EQ(mem.instances().size(), 1u);
  EXPECT_EQ(mem.instances()[0].voxel_count(), 3u);
}

TEST(SemanticMemory, NonOccupiedPairsAreIgnored) {
  VoxelFixture fx;
  fill(fx.map, Vector3i(0, 0, 0), Vector3i(39, 39, 19), VoxelState::kFree);
  fx.map.set_state(vbox({3, 3, 3}, {5, 5, 5}), VoxelState::kOccupied);
  SemanticMemory mem = make_memory();
  ASSERT_TRUE(mem.set_query(unit(kDim, 0), "test-model").ok());
  auto r =
      mem.integrate_patch_voxels(make_patches(1, 1, kDim, 10, 10, {unit(kDim, 0)}),
                                 pairs_for(0, fx.map, vbox({0, 0, 0}, {9, 9, 9})), fx.map, kT0);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(mem.instances().size(), 1u);
  EXPECT_EQ(mem.instances()[0].voxel_count(), 27u);
}

// ---------------------------------------------------------------- query changes

TEST(SemanticMemory, SetQueryRescoresAndRestartsTheRunningMax) {
  VoxelFixture fx;
  SemanticMemory mem = make_memory();
  ASSERT_TRUE(mem.set_query(unit(kDim, 0), "test-model").ok());
  const auto p = make_patches(1, 2, kDim, 20, 10, {unit(kDim, 0), mix(kDim, 0, 1, 0.9)});
  ASSERT_TRUE(
      mem.integrate_patch_voxels(p,
                                 concat(pairs_for(0, fx.map, vbox({1, 1, 1}, {3, 3, 3})),
                                        pairs_for(1, fx.map, vbox({20, 20, 1}, {22, 22, 3}))),
                                 fx.map, kT0)
          .ok());
  ASSERT_EQ(mem.instances().size(), 2u);
  EXPECT_FLOAT_EQ(mem.running_max(), 1.0f);
  // New query e1 (given unnormalised: stored normalised).
  std::vector<float> q = unit(kDim, 1);
  q[1] = 3.0f;
  ASSERT_TRUE(mem.set_query(q, "test-model").ok());
  EXPECT_FLOAT_EQ(mem.query()[1], 1.0f);
  EXPECT_FALSE(mem.has_running_max());
  EXPECT_EQ(mem.running_max(), 0.0f);
  EXPECT_NEAR(mem.instances()[0].similarity, 0.0, 1e-7);
  EXPECT_NEAR(mem.instances()[1].similarity, std::sin(0.9), 1e-6);
  for (const ObjectInstance& i : mem.instances()) EXPECT_EQ(i.normalized_similarity, 0.0f);
  // The next frame sets the running max anew (0.5 here): normalised = raw / 0.5, clamped.
  const auto p2 = make_patches(1, 1, kDim, 10, 10, {mix(kDim, 1, 2, std::acos(0.5))});
  ASSERT_TRUE(mem.integrate_patch_voxels(p2, {}, fx.map, kT1).ok());
  EXPECT_NEAR(mem.running_max(), 0.5, 1e-6);
  EXPECT_FLOAT_EQ(mem.instances()[1].normalized_similarity, 1.0f);  // 0.78 / 0.5 -> 1
  EXPECT_EQ(mem.instances()[0].normalized_similarity, 0.0f);
}

// ---------------------------------------------------------------- several queries

// Every field of two memories' instances, exactly.
void expect_same_instances(const SemanticMemory& a, const SemanticMemory& b) {
  ASSERT_EQ(a.instances().size(), b.instances().size());
  for (size_t k = 0; k < a.instances().size(); ++k) {
    const ObjectInstance& x = a.instances()[k];
    const ObjectInstance& y = b.instances()[k];
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.voxels, y.voxels);
    EXPECT_EQ(x.embedding, y.embedding);
    EXPECT_EQ(x.similarity, y.similarity);
    EXPECT_EQ(x.normalized_similarity, y.normalized_similarity);
    EXPECT_EQ(x.similarities, y.similarities);
    EXPECT_EQ(x.normalized_similarities, y.normalized_similarities);
    EXPECT_EQ(x.centroid_m, y.centroid_m);
  }
}

// One query, whatever its weight and however it was set, is exactly the single-query memory:
// the same instances, scores, running max, combined similarity and region embeddings.
TEST(SemanticMemoryQueries, OneWeightedQueryIsExactlyTheSingleQueryMemory) {
  TwoBoxScene s;
  SemanticMemory one = make_memory(SemanticMemoryConfig{});
  SemanticMemory weighted = make_memory(SemanticMemoryConfig{});
  const std::vector<float> q = mix(kDim, 0, 1, 0.3);
  ASSERT_TRUE(one.set_query(q, "test-model").ok());
  ASSERT_TRUE(weighted.add_query("chair", q, "test-model", 3.7).ok());
  EXPECT_EQ(weighted.relative_weight(0), 1.0f);
  std::mt19937 rng(7);
  std::normal_distribution<float> g(0.0f, 1.0f);
  auto random_unit = [&] {
    std::vector<float> v(kDim);
    for (float& x : v) x = g(rng);
    clip::l2_normalize(v);
    return v;
  };
  for (int f = 0; f < 6; ++f) {
    std::vector<std::vector<float>> per;
    for (int k = 0; k < 8; ++k)
      per.push_back(k % 3 == 0 ? mix(kDim, 0, 1, 0.1 * f) : random_unit());
    const auto patches = make_patches(2, 4, kDim, 640, 480, per);
    const auto t = common::Time::from_seconds(1.0 + f);
    auto ra = one.integrate(patches, s.frame, s.map, t);
    auto rb = weighted.integrate(patches, s.frame, s.map, t);
    ASSERT_TRUE(ra.ok() && rb.ok());
    EXPECT_EQ(ra->gated_patches, rb->gated_patches);
    EXPECT_EQ(ra->frame_max_similarity, rb->frame_max_similarity);
  }
  ASSERT_FALSE(one.instances().empty());
  EXPECT_EQ(one.running_max(), weighted.running_max());
  expect_same_instances(one, weighted);
  for (int k = 0; k < 20; ++k) {
    const std::vector<float> e = random_unit();
    EXPECT_EQ(weighted.combined(e), one.normalized(one.similarity_to_query(e)));
    EXPECT_EQ(one.combined(e), one.normalized(one.similarity_to_query(e)));
  }
  for (const Vector3d& c : {Vector3d(2, 0, 1), Vector3d(3, 1, 0.5), Vector3d(0, 0, 0)}) {
    EXPECT_EQ(one.region_embedding(c, 2.0), weighted.region_embedding(c, 2.0));
  }
  // Reweighting the only query changes nothing either.
  ASSERT_TRUE(weighted.set_weight("chair", 0.2).ok());
  expect_same_instances(one, weighted);
}

// Two queries: each has its own running max and gate (a patch like the second query makes an
// instance the first query alone would never store), the costs read max_q v_q n_q, and adding
// or removing a query leaves the other's running max alone.
TEST(SemanticMemoryQueries, EachQueryHasItsOwnRunningMaxGateAndScore) {
  VoxelFixture fx;
  SemanticMemory mem = make_memory();
  ASSERT_TRUE(mem.add_query("chair", unit(kDim, 0), "test-model", 1.0).ok());
  ASSERT_TRUE(mem.add_query("door", unit(kDim, 1), "test-model", 2.0).ok());
  EXPECT_FLOAT_EQ(mem.relative_weight(0), 0.5f);
  EXPECT_FLOAT_EQ(mem.relative_weight(1), 1.0f);
  // Patch 0: the chair (1, 0); patch 1: door-like 0.6 and nothing like a chair; patch 2: 0.2
  // like a door (below door's gate 0.3) and nothing like a chair.
  const auto patches = make_patches(
      1, 3, kDim, 30, 10,
      {unit(kDim, 0), mix(kDim, 1, 2, std::acos(0.6)), mix(kDim, 1, 2, std::acos(0.2))});
  const auto pairs = concat(concat(pairs_for(0, fx.map, vbox({2, 2, 2}, {4, 4, 4})),
                                   pairs_for(1, fx.map, vbox({12, 2, 2}, {14, 4, 4}))),
                            pairs_for(2, fx.map, vbox({22, 2, 2}, {24, 4, 4})));
  auto r = mem.integrate_patch_voxels(patches, pairs, fx.map, kT0);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->gated_patches, 2u);
  EXPECT_FLOAT_EQ(mem.running_max(0), 1.0f);
  EXPECT_NEAR(mem.running_max(1), 0.6, 1e-6);
  ASSERT_EQ(mem.instances().size(), 2u);
  const ObjectInstance& chair = mem.instances()[0];
  const ObjectInstance& door = mem.instances()[1];
  ASSERT_EQ(chair.similarities.size(), 2u);
  EXPECT_NEAR(chair.normalized_similarities[0], 1.0, 1e-6);
  EXPECT_NEAR(chair.normalized_similarities[1], 0.0, 1e-6);
  EXPECT_NEAR(door.normalized_similarities[1], 1.0, 1e-6);
  // Combined: chair max(0.5 x 1, 1 x 0) = 0.5 from query 0; door max(0.5 x 0, 1 x 1) = 1.
  EXPECT_NEAR(chair.normalized_similarity, 0.5, 1e-6);
  EXPECT_EQ(chair.best_query, 0u);
  EXPECT_NEAR(chair.similarity, 1.0, 1e-6);
  EXPECT_NEAR(door.normalized_similarity, 1.0, 1e-6);
  EXPECT_EQ(door.best_query, 1u);
  EXPECT_NEAR(door.similarity, 0.6, 1e-6);
  EXPECT_NEAR(strongest_normalized(chair), 1.0, 1e-6);  // the gates are unweighted
  // combined() on any embedding: the same formula.
  const std::vector<float> e = mix(kDim, 0, 1, 0.5);  // cos 0.878 to chair, 0.479 to door
  const float want = std::max(0.5f * std::cos(0.5f), std::min(1.0f, std::sin(0.5f) / 0.6f));
  EXPECT_NEAR(mem.combined(e), want, 1e-6);
  // A third query: the others keep their running max; it has none yet (it adds nothing).
  ASSERT_TRUE(mem.add_query("plant", unit(kDim, 3), "test-model", 2.0).ok());
  EXPECT_FLOAT_EQ(mem.running_max(0), 1.0f);
  EXPECT_NEAR(mem.running_max(1), 0.6, 1e-6);
  EXPECT_FALSE(mem.has_running_max(2));
  EXPECT_NEAR(mem.combined(e), want, 1e-6);
  EXPECT_EQ(mem.instances()[0].similarities.size(), 3u);
  // Removing the door: the chair is the highest weight left (v = 1), the door instance scores
  // by the chair query alone.
  ASSERT_TRUE(mem.remove_query("door").ok());
  ASSERT_TRUE(mem.remove_query("plant").ok());
  EXPECT_FLOAT_EQ(mem.relative_weight(0), 1.0f);
  EXPECT_NEAR(mem.instances()[0].normalized_similarity, 1.0, 1e-6);
  EXPECT_NEAR(mem.instances()[1].normalized_similarity, 0.0, 1e-6);
  EXPECT_EQ(mem.instances()[1].similarities.size(), 1u);
  // Replacing the chair's embedding (same text) restarts only its running max.
  ASSERT_TRUE(mem.add_query("chair", unit(kDim, 2), "test-model", 1.0).ok());
  EXPECT_EQ(mem.queries().size(), 1u);
  EXPECT_FALSE(mem.has_running_max(0));
}

// Save / resume: the memory comes back exactly (queries, running maxes, instances, layout),
// goes on integrating as the original does, and a truncated record changes nothing.
TEST(SemanticMemoryQueries, SavedAndLoadedTheMemoryIsTheSame) {
  TwoBoxScene s;
  SemanticMemory mem = make_memory(SemanticMemoryConfig{});
  ASSERT_TRUE(mem.add_query("chair", unit(kDim, 0), "test-model", 1.0).ok());
  ASSERT_TRUE(mem.add_query("door", unit(kDim, 1), "test-model", 2.5).ok());
  std::vector<std::vector<float>> per(8, mix(kDim, 1, 2, 0.4));  // door-like
  per[1] = per[5] = unit(kDim, 0);                               // a chair
  const auto p1 = make_patches(2, 4, kDim, 640, 480, per);
  ASSERT_TRUE(mem.integrate(p1, s.frame, s.map, kT0).ok());
  ASSERT_FALSE(mem.instances().empty());
  common::ByteWriter w;
  mem.save(w);
  SemanticMemory back = make_memory(SemanticMemoryConfig{});
  common::ByteReader r(w.data());
  ASSERT_TRUE(back.load(r).ok());
  EXPECT_TRUE(r.at_end());
  expect_same_instances(mem, back);
  ASSERT_EQ(back.queries().size(), 2u);
  EXPECT_EQ(back.queries()[1].text, "door");
  EXPECT_EQ(back.queries()[1].weight, 2.5);
  EXPECT_EQ(back.running_max(1), mem.running_max(1));
  EXPECT_EQ(back.relative_weight(0), mem.relative_weight(0));
  // Both go on the same way.
  const auto p2 = make_patches(2, 4, kDim, 640, 480, {mix(kDim, 0, 1, 0.2)});
  ASSERT_TRUE(mem.integrate(p2, s.frame, s.map, kT1).ok());
  ASSERT_TRUE(back.integrate(p2, s.frame, s.map, kT1).ok());
  expect_same_instances(mem, back);
  // Every truncation is refused and leaves the memory as it was.
  for (size_t n = 0; n < w.data().size(); n += 37) {
    SemanticMemory x = make_memory(SemanticMemoryConfig{});
    ASSERT_TRUE(x.set_query(unit(kDim, 3), "test-model").ok());
    common::ByteReader t(std::string_view(w.data()).substr(0, n));
    EXPECT_FALSE(x.load(t).ok()) << n;
    EXPECT_EQ(x.queries().size(), 1u);
    EXPECT_TRUE(x.instances().empty());
  }
}

// Asking a saved map (requery.h): the memory.bin an explorer writes is read back and ranked for
// a query the mission flew with (normalised by its running max, the mission's own numbers)
// and for a new one (normalised by the best stored instance), against a brute-force ranking.
TEST(SavedMapRequery, RanksTheStoredInstancesForAnyQuery) {
  VoxelFixture fx;
  SemanticMemory mem = make_memory();
  ASSERT_TRUE(mem.add_query("chair", unit(kDim, 0), "test-model", 1.0).ok());
  // Three separated instances: a chair, something 0.6 like dimension 1 and 0.8 like 2, and one
  // mostly along dimension 3.
  const auto patches = make_patches(
      1, 3, kDim, 30, 10, {unit(kDim, 0), mix(kDim, 1, 2, std::acos(0.6)), mix(kDim, 0, 3, 1.0)});
  const auto pairs = concat(concat(pairs_for(0, fx.map, vbox({2, 2, 2}, {4, 4, 4})),
                                   pairs_for(1, fx.map, vbox({12, 2, 2}, {14, 4, 4}))),
                            pairs_for(2, fx.map, vbox({22, 2, 2}, {24, 4, 4})));
  // The chair's gate (0.5 x 1) keeps patch 1 out; a second query lets it in.
  ASSERT_TRUE(mem.add_query("door", unit(kDim, 1), "test-model", 1.0).ok());
  ASSERT_TRUE(mem.integrate_patch_voxels(patches, pairs, fx.map, kT0).ok());
  ASSERT_EQ(mem.instances().size(), 3u);
  const auto dir = std::filesystem::temp_directory_path() / "sage-requery-test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  common::ByteWriter w;
  mem.save(w);
  const std::string file = common::frame_file("SAGEMEM", 1, w.data());
  ASSERT_TRUE(common::write_file_atomically((dir / "memory.bin").string(), file).ok());

  auto back = load_saved_memory(dir.string());
  ASSERT_TRUE(back.ok()) << back.error().message;
  expect_same_instances(mem, *back);
  // A query of the mission: its running max, the instance's own similarity.
  auto chair = rank_instances(*back, {"test-model", "chair", unit(kDim, 0)});
  ASSERT_TRUE(chair.ok()) << chair.error().message;
  EXPECT_EQ(chair->normalization, Normalization::kMissionRunningMax);
  EXPECT_FLOAT_EQ(chair->reference, back->running_max(0));
  ASSERT_EQ(chair->ranked.size(), 3u);
  EXPECT_EQ(chair->ranked[0].instance->id, mem.instances()[0].id);
  for (const auto& r : chair->ranked) {
    EXPECT_NEAR(r.similarity, r.instance->similarities[0], 1e-6);
    EXPECT_NEAR(r.normalized_similarity, r.instance->normalized_similarities[0], 1e-6);
  }
  // A new query (not scaled to unit length: the ranking normalises it), against brute force.
  std::vector<float> plant = mix(kDim, 3, 2, 0.3);
  for (float& x : plant) x *= 3.0f;
  auto pr = rank_instances(*back, {"test-model", "plant", plant});
  ASSERT_TRUE(pr.ok()) << pr.error().message;
  EXPECT_EQ(pr->normalization, Normalization::kBestInstance);
  const std::vector<float> pu = mix(kDim, 3, 2, 0.3);
  std::vector<std::pair<float, uint64_t>> brute;
  for (const auto& i : back->instances()) {
    float d = 0.0f;
    for (uint32_t k = 0; k < kDim; ++k) d += i.embedding[k] * pu[k];
    brute.emplace_back(-d, i.id);
  }
  std::sort(brute.begin(), brute.end());
  ASSERT_EQ(pr->ranked.size(), brute.size());
  for (size_t k = 0; k < brute.size(); ++k) {
    EXPECT_EQ(pr->ranked[k].instance->id, brute[k].second) << k;
    EXPECT_NEAR(pr->ranked[k].similarity, -brute[k].first, 1e-6);
    EXPECT_NEAR(pr->ranked[k].normalized_similarity, -brute[k].first / -brute[0].first, 1e-6);
  }
  EXPECT_EQ(pr->ranked[0].instance->id, mem.instances()[2].id) << "the instance along dim 3";
  EXPECT_FLOAT_EQ(pr->ranked[0].normalized_similarity, 1.0f);
  // A query that matches nothing (every similarity <= 0): no reference, values 0.
  std::vector<float> none(kDim, 0.0f);
  none[4] = -1.0f;
  auto nr = rank_instances(*back, {"test-model", "nothing", none});
  ASSERT_TRUE(nr.ok());
  EXPECT_EQ(nr->normalization, Normalization::kNone);
  for (const auto& r : nr->ranked) EXPECT_EQ(r.normalized_similarity, 0.0f);
  std::filesystem::remove_all(dir);
}

TEST(SavedMapRequery, BadFilesAndForeignQueriesAreRefused) {
  VoxelFixture fx;
  SemanticMemory mem = make_memory();
  ASSERT_TRUE(mem.set_query(unit(kDim, 0), "test-model").ok());
  const auto patches = make_patches(1, 1, kDim, 10, 10, {unit(kDim, 0)});
  ASSERT_TRUE(mem.integrate_patch_voxels(patches, pairs_for(0, fx.map, vbox({2, 2, 2}, {4, 4, 4})),
                                         fx.map, kT0)
                  .ok());
  const auto dir = std::filesystem::temp_directory_path() / "sage-requery-bad-test";
  std::filesystem::remove_all(dir);
  auto missing = load_saved_memory(dir.string());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("no such directory"), std::string::npos);
  std::filesystem::create_directories(dir);
  auto empty = load_saved_memory(dir.string());
  ASSERT_FALSE(empty.ok());
  EXPECT_NE(empty.error().message.find("without semantics"), std::string::npos)
      << empty.error().message;
  common::ByteWriter w;
  mem.save(w);
  const std::string good = common::frame_file("SAGEMEM", 1, w.data());
  const std::string path = (dir / "memory.bin").string();
  // Truncated anywhere, another kind of file, one flipped byte: refused, naming the file.
  for (const std::string& bad : {good.substr(0, good.size() / 2), good.substr(0, 9),
                                 common::frame_file("SAGEMAP", 1, w.data()),
                                 std::string(good).replace(good.size() - 20, 1, "\x7f")}) {
    ASSERT_TRUE(common::write_file_atomically(path, bad).ok());
    auto r = load_saved_memory(dir.string());
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("memory.bin"), std::string::npos) << r.error().message;
  }
  ASSERT_TRUE(common::write_file_atomically(path, good).ok());
  auto m = load_saved_memory(dir.string());
  ASSERT_TRUE(m.ok()) << m.error().message;
  auto other_model = rank_instances(*m, {"ViT-B/32@openai", "tv", unit(kDim, 1)});
  ASSERT_FALSE(other_model.ok());
  EXPECT_NE(other_model.error().message.find("not comparable"), std::string::npos);
  EXPECT_FALSE(rank_instances(*m, {"test-model", "tv", unit(kDim + 1, 1)}).ok());
  std::vector<float> nan = unit(kDim, 1);
  nan[0] = std::nanf("");
  EXPECT_FALSE(rank_instances(*m, {"test-model", "tv", nan}).ok());
  EXPECT_FALSE(rank_instances(*m, {"test-model", "tv", std::vector<float>(kDim, 0.0f)}).ok());
  EXPECT_FALSE(rank_instances(*m, {"test-model", "tv", {}}).ok());
  std::filesystem::remove_all(dir);
}

TEST(SemanticMemoryQueries, BadQueriesAreRefusedAndChangeNothing) {
  SemanticMemory mem = make_memory();
  ASSERT_TRUE(mem.add_query("chair", unit(kDim, 0), "test-model").ok());
  EXPECT_FALSE(mem.add_query("door", unit(kDim, 1), "test-model", 0.0).ok());
  EXPECT_FALSE(mem.add_query("door", unit(kDim, 1), "test-model", -1.0).ok());
  EXPECT_FALSE(mem.add_query("door", unit(kDim, 1), "test-model", std::nan("")).ok());
  EXPECT_FALSE(mem.add_query("door", std::vector<float>(kDim, 0.0f), "test-model").ok());
  EXPECT_FALSE(mem.add_query("door", unit(kDim, 1), "another-model").ok());
  EXPECT_FALSE(mem.add_query("door", unit(kDim + 1, 1), "test-model").ok());
  EXPECT_FALSE(mem.remove_query("door").ok());
  EXPECT_FALSE(mem.set_weight("door", 2.0).ok());
  EXPECT_FALSE(mem.set_weight("chair", 0.0).ok());
  EXPECT_EQ(mem.queries().size(), 1u);
  for (size_t k = 1; k < SemanticMemory::kMaxQueries; ++k) {
    ASSERT_TRUE(mem.add_query("q" + std::to_string(k), unit(kDim, k % kDim), "test-model").ok());
  }
  EXPECT_FALSE(mem.add_query("one too many", unit(kDim, 1), "test-model").ok());
  EXPECT_TRUE(mem.add_query("q3", unit(kDim, 2), "test-model").ok()) << "replacing is not adding";
  EXPECT_EQ(mem.queries().size(), SemanticMemory::kMaxQueries);
  EXPECT_EQ(mem.query_index("q3"), std::optional<size_t>(3));
}

// ---------------------------------------------------------------- region embedding, footprint

TEST(SemanticMemory, RegionEmbeddingIsTheDistanceWeightedMean) {
  VoxelFixture fx;
  SemanticMemory mem = make_memory();
  EXPECT_TRUE(mem.region_embedding(Vector3d(1, 1, 1), 5.0).empty());  // no query: dim 0
  ASSERT_TRUE(mem.set_query(unit(kDim, 0), "test-model").ok());
  EXPECT_EQ(mem.region_embedding(Vector3d(1, 1, 1), 5.0), std::vector<float>(kDim, 0.0f));
  const auto p =
      make_patches(1, 3, kDim, 30, 10, {unit(kDim, 0), mix(kDim, 0, 1, 0.7), mix(kDim, 2, 3, 0.2)});
  ASSERT_TRUE(
      mem.integrate_patch_voxels(p,
                                 concat(concat(pairs_for(0, fx.map, vbox({2, 2, 2}, {3, 3, 3})),
                                               pairs_for(1, fx.map, vbox({10, 2, 2}, {11, 3, 3}))),
                                        pairs_for(2, fx.map, vbox({30, 30, 10}, {31, 31, 11}))),
                                 fx.map, kT0)
          .ok());
  // p[2] has similarity cos(pi/2) = 0 < 0.5: gated out. Two instances at (0.3, 0.3, 0.3)
  // and (1.1, 0.3, 0.3).
  ASSERT_EQ(mem.instances().size(), 2u);
  const Vector3d c(0.5, 0.6, 0.3);
  const double d0 = (Vector3d(0.3, 0.3, 0.3) - c).norm();
  const double d1 = (Vector3d(1.1, 0.3, 0.3) - c).norm();
  EXPECT_LT((mem.instances()[0].centroid_m - Vector3d(0.3, 0.3, 0.3)).norm(), 1e-9);
  const double w0 = 1.0 / (d0 + 0.1);
  const double w1 = 1.0 / (d1 + 0.1);
  const double v0 = (w0 * 1.0 + w1 * std::cos(0.7)) / (w0 + w1);
  const double v1 = (w1 * std::sin(0.7)) / (w0 + w1);
  const std::vector<float> e = mem.region_embedding(c, 2.0);
  ASSERT_EQ(e.size(), kDim);
  EXPECT_NEAR(e[0], v0 / std::hypot(v0, v1), 1e-6);
  EXPECT_NEAR(e[1], v1 / std::hypot(v0, v1), 1e-6);
  const auto ref = testing::reference_region_embedding(mem.instances(), c, 2.0, 0.1, kDim);
  for (size_t k = 0; k < kDim; ++k) EXPECT_NEAR(e[k], ref[k], 1e-6);
  // Radius between the two distances: only the nearer instance.
  const std::vector<float> e0 = mem.region_embedding(c, (d0 + d1) / 2);
  EXPECT_NEAR(e0[0], 1.0, 1e-6);
  // Nothing within r, a negative or NaN radius: zero.
  EXPECT_EQ(mem.region_embedding(Vector3d(3.5, 3.5, 1.5), 1.0), std::vector<float>(kDim, 0.0f));
  EXPECT_EQ(mem.region_embedding(c, -1.0), std::vector<float>(kDim, 0.0f));
  EXPECT_EQ(mem.region_embedding(c, std::nan("")), std::vector<float>(kDim, 0.0f));
  EXPECT_NEAR(mem.similarity_to_query(e), e[0], 1e-7);
  EXPECT_EQ(mem.similarity_to_query(std::vector<float>(3, 1.0f)), 0.0f);
}

TEST(SemanticMemory, RegionEmbeddingMatchesTheReferenceOnRandomMemories) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  VoxelFixture fx;
  SemanticMemoryConfig cfg = paper_faithful(SemanticMemoryConfig{});
  cfg.association_cosine = 1.0;  // no fusion: one instance per component
  cfg.min_component_voxels = 1;
  SemanticMemory mem = make_memory(cfg);
  ASSERT_TRUE(mem.set_query(unit(kDim, 0), "test-model").ok());
  for (int f = 0; f < 30; ++f) {
    std::vector<float> e(kDim);
    for (float& x : e) x = static_cast<float>(u01(rng) - 0.2);
    e[0] = 2.0f;  // passes the gate
    clip::l2_normalize(e);
    const Vector3i v(static_cast<int>(rng() % 40), static_cast<int>(rng() % 40),
                     static_cast<int>(rng() % 20));
    ASSERT_TRUE(mem.integrate_patch_voxels(make_patches(1, 1, kDim, 4, 4, {e}),
                                           pairs_for(0, fx.map, vbox(v, v)), fx.map, kT0)
                    .ok());
  }
  EXPECT_GE(mem.instances().size(), 25u);
  for (int q = 0; q < 50; ++q) {
    const Vector3d c(4 * u01(rng), 4 * u01(rng), 2 * u01(rng));
    const double r = 2.0 * u01(rng);
    const auto got = mem.region_embedding(c, r);
    const auto want = testing::reference_region_embedding(mem.instances(), c, r, 0.1, kDim);
    for (size_t k = 0; k < kDim; ++k) EXPECT_NEAR(got[k], want[k], 1e-6);
  }
}

TEST(SemanticMemory, EmbeddingsNearASegment) {
  VoxelFixture fx;
  SemanticMemoryConfig cfg = paper_faithful(SemanticMemoryConfig{});
  cfg.min_component_voxels = 1;
  SemanticMemory mem = make_memory(cfg);
  ASSERT_TRUE(mem.set_query(unit(kDim, 0), "test-model").ok());
  const auto p =
      make_patches(1, 3, kDim, 30, 10, {unit(kDim, 0), mix(kDim, 0, 1, 0.3), mix(kDim, 0, 2, 0.3)});
  // Single voxels at x = 0.55, 2.05, 3.55 (y 1.05, z 0.55; instance 3 at y 2.05).
  ASSERT_TRUE(mem.integrate_patch_voxels(
                     p,
                     concat(concat(pairs_for(0, fx.map, vbox({5, 10, 5}, {5, 10, 5})),
                                   pairs_for(1, fx.map, vbox({20, 10, 5}, {20, 10, 5}))),
                            pairs_for(2, fx.map, vbox({35, 20, 5}, {35, 20, 5}))),
                     fx.map, kT0)
                  .ok());
  ASSERT_EQ(mem.instances().size(), 3u);
  // Segment y = 1.05 from x 0 to 3: instances 1 and 2 on it, 3 is 1 m off (beyond its end
  // along x too: distance to (3, 1.05) = hypot(0.55, 1.0)).
  const auto near =
      mem.embeddings_near_segment(Vector3d(0, 1.05, 0.55), Vector3d(3, 1.05, 0.55), 0.5);
  ASSERT_EQ(near.size(), 2u);
  EXPECT_EQ(near[0].data(), mem.instances()[0].embedding.data());
  EXPECT_EQ(near[1].data(), mem.instances()[1].embedding.data());
  EXPECT_EQ(
      mem.embeddings_near_segment(Vector3d(0, 1.05, 0.55), Vector3d(3, 1.05, 0.55), 1.15).size(),
      3u);
  EXPECT_EQ(
      mem.embeddings_near_segment(Vector3d(0, 1.05, 0.55), Vector3d(3, 1.05, 0.55), 1.1).size(),
      2u);
  // A point segment; NaN and negative radii.
  EXPECT_EQ(mem.embeddings_near_segment(Vector3d(2, 1, 0.5), Vector3d(2, 1, 0.5), 0.1).size(), 1u);
  EXPECT_TRUE(mem.embeddings_near_segment(Vector3d(2, 1, 0.5), Vector3d(2, 1, 0.5), -1.0).empty());
  EXPECT_TRUE(mem.embeddings_near_segment(Vector3d(std::nan(""), 1, 0.5), Vector3d(2, 1, 0.5), 1.0)
                  .empty());
}

TEST(SemanticMemory, FootprintCountsRecordsEmbeddingsAndVoxelSets) {
  TwoBoxScene s;
  SemanticMemory mem = make_memory();
  ASSERT_TRUE(mem.set_query(unit(kDim, 0), "test-model").ok());
  EXPECT_EQ(mem.footprint_bytes(), 0u);
  ASSERT_TRUE(
      mem.integrate(make_patches(2, 4, kDim, 640, 480, {unit(kDim, 0)}), s.frame, s.map, kT0).ok());
  size_t want = mem.instances().capacity() * sizeof(ObjectInstance);
  size_t voxels = 0;
  for (const ObjectInstance& i : mem.instances()) {
    want += i.embedding.capacity() * 4 + i.voxels.capacity() * 4 +
            (i.similarities.capacity() + i.normalized_similarities.capacity()) * 4;
    voxels += i.voxel_count();
  }
  EXPECT_EQ(mem.footprint_bytes(), want);
  EXPECT_GE(mem.footprint_bytes(), voxels * 4 + mem.instances().size() * kDim * 4);
  // The dense alternative: every map voxel x 512 floats.
  EXPECT_EQ(SemanticMemory::dense_field_bytes(s.map, 512), s.map.voxel_count() * 512u * 4u);
  EXPECT_LT(mem.footprint_bytes() * 1000, SemanticMemory::dense_field_bytes(s.map, 512));
}

// ---------------------------------------------------------------- errors, determinism

TEST(SemanticMemory, BadInputIsRejectedAndLeavesTheMemoryUnchanged) {
  TwoBoxScene s;
  SemanticMemory mem = make_memory();
  const auto patches = make_patches(2, 4, kDim, 640, 480, {unit(kDim, 0)});
  EXPECT_FALSE(mem.integrate(patches, s.frame, s.map, kT0).ok());  // no query yet
  EXPECT_FALSE(mem.set_query({}, "test-model").ok());
  EXPECT_FALSE(mem.set_query(std::vector<float>(kDim, 0.0f), "test-model").ok());
  EXPECT_FALSE(mem.set_query(unit(kDim, 0), "").ok());
  std::vector<float> nanq = unit(kDim, 0);
  nanq[2] = std::nanf("");
  EXPECT_FALSE(mem.set_query(nanq, "test-model").ok());
  ASSERT_TRUE(mem.set_query(mix(kDim, 0, 1, 0.5), "test-model").ok());
  ASSERT_TRUE(mem.integrate(patches, s.frame, s.map, kT0).ok());
  const size_t n = mem.instances().size();
  const float rmax = mem.running_max();
  const std::vector<float> e0 = mem.instances()[0].embedding;
  // Every rejected frame has a better patch, so a partial commit would raise the max.
  const auto better = make_patches(2, 4, kDim, 640, 480, {mix(kDim, 0, 1, 0.2)});
  auto expect_rejected = [&](const clip::PatchEmbeddings& p, const DepthFrame& f, const VoxelMap& m,
                             const char* what) {
    auto r = mem.integrate(p, f, m, kT1);
    EXPECT_FALSE(r.ok()) << what;
    if (!r.ok()) {
      EXPECT_FALSE(r.error().message.empty());
    }
    EXPECT_EQ(mem.instances().size(), n) << what;
    EXPECT_EQ(mem.running_max(), rmax) << what;
    EXPECT_EQ(mem.instances()[0].embedding, e0) << what;
    EXPECT_EQ(mem.instances()[0].last_seen, kT0) << what;
  };
  DepthFrame f = s.frame;
  f.T_world_depth.translation().x() = std::nan("");
  expect_rejected(better, f, s.map, "NaN pose");
  f = s.frame;
  f.T_world_depth.linear() *= 2.0;
  expect_rejected(better, f, s.map, "non-rigid pose");
  f = s.frame;
  f.T_color_depth.matrix()(0, 3) = std::numeric_limits<double>::infinity();
  expect_rejected(better, f, s.map, "infinite extrinsics");
  f = s.frame;
  f.depth_K = intrinsics(80, 60, 40.0);
  expect_rejected(better, f, s.map, "depth / intrinsics size mismatch");
  f = s.frame;
  f.depth_K.fx = 0.0;
  expect_rejected(better, f, s.map, "invalid intrinsics");
  f = s.frame;
  f.color_K = intrinsics(320, 240, 160.0);  // != the patches' 640 x 480
  expect_rejected(better, f, s.map, "colour intrinsics / patch image mismatch");
  f = s.frame;
  f.depth = common::Image{};
  expect_rejected(better, f, s.map, "empty depth image");
  f.depth = common::Image::create(640, 480, common::Encoding::kMono8);
  expect_rejected(better, f, s.map, "8-bit depth");
  clip::PatchEmbeddings off = better;
  off.crop.x = 100.0f;  // crop beyond the image
  expect_rejected(off, s.frame, s.map, "crop outside the image");
  expect_rejected(make_patches(2, 4, kDim, 640, 480, {mix(kDim, 0, 1, 0.2)}, "other-model"),
                  s.frame, s.map, "model mismatch");
  expect_rejected(make_patches(2, 4, kDim + 1, 640, 480, {unit(kDim + 1, 0)}), s.frame, s.map,
                  "dim mismatch");
  clip::PatchEmbeddings bad = better;
  bad.patches.pop_back();
  expect_rejected(bad, s.frame, s.map, "short patch buffer");
  bad = better;
  bad.patches[3] = 5.0f;
  expect_rejected(bad, s.frame, s.map, "non-unit patch");
  const VoxelMap other = make_map(Vector3d(0, -3, 0), Vector3d(6, 3, 2));
  expect_rejected(better, s.frame, other, "map of another layout");
  // integrate_patch_voxels: out-of-range pairs.
  EXPECT_FALSE(
      mem.integrate_patch_voxels(better, std::vector<PatchVoxel>{{8, 0}}, s.map, kT1).ok());
  EXPECT_FALSE(mem.integrate_patch_voxels(
                      better,
                      std::vector<PatchVoxel>{{0, static_cast<uint32_t>(s.map.voxel_count())}},
                      s.map, kT1)
                   .ok());
  EXPECT_EQ(mem.running_max(), rmax);
  // Another model's query while instances exist; then clear() allows it.
  EXPECT_FALSE(mem.set_query(unit(kDim, 0), "other-model").ok());
  EXPECT_FALSE(mem.set_query(unit(kDim + 2, 0), "test-model").ok());
  EXPECT_EQ(mem.model_id(), "test-model");
  mem.clear();
  EXPECT_TRUE(mem.instances().empty());
  EXPECT_TRUE(mem.set_query(unit(kDim + 2, 0), "other-model").ok());
  EXPECT_EQ(mem.dim(), kDim + 2);
}

TEST(SemanticMemory, DeterministicAcrossRuns) {
  auto run = [] {
    TwoBoxScene s;
    SemanticMemory mem = make_memory();
    EXPECT_TRUE(mem.set_query(unit(kDim, 0), "test-model").ok());
    std::mt19937 rng(5);
    std::normal_distribution<double> g(0.0, 1.0);
    for (int f = 0; f < 5; ++f) {
      std::vector<std::vector<float>> emb(12, std::vector<float>(kDim));
      for (auto& e : emb) {
        for (float& x : e) x = static_cast<float>(g(rng));
        e[0] = 2.0f;
        clip::l2_normalize(e);
      }
      EXPECT_TRUE(mem.integrate(make_patches(3, 4, kDim, 640, 480, emb), s.frame, s.map,
                                common::Time::from_seconds(f))
                      .ok());
    }
    return mem;
  };
  const SemanticMemory a = run();
  const SemanticMemory b = run();
  ASSERT_EQ(a.instances().size(), b.instances().size());
  ASSERT_GE(a.instances().size(), 2u);
  for (size_t i = 0; i < a.instances().size(); ++i) {
    EXPECT_EQ(a.instances()[i].embedding, b.instances()[i].embedding);
    EXPECT_EQ(a.instances()[i].voxels, b.instances()[i].voxels);
    EXPECT_EQ(a.instances()[i].observations, b.instances()[i].observations);
  }
  EXPECT_EQ(a.running_max(), b.running_max());
  EXPECT_NE(a.find(1), nullptr);
  EXPECT_EQ(a.find(999), nullptr);
}

// Beyond the paper: only the largest component of a patch takes its embedding.
TEST(SemanticMemory, LargestComponentOnlyLeavesTheMinorSurfacesOut) {
  VoxelFixture fx;
  SemanticMemoryConfig cfg = paper_faithful(SemanticMemoryConfig{});
  cfg.largest_component_only = true;
  SemanticMemory mem = make_memory(cfg);
  ASSERT_TRUE(mem.set_query(unit(kDim, 0), "test-model").ok());
  const auto p = make_patches(1, 1, kDim, 30, 10, {unit(kDim, 0)});
  // One patch over a 3x3x3 block (27 voxels) and a separate 2x2x2 one (8 voxels).
  const auto pairs = concat(pairs_for(0, fx.map, vbox({2, 2, 2}, {4, 4, 4})),
                            pairs_for(0, fx.map, vbox({20, 20, 2}, {21, 21, 3})));
  auto r = mem.integrate_patch_voxels(p, pairs, fx.map, kT0);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->components, 1u);
  EXPECT_EQ(r->minor_components, 1u);
  ASSERT_EQ(mem.instances().size(), 1u);
  EXPECT_EQ(mem.instances()[0].voxel_count(), 27u);
  // The paper's rule: both.
  SemanticMemory paper = make_memory(paper_faithful(SemanticMemoryConfig{}));
  ASSERT_TRUE(paper.set_query(unit(kDim, 0), "test-model").ok());
  ASSERT_TRUE(paper.integrate_patch_voxels(p, pairs, fx.map, kT0).ok());
  EXPECT_EQ(paper.instances().size(), 2u);
}

// Beyond the paper: instances below the current gate no longer pool into e_R (early junk
// created while the running max was low stops steering).
TEST(SemanticMemory, RegionGateLeavesInstancesBelowTheCurrentGateOut) {
  VoxelFixture fx;
  SemanticMemoryConfig cfg = paper_faithful(SemanticMemoryConfig{});
  cfg.region_gate_fraction = 0.5;
  SemanticMemory mem = make_memory(cfg);
  ASSERT_TRUE(mem.set_query(unit(kDim, 0), "test-model").ok());
  // Frame 1: a weak patch (cos 0.4 is the max: passes); frame 2: a strong one (cos 1.0) on
  // another box. The first instance (0.4) is now below half the running max (0.5).
  const auto weak = make_patches(1, 1, kDim, 30, 10, {mix(kDim, 0, 1, std::acos(0.4))});
  ASSERT_TRUE(mem.integrate_patch_voxels(weak, pairs_for(0, fx.map, vbox({2, 2, 2}, {3, 3, 3})),
                                         fx.map, kT0)
                  .ok());
  const auto strong = make_patches(1, 1, kDim, 30, 10, {unit(kDim, 0)});
  ASSERT_TRUE(mem.integrate_patch_voxels(strong, pairs_for(0, fx.map, vbox({10, 2, 2}, {11, 3, 3})),
                                         fx.map, kT0)
                  .ok());
  ASSERT_EQ(mem.instances().size(), 2u);
  const Vector3d c(0.3, 0.3, 0.3);  // at the weak instance
  const std::vector<float> e = mem.region_embedding(c, 5.0);
  EXPECT_NEAR(e[0], 1.0, 1e-6);  // only the strong one
  EXPECT_EQ(mem.embeddings_near_segment(c, c, 0.5).size(), 0u);
  SemanticMemory paper =
      make_memory(paper_faithful(SemanticMemoryConfig{}));  // region_gate_fraction 0: both pool
  ASSERT_TRUE(paper.set_query(unit(kDim, 0), "test-model").ok());
  ASSERT_TRUE(paper
                  .integrate_patch_voxels(weak, pairs_for(0, fx.map, vbox({2, 2, 2}, {3, 3, 3})),
                                          fx.map, kT0)
                  .ok());
  ASSERT_TRUE(paper
                  .integrate_patch_voxels(
                      strong, pairs_for(0, fx.map, vbox({10, 2, 2}, {11, 3, 3})), fx.map, kT0)
                  .ok());
  EXPECT_LT(paper.region_embedding(c, 5.0)[0], 0.99f);
  EXPECT_EQ(paper.embeddings_near_segment(c, c, 0.5).size(), 1u);
}

}  // namespace
}  // namespace sage::semantics