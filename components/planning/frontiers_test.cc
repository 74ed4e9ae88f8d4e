#include "components/planning/frontiers.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "components/common/config.h"
#include "components/common/frames.h"
#include "components/mapping/testing/reference_voxel_map.h"
#include "components/planning/testing/reference_frontiers.h"

namespace sage::planning {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;
using Eigen::Vector3i;
using mapping::VoxelBox;
using mapping::VoxelMap;
using mapping::VoxelMapConfig;
using mapping::VoxelState;

VoxelBox vbox(int i0, int j0, int k0, int i1, int j1, int k1) {
  VoxelBox b;
  b.min = Vector3i(i0, j0, k0);
  b.max = Vector3i(i1, j1, k1);
  return b;
}

VoxelMap make_map(const Vector3d& lo, const Vector3d& hi, double res = 0.1) {
  VoxelMapConfig cfg;
  cfg.resolution_m = res;
  cfg.box_min_m = lo;
  cfg.box_max_m = hi;
  auto r = VoxelMap::create(cfg);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return std::move(r).value();
}

FrontierMap make_fm(const VoxelMap& map, const FrontierConfig& cfg = FrontierConfig{}) {
  auto r = FrontierMap::create(cfg, map);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return std::move(r).value();
}

// ESDF, then a frontier update with the map's accumulated box (then cleared).
FrontierUpdateReport step(VoxelMap& map, FrontierMap& fm) {
  map.update_esdf();
  auto r = fm.update(map, map.accumulated_update_box());
  map.clear_accumulated_update_box();
  EXPECT_TRUE(r.ok()) << r.error().message;
  return r.ok() ? r.value() : FrontierUpdateReport{};
}

bool near(const Vector3d& a, const Vector3d& b, double tol = 1e-9) {
  return (a - b).cwiseAbs().maxCoeff() <= tol;
}

// ---------------------------------------------------------------- hand-built scenes

// Box [0,5]x[0,2]x[0,2] m at 0.1 m (50 x 20 x 20). Everything OCCUPIED, a FREE corridor
// i in [0, i_end], j in [3, 17], k in [2, 16] and UNKNOWN for i > i_end.
VoxelMap corridor_map(int i_end) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(5, 2, 2));
  map.set_state(vbox(0, 0, 0, 49, 19, 19), VoxelState::kOccupied);
  map.set_state(vbox(0, 3, 2, i_end, 17, 16), VoxelState::kFree);
  map.set_state(vbox(i_end + 1, 0, 0, 49, 19, 19), VoxelState::kUnknown);
  return map;
}

// Extends the corridor of corridor_map() over i in [i0, i1], j in [j0, j1] (walls, floor and
// ceiling of that part become OCCUPIED, the rest of the unknown part stays UNKNOWN).
void open_corridor(VoxelMap& map, int i0, int i1, int j0, int j1) {
  map.set_state(vbox(i0, j0, 0, i1, j1, 1), VoxelState::kOccupied);
  map.set_state(vbox(i0, j0, 17, i1, j1, 19), VoxelState::kOccupied);
  if (j0 == 3) map.set_state(vbox(i0, 0, 0, i1, 2, 19), VoxelState::kOccupied);
  if (j1 == 17) map.set_state(vbox(i0, 18, 0, i1, 19, 19), VoxelState::kOccupied);
  map.set_state(vbox(i0, j0, 2, i1, j1, 16), VoxelState::kFree);
}

TEST(FrontierConfigTest, DefaultsValidateAndBadValuesAreRejected) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(1, 1, 1));
  EXPECT_TRUE(FrontierMap::create(FrontierConfig{}, map).ok());
  FrontierConfig c;
  c.viewpoint_radii_m.clear();
  EXPECT_FALSE(FrontierMap::create(c, map).ok());
  c = FrontierConfig{};
  c.camera_hfov_deg = 180.0;
  EXPECT_FALSE(FrontierMap::create(c, map).ok());
  c = FrontierConfig{};
  c.cluster_size_xy_m = std::nan("");
  EXPECT_FALSE(FrontierMap::create(c, map).ok());
  c = FrontierConfig{};
  c.obstacle_clearance_m = 3.0;  // the map's ESDF saturates at 2 m
  auto r = FrontierMap::create(c, map);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("esdf_max_distance_m"), std::string::npos);

  auto loaded = common::load_config_from_string<FrontierConfig>(
      "cluster_min_voxels: 50\nlayer_boundaries_m: [1.0, 2.0]\n");
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  EXPECT_EQ(loaded->cluster_min_voxels, 50);
  EXPECT_EQ(loaded->layer_boundaries_m.size(), 2u);
  EXPECT_FALSE(common::load_config_from_string<FrontierConfig>("cluster_min: 50\n").ok());
}

TEST(FrontierMapTest, RejectsOtherLayoutAndStaleEsdf) {
  VoxelMap map = corridor_map(29);
  FrontierMap fm = make_fm(map);
  auto stale = fm.update(map, map.accumulated_update_box());
  ASSERT_FALSE(stale.ok());
  EXPECT_NE(stale.error().message.find("update_esdf"), std::string::npos);
  map.update_esdf();
  VoxelMap other = make_map(Vector3d(0, 0, 0), Vector3d(4, 2, 2));
  EXPECT_FALSE(fm.update(other, vbox(0, 0, 0, 1, 1, 1)).ok());
  EXPECT_EQ(fm.frontiers().size(), 0u);
  // Empty box: nothing happens but the counter.
  auto r = fm.update(map, VoxelBox{});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->scanned_voxels, 0);
  EXPECT_EQ(fm.frontier_voxel_count(), 0);
  // A box partly outside the grid is clipped.
  VoxelBox big = vbox(-100, -100, -100, 1000, 1000, 1000);
  r = fm.update(map, big);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->scanned_voxels, 50 * 20 * 20);
  EXPECT_EQ(fm.frontiers().size(), 1u);
}

// (a) corridor with an open end: one frontier, the 15 x 15 voxels of the last free slice.
TEST(FrontierMapTest, CorridorHasOneFrontierAtTheOpenEnd) {
  VoxelMap map = corridor_map(29);
  FrontierMap fm = make_fm(map);
  const FrontierUpdateReport rep = step(map, fm);
  ASSERT_EQ(fm.frontiers().size(), 1u);
  EXPECT_TRUE(fm.tiny().empty());
  const Frontier& f = *fm.frontiers()[0];
  EXPECT_EQ(f.id, 1);
  EXPECT_EQ(f.voxel_count(), 225u);
  EXPECT_EQ(fm.frontier_voxel_count(), 225);
  // Centres: x = 2.95, y = 0.35 .. 1.75 (mean 1.05), z = 0.25 .. 1.65 (mean 0.95).
  EXPECT_TRUE(near(f.mean_m, Vector3d(2.95, 1.05, 0.95))) << f.mean_m.transpose();
  EXPECT_EQ(f.box.min, Vector3i(29, 3, 2));
  EXPECT_EQ(f.box.max, Vector3i(29, 17, 16));
  EXPECT_TRUE(near(f.box_m.min, Vector3d(2.9, 0.3, 0.2)));
  EXPECT_TRUE(near(f.box_m.max, Vector3d(3.0, 1.8, 1.7)));
  // 3-voxel leaves: 5 in y (j/3 = 1..5) x 6 in z (k/3 = 0..5).
  EXPECT_EQ(f.downsampled_m.size(), 30u);
  for (const Vector3i& v : f.voxels) EXPECT_EQ(v.x(), 29);
  EXPECT_EQ(fm.owner(Vector3i(29, 10, 10)), f.id);
  EXPECT_EQ(fm.owner(Vector3i(28, 10, 10)), kNoFrontier);
  EXPECT_EQ(fm.owner(Vector3i(-1, 10, 10)), kNoFrontier);
  EXPECT_EQ(fm.find(f.id), &f);
  EXPECT_EQ(fm.find(99), nullptr);
  EXPECT_EQ(rep.added, std::vector<FrontierId>{1});
  EXPECT_TRUE(rep.removed.empty());
  EXPECT_EQ(f.first_update, 1u);
  EXPECT_EQ(f.last_changed_update, 1u);
  EXPECT_DOUBLE_EQ(f.changed_fraction, 1.0);

  // (f) viewpoints: only the candidates straight behind the mean (angle 180 deg) are at least
  // 0.5 m from the walls; every one of them sees all 30 cells and looks along +x.
  ASSERT_FALSE(f.dormant);
  ASSERT_FALSE(f.viewpoints.empty());
  EXPECT_LE(f.viewpoints.size(), 4u);
  for (const Viewpoint& vp : f.viewpoints) {
    EXPECT_FALSE(vp.near_obstacle);
    EXPECT_EQ(vp.visib_num, 30);
    EXPECT_NEAR(vp.position_m.y(), 1.05, 1e-9);
    EXPECT_NEAR(vp.position_m.z(), 0.95, 1e-9);
    EXPECT_LE(vp.position_m.x(), 2.95 - 1.5 + 1e-9);  // free side of the frontier
    EXPECT_NEAR(vp.yaw_rad, 0.0, 1e-9);
    EXPECT_EQ(vp.candidate_index % 24, 0);  // angle index 0 = -180 deg
  }
  for (size_t i = 1; i < f.viewpoints.size(); ++i) {
    EXPECT_GE(f.viewpoints[i - 1].unknown_score_voxels, f.viewpoints[i].unknown_score_voxels);
  }
  // Best for a robot sitting on the top viewpoint: the next one (>= 0.5 m away) if any.
  const Viewpoint* top = fm.best_viewpoint(f, Vector3d(100, 100, 100));
  ASSERT_EQ(top, &f.viewpoints.front());
  const Vector3d robot = f.viewpoints.front().position_m;
  const Viewpoint* expect_best = &f.viewpoints.front();
  for (const Viewpoint& vp : f.viewpoints) {
    if ((vp.position_m - robot).norm() >= 0.5) {
      expect_best = &vp;
      break;
    }
  }
  EXPECT_EQ(fm.best_viewpoint(f, robot), expect_best);
  EXPECT_EQ(fm.best_viewpoint(f, Vector3d(NAN, 0, 0)), top);
  // The candidate at 165 deg is inside the corridor but within 0.5 m of a wall: fallback.
  const Vector3d c165 = f.mean_m + 1.5 * Vector3d(std::cos(165 * common::kPi / 180),
                                                  std::sin(165 * common::kPi / 180), 0);
  EXPECT_EQ(classify_viewpoint_candidate(map, fm.config(), c165), CandidateClass::kFallback);
  // In the unknown part / outside the box: invalid.
  EXPECT_EQ(classify_viewpoint_candidate(map, fm.config(), f.mean_m + Vector3d(1.5, 0, 0)),
            CandidateClass::kInvalid);
  EXPECT_EQ(classify_viewpoint_candidate(map, fm.config(), f.mean_m + Vector3d(0, 1.5, 0)),
            CandidateClass::kInvalid);
  EXPECT_EQ(classify_viewpoint_candidate(map, fm.config(), Vector3d(NAN, 1, 1)),
            CandidateClass::kInvalid);
  // Unknown within 2 voxels in x (i = 28 sees i = 30): invalid; i = 27 does not: regular.
  EXPECT_EQ(classify_viewpoint_candidate(map, fm.config(), Vector3d(2.85, 1.05, 0.95)),
            CandidateClass::kInvalid);
  EXPECT_EQ(classify_viewpoint_candidate(map, fm.config(), Vector3d(2.75, 1.05, 0.95)),
            CandidateClass::kRegular);
}

// (b) two rooms joined by a door; room B is unknown: the frontier fills the doorway.
TEST(FrontierMapTest, DoorBetweenExploredAndUnknownRoom) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(8, 4, 2.5));  // 80 x 40 x 25
  map.set_state(vbox(0, 0, 0, 79, 39, 24), VoxelState::kOccupied);
  map.set_state(vbox(1, 1, 1, 39, 38, 23), VoxelState::kFree);      // room A
  map.set_state(vbox(40, 15, 1, 40, 24, 20), VoxelState::kFree);    // door in the wall i = 40
  map.set_state(vbox(41, 0, 0, 79, 39, 24), VoxelState::kUnknown);  // room B
  FrontierMap fm = make_fm(map);
  step(map, fm);
  ASSERT_EQ(fm.frontiers().size(), 1u);
  const Frontier& f = *fm.frontiers()[0];
  EXPECT_EQ(f.voxel_count(), 200u);
  EXPECT_EQ(f.box.min, Vector3i(40, 15, 1));
  EXPECT_EQ(f.box.max, Vector3i(40, 24, 20));
  EXPECT_TRUE(near(f.mean_m, Vector3d(4.05, 2.0, 1.1))) << f.mean_m.transpose();
  ASSERT_FALSE(f.dormant);
  for (const Viewpoint& vp : f.viewpoints) {
    EXPECT_LT(vp.position_m.x(), 4.0);  // room A side
    EXPECT_LT(
        std::abs(common::wrap_angle(vp.yaw_rad - std::atan2(f.mean_m.y() - vp.position_m.y(),
                                                            f.mean_m.x() - vp.position_m.x()))),
        0.35);
    EXPECT_GT(vp.visib_num, 15);
  }
  // Brute-force visib_num / classification / unknown score for every ring candidate.
  const FrontierConfig& cfg = fm.config();
  for (double r : cfg.viewpoint_radii_m) {
    for (int a = 0; a < 24; ++a) {
      const double phi = -common::kPi + a * 15.0 * common::kPi / 180.0;
      const Vector3d p = f.mean_m + r * Vector3d(std::cos(phi), std::sin(phi), 0);
      EXPECT_EQ(classify_viewpoint_candidate(map, cfg, p),
                testing::brute_force_candidate_class(map, cfg, p));
      if (!map.is_in_box(p)) continue;
      const double yaw = mean_bearing_yaw(f.downsampled_m, p);
      EXPECT_EQ(count_visible_cells(map, cfg, f.downsampled_m, p, yaw),
                testing::brute_force_visible_cells(map, cfg, f.downsampled_m, p, yaw))
          << "r " << r << " a " << a;
      EXPECT_EQ(unknown_ray_score(map, cfg, p, yaw),
                testing::brute_force_unknown_ray_score(map, cfg, p, yaw));
    }
  }
}

// (c) fully known maps have no frontier.
TEST(FrontierMapTest, ClosedBoxAndUniformMapsHaveNoFrontier) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(3, 3, 2));
  map.set_state(vbox(0, 0, 0, 29, 29, 19), VoxelState::kOccupied);
  map.set_state(vbox(1, 1, 1, 28, 28, 18), VoxelState::kFree);
  FrontierMap fm = make_fm(map);
  step(map, fm);
  EXPECT_EQ(fm.frontiers().size(), 0u);
  EXPECT_EQ(fm.tiny().size(), 0u);
  EXPECT_EQ(fm.frontier_voxel_count(), 0);

  VoxelMap all_free = make_map(Vector3d(0, 0, 0), Vector3d(3, 3, 2));
  all_free.set_state(vbox(0, 0, 0, 29, 29, 19), VoxelState::kFree);
  FrontierMap fm2 = make_fm(all_free);
  step(all_free, fm2);  // neighbours outside the grid do not count as UNKNOWN
  EXPECT_EQ(fm2.frontier_voxel_count(), 0);

  VoxelMap unknown = make_map(Vector3d(0, 0, 0), Vector3d(3, 3, 2));
  FrontierMap fm3 = make_fm(unknown);
  auto r = fm3.rebuild(unknown);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(fm3.frontier_voxel_count(), 0);
}

// Skip rules: ground, top of the box and cell-layer boundaries; tiny clusters.
TEST(FrontierMapTest, SkipsGroundTopAndLayerBoundaries) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(5, 2, 2));
  map.set_state(vbox(0, 0, 0, 49, 19, 19), VoxelState::kOccupied);
  map.set_state(vbox(0, 3, 0, 29, 17, 19), VoxelState::kFree);  // full height
  map.set_state(vbox(30, 0, 0, 49, 19, 19), VoxelState::kUnknown);
  {
    FrontierMap fm = make_fm(map);
    map.update_esdf();
    ASSERT_TRUE(fm.rebuild(map).ok());
    // k = 0 (z 0.05 < 0.1) and k = 19 (z 1.95 > 2.0 - 0.1) are skipped: 15 x 18.
    EXPECT_EQ(fm.frontier_voxel_count(), 270);
    ASSERT_EQ(fm.frontiers().size(), 1u);
    EXPECT_EQ(fm.frontiers()[0]->box.min.z(), 1);
    EXPECT_EQ(fm.frontiers()[0]->box.max.z(), 18);
  }
  {
    FrontierConfig cfg;
    cfg.layer_boundaries_m = {0.6};  // skips k = 5 (0.55) and k = 6 (0.65)
    FrontierMap fm = make_fm(map, cfg);
    ASSERT_TRUE(fm.rebuild(map).ok());
    EXPECT_EQ(fm.frontier_voxel_count(), 15 * 16);
    ASSERT_EQ(fm.frontiers().size(), 1u);
    ASSERT_EQ(fm.tiny().size(), 1u);
    EXPECT_EQ(fm.tiny()[0]->voxel_count(), 60u);  // k 1..4: <= 100 -> tiny
    EXPECT_TRUE(fm.tiny()[0]->viewpoints.empty());
    EXPECT_EQ(fm.frontiers()[0]->voxel_count(), 180u);  // k 7..18
    EXPECT_EQ(fm.owner(Vector3i(29, 5, 2)), fm.tiny()[0]->id);
    EXPECT_EQ(fm.find(fm.tiny()[0]->id), fm.tiny()[0]);
  }
  {
    FrontierConfig cfg;
    cfg.ground_height_m = 0.5;  // z < 0.6 skipped: k 0..5
    FrontierMap fm = make_fm(map, cfg);
    ASSERT_TRUE(fm.rebuild(map).ok());
    EXPECT_EQ(fm.frontier_voxel_count(), 15 * 13);  // k 6..18
  }
}

// An 8 m wide frontier slice (x = 2.95, y 0..8, z 0.25..0.55).
VoxelMap wide_slice_map() {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(5, 8, 1));  // 50 x 80 x 10
  map.set_state(vbox(0, 0, 0, 49, 79, 9), VoxelState::kOccupied);
  map.set_state(vbox(0, 0, 2, 29, 79, 5), VoxelState::kFree);
  map.set_state(vbox(30, 0, 0, 49, 79, 9), VoxelState::kUnknown);
  return map;
}

// Without split tiles it splits once, at its mean (y = 4), along y (the first principal axis).
TEST(FrontierMapTest, LongFrontierSplitsAlongPrincipalAxis) {
  VoxelMap map = wide_slice_map();
  FrontierConfig cfg;
  cfg.split_tile_xy_m = 0.0;
  FrontierMap fm = make_fm(map, cfg);
  step(map, fm);
  ASSERT_EQ(fm.frontiers().size(), 2u);
  const Frontier& a = *fm.frontiers()[0];
  const Frontier& b = *fm.frontiers()[1];
  EXPECT_EQ(a.voxel_count(), 160u);
  EXPECT_EQ(b.voxel_count(), 160u);
  // Fresh ids follow the first voxel: the j < 40 half gets the lower id.
  EXPECT_EQ(a.box.min.y(), 0);
  EXPECT_EQ(a.box.max.y(), 39);
  EXPECT_EQ(b.box.min.y(), 40);
  EXPECT_EQ(b.box.max.y(), 79);
  for (const Frontier* f : fm.frontiers()) {
    for (const Vector3d& c : f->downsampled_m) {
      EXPECT_LE((c - f->mean_m).head<2>().norm(), 2.5);
    }
  }
  // Closing part of the upper half re-cuts the whole component: both pieces change.
  map.set_state(vbox(29, 70, 2, 29, 79, 5), VoxelState::kOccupied);
  const FrontierUpdateReport r = step(map, fm);
  EXPECT_EQ(r.clusters_removed, 2);
  EXPECT_EQ(r.changed.size(), 2u);
}

// With the default 5 m tiles the slice is cut at y = 5 and a change stays local.
TEST(FrontierMapTest, SplitTilesCutAndKeepChangesLocal) {
  VoxelMap map = wide_slice_map();
  FrontierMap fm = make_fm(map);
  step(map, fm);
  ASSERT_EQ(fm.frontiers().size(), 2u);
  const Frontier& a = *fm.frontiers()[0];
  const Frontier& b = *fm.frontiers()[1];
  const FrontierId a_id = a.id;
  const FrontierId b_id = b.id;
  EXPECT_EQ(a.voxel_count(), 200u);  // j 0..49 (cells within 2.4 m of its mean: no split)
  EXPECT_EQ(a.box.max.y(), 49);
  EXPECT_EQ(b.voxel_count(), 120u);  // j 50..79
  EXPECT_EQ(b.box.min.y(), 50);
  map.set_state(vbox(29, 70, 2, 29, 79, 5), VoxelState::kOccupied);
  const FrontierUpdateReport r = step(map, fm);
  EXPECT_EQ(r.clusters_removed, 1);
  EXPECT_EQ(r.clusters_created, 1);
  EXPECT_EQ(r.changed, std::vector<FrontierId>{b_id});
  // The upper block has 80 voxels but its component has 280: still regular.
  ASSERT_EQ(fm.frontiers().size(), 2u);
  EXPECT_TRUE(fm.tiny().empty());
  EXPECT_EQ(fm.frontiers()[0]->id, a_id);
  EXPECT_EQ(fm.frontiers()[0]->last_changed_update, 1u);
  EXPECT_EQ(fm.frontiers()[1]->voxel_count(), 80u);
  // Closing the lower part makes the component tiny (80 voxels): one tiny cluster, id b.
  map.set_state(vbox(29, 0, 2, 29, 49, 5), VoxelState::kOccupied);
  const FrontierUpdateReport r2 = step(map, fm);
  EXPECT_TRUE(fm.frontiers().empty());
  ASSERT_EQ(fm.tiny().size(), 1u);
  EXPECT_EQ(fm.tiny()[0]->id, b_id);
  EXPECT_EQ(r2.removed, (std::vector<FrontierId>{a_id, b_id}));
}

// (d) stable ids while the frontier moves through overlapping updates.
TEST(FrontierMapTest, FrontierKeepsItsIdWhileItMoves) {
  VoxelMap map = corridor_map(9);
  FrontierMap fm = make_fm(map);
  step(map, fm);
  ASSERT_EQ(fm.frontiers().size(), 1u);
  const FrontierId id = fm.frontiers()[0]->id;
  EXPECT_EQ(fm.frontiers()[0]->voxel_count(), 225u);

  int64_t prev = 225;
  uint64_t u = 1;
  for (int seg = 0; seg < 3; ++seg) {
    const int i0 = 10 + 10 * seg;
    const int i1 = i0 + 9;
    // Left half first: the frontier becomes an L (old slice j 11..17, side face, new slice).
    open_corridor(map, i0, i1, 3, 10);
    FrontierUpdateReport r = step(map, fm);
    ++u;
    ASSERT_EQ(fm.frontiers().size(), 1u);
    const Frontier* f = fm.frontiers()[0];
    EXPECT_EQ(f->id, id);
    EXPECT_EQ(f->voxel_count(), 360u);  // 8 x 15 + 9 x 15 + 7 x 15
    EXPECT_EQ(f->previous_voxel_count, prev);
    EXPECT_NEAR(f->changed_fraction, 1.0 - 105.0 / static_cast<double>(prev), 1e-12);
    EXPECT_EQ(f->last_changed_update, u);
    EXPECT_EQ(f->first_update, 1u);
    EXPECT_EQ(r.changed, std::vector<FrontierId>{id});
    EXPECT_TRUE(r.added.empty());
    EXPECT_TRUE(r.removed.empty());
    prev = 360;
    // Then the right half: the new slice overlaps the previous one.
    open_corridor(map, i0, i1, 11, 17);
    r = step(map, fm);
    ++u;
    ASSERT_EQ(fm.frontiers().size(), 1u);
    f = fm.frontiers()[0];
    EXPECT_EQ(f->id, id);
    EXPECT_EQ(f->voxel_count(), 225u);
    EXPECT_EQ(f->box.min.x(), i1);
    EXPECT_NEAR(f->changed_fraction, 1.0 - 120.0 / 360.0, 1e-12);
    prev = 225;
  }
  EXPECT_EQ(fm.next_id(), id + 1);  // no id was consumed
}

TEST(FrontierMapTest, SplitGivesTheLargerPartTheOldIdAndIdsAreNeverReused) {
  // Wide frontier slice j 0..44, k 2..11 at i = 29.
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(5, 5, 1.5));
  map.set_state(vbox(0, 0, 0, 49, 49, 14), VoxelState::kOccupied);
  map.set_state(vbox(0, 0, 2, 29, 44, 11), VoxelState::kFree);
  map.set_state(vbox(30, 0, 0, 49, 49, 14), VoxelState::kUnknown);
  FrontierMap fm = make_fm(map);
  step(map, fm);
  ASSERT_EQ(fm.frontiers().size(), 1u);
  const FrontierId old_id = fm.frontiers()[0]->id;
  EXPECT_EQ(fm.frontiers()[0]->voxel_count(), 450u);
  // A pillar cuts it into j 0..29 (300 voxels) and j 33..44 (120 voxels).
  map.set_state(vbox(29, 30, 2, 29, 32, 11), VoxelState::kOccupied);
  FrontierUpdateReport r = step(map, fm);
  ASSERT_EQ(fm.frontiers().size(), 2u);
  const Frontier* big = fm.find(old_id);
  ASSERT_NE(big, nullptr);
  EXPECT_EQ(big->voxel_count(), 300u);
  EXPECT_NEAR(big->changed_fraction, 1.0 - 300.0 / 450.0, 1e-12);
  const Frontier* small = fm.frontiers()[1];
  EXPECT_EQ(small->voxel_count(), 120u);
  EXPECT_EQ(small->id, old_id + 1);
  EXPECT_EQ(r.added, std::vector<FrontierId>{old_id + 1});
  EXPECT_EQ(r.changed, std::vector<FrontierId>{old_id});

  // Close everything: all frontiers disappear.
  map.set_state(vbox(30, 0, 0, 49, 49, 14), VoxelState::kOccupied);
  r = step(map, fm);
  EXPECT_EQ(fm.frontiers().size(), 0u);
  EXPECT_EQ(r.removed, (std::vector<FrontierId>{old_id, old_id + 1}));
  // A new opening gets a never-used id: the free face j = 44, i 10..20, k 2..11.
  map.set_state(vbox(10, 45, 2, 20, 49, 11), VoxelState::kUnknown);
  r = step(map, fm);
  ASSERT_EQ(fm.frontiers().size(), 1u);
  EXPECT_EQ(fm.frontiers()[0]->id, old_id + 2);
  EXPECT_EQ(fm.frontiers()[0]->voxel_count(), 110u);
  EXPECT_EQ(fm.next_id(), old_id + 3);
}

TEST(FrontierMapTest, WholesaleJumpGetsFreshIdUnlessDistanceInheritanceIsOn) {
  for (bool by_distance : {false, true}) {
    VoxelMap map = corridor_map(9);
    FrontierConfig cfg;
    if (by_distance) cfg.id_inherit_distance_m = 1.5;
    FrontierMap fm = make_fm(map, cfg);
    step(map, fm);
    ASSERT_EQ(fm.frontiers().size(), 1u);
    open_corridor(map, 10, 19, 3, 17);  // the whole slice moves 1 m: no shared voxel
    const FrontierUpdateReport r = step(map, fm);
    ASSERT_EQ(fm.frontiers().size(), 1u);
    const Frontier& f = *fm.frontiers()[0];
    EXPECT_EQ(f.box.min.x(), 19);
    if (by_distance) {
      EXPECT_EQ(f.id, 1);
      EXPECT_EQ(f.first_update, 1u);
      EXPECT_DOUBLE_EQ(f.changed_fraction, 1.0);
      EXPECT_EQ(r.changed, std::vector<FrontierId>{1});
    } else {
      EXPECT_EQ(f.id, 2);
      EXPECT_EQ(r.added, std::vector<FrontierId>{2});
      EXPECT_EQ(r.removed, std::vector<FrontierId>{1});
    }
  }
}

TEST(FrontierMapTest, UnrelatedChangeLeavesAClusterUntouched) {
  VoxelMap map = corridor_map(29);
  // A second unknown pocket in the side wall: frontier face j = 3, i 2..8, k 2..16 (105).
  map.set_state(vbox(2, 0, 2, 8, 2, 16), VoxelState::kUnknown);
  FrontierMap fm = make_fm(map);
  step(map, fm);
  ASSERT_EQ(fm.frontiers().size(), 2u);
  EXPECT_EQ(fm.frontier_voxel_count(), 225 + 105);
  const FrontierId pocket = fm.owner(Vector3i(5, 3, 9));
  const FrontierId end = fm.owner(Vector3i(29, 10, 10));
  ASSERT_NE(pocket, kNoFrontier);
  ASSERT_NE(end, kNoFrontier);
  ASSERT_NE(pocket, end);
  EXPECT_EQ(fm.find(pocket)->voxel_count(), 105u);
  // Part of the pocket becomes known: its face shrinks to i 5..8 (60 voxels, tiny).
  map.set_state(vbox(2, 0, 2, 4, 2, 16), VoxelState::kOccupied);
  const FrontierUpdateReport r = step(map, fm);
  EXPECT_EQ(r.clusters_removed, 1);
  EXPECT_EQ(r.removed, std::vector<FrontierId>{pocket});  // left frontiers(): now tiny
  EXPECT_TRUE(r.changed.empty());
  EXPECT_TRUE(r.added.empty());
  ASSERT_EQ(fm.frontiers().size(), 1u);
  const Frontier& e = *fm.frontiers()[0];
  EXPECT_EQ(e.id, end);
  EXPECT_EQ(e.last_changed_update, 1u);
  EXPECT_EQ(e.changed_fraction, 0.0);
  ASSERT_EQ(fm.tiny().size(), 1u);
  EXPECT_EQ(fm.tiny()[0]->id, pocket);  // the shrunken pocket keeps its id
  EXPECT_EQ(fm.tiny()[0]->voxel_count(), 60u);
  EXPECT_NEAR(fm.tiny()[0]->changed_fraction, 1.0 - 60.0 / 105.0, 1e-12);
}

TEST(FrontierMapTest, DormantClusterIsRevisitedWhenItsRegionUpdates) {
  VoxelMap map = corridor_map(29);
  // A full wall across the corridor at x 2.0 - 2.3 hides the end slice from every candidate.
  map.set_state(vbox(20, 3, 2, 22, 17, 16), VoxelState::kOccupied);
  FrontierConfig cfg;
  cfg.refresh_kept_viewpoints = false;
  FrontierMap fm = make_fm(map, cfg);
  step(map, fm);
  ASSERT_EQ(fm.frontiers().size(), 1u);
  const FrontierId id = fm.frontiers()[0]->id;
  EXPECT_TRUE(fm.frontiers()[0]->dormant);
  EXPECT_TRUE(fm.frontiers()[0]->viewpoints.empty());
  EXPECT_EQ(fm.dormant_ids(), std::vector<FrontierId>{id});
  EXPECT_EQ(fm.best_viewpoint(*fm.frontiers()[0], Vector3d(0, 0, 0)), nullptr);
  // A blocked candidate sees nothing.
  const Vector3d behind(1.45, 1.05, 0.95);
  EXPECT_EQ(count_visible_cells(map, fm.config(), fm.frontiers()[0]->downsampled_m, behind, 0.0),
            0);
  EXPECT_EQ(testing::brute_force_visible_cells(map, fm.config(), fm.frontiers()[0]->downsampled_m,
                                               behind, 0.0),
            0);
  // Removing the wall does not change the frontier voxels, but the dormant cluster is revisited.
  map.set_state(vbox(20, 3, 2, 22, 17, 16), VoxelState::kFree);
  const FrontierUpdateReport r = step(map, fm);
  ASSERT_EQ(fm.frontiers().size(), 1u);
  const Frontier& f = *fm.frontiers()[0];
  EXPECT_EQ(f.id, id);
  EXPECT_EQ(f.last_changed_update, 1u);
  EXPECT_TRUE(r.changed.empty());
  EXPECT_EQ(r.clusters_removed, 0);
  EXPECT_EQ(r.viewpoint_evaluations, 1);
  EXPECT_FALSE(f.dormant);
  EXPECT_EQ(f.viewpoints_update, 2u);
  EXPECT_EQ(count_visible_cells(map, fm.config(), f.downsampled_m, behind, 0.0), 30);
  EXPECT_TRUE(fm.dormant_ids().empty());
}

// Kept clusters' viewpoints are re-validated (default) or recomputed (refresh) when the map
// changes around them.
TEST(FrontierMapTest, KeptViewpointsAreRevalidatedOrRefreshed) {
  for (bool refresh : {false, true}) {
    SCOPED_TRACE(refresh ? "refresh" : "revalidate");
    VoxelMap map = corridor_map(29);
    FrontierConfig cfg;
    cfg.refresh_kept_viewpoints = refresh;
    FrontierMap fm = make_fm(map, cfg);
    step(map, fm);
    ASSERT_EQ(fm.frontiers().size(), 1u);
    const std::vector<Viewpoint> before = fm.frontiers()[0]->viewpoints;
    ASSERT_GE(before.size(), 2u);
    // An obstacle (x 1.3 - 1.6) on the top viewpoint (x = 1.45); the frontier is unchanged.
    map.set_state(vbox(13, 9, 8, 15, 11, 10), VoxelState::kOccupied);
    const FrontierUpdateReport r = step(map, fm);
    ASSERT_EQ(fm.frontiers().size(), 1u);
    const Frontier& f = *fm.frontiers()[0];
    EXPECT_EQ(r.clusters_removed, 0);
    EXPECT_EQ(f.last_changed_update, 1u);
    for (const Viewpoint& vp : f.viewpoints) {
      EXPECT_EQ(classify_viewpoint_candidate(map, fm.config(), vp.position_m),
                CandidateClass::kRegular);
    }
    if (refresh) {
      EXPECT_EQ(r.viewpoint_evaluations, 1);
      EXPECT_EQ(f.viewpoints_update, 2u);
    } else {
      EXPECT_EQ(r.viewpoint_revalidations, 1);
      EXPECT_GE(r.viewpoints_dropped, 1);
      EXPECT_EQ(r.viewpoint_evaluations, f.viewpoints.empty() ? 1 : 0);
      EXPECT_EQ(static_cast<int64_t>(f.viewpoints.size()) + r.viewpoints_dropped,
                static_cast<int64_t>(before.size()));
    }
  }
}

TEST(TraverseSegmentTest, MatchesSlabTestOnRandomSegments) {
  VoxelMap map = make_map(Vector3d(-1, -1, 0), Vector3d(2, 2, 1.5));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(-0.9, 1.9);
  std::uniform_real_distribution<double> uz(0.05, 1.45);
  for (int n = 0; n < 500; ++n) {
    const Vector3d a(ux(rng), ux(rng), uz(rng));
    const Vector3d b(ux(rng), ux(rng), uz(rng));
    const std::vector<Vector3i> got = traverse_segment(map, a, b);
    const auto want = testing::segment_voxels(map, a, b);
    ASSERT_EQ(got.size(), want.size()) << n;
    for (size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], want[i].second) << n << " " << i;
  }
  EXPECT_TRUE(traverse_segment(map, Vector3d(NAN, 0, 0), Vector3d(0, 0, 0)).empty());
  // Axis-aligned and zero-length segments.
  EXPECT_EQ(traverse_segment(map, Vector3d(0.05, 0.05, 0.05), Vector3d(0.05, 0.05, 0.05)).size(),
            1u);
  EXPECT_EQ(traverse_segment(map, Vector3d(0.05, 0.05, 0.05), Vector3d(0.55, 0.05, 0.05)).size(),
            6u);
}

TEST(ViewpointTest, MeanBearingIsCircular) {
  // Targets at bearings +170 and -170 deg: the circular mean is 180 deg, not 0.
  const Vector3d o(0, 0, 0);
  const std::vector<Vector3d> t = {
      Vector3d(std::cos(170 * common::kPi / 180), std::sin(170 * common::kPi / 180), 0),
      Vector3d(std::cos(-170 * common::kPi / 180), std::sin(-170 * common::kPi / 180), 0)};
  EXPECT_NEAR(std::abs(mean_bearing_yaw(t, o)), common::kPi, 1e-9);
  EXPECT_DOUBLE_EQ(mean_bearing_yaw({}, o), 0.0);
}

// ---------------------------------------------------------------- random scenes

struct RandomScene {
  mapping::testing::Scene scene;
  std::vector<Isometry3d> poses;
};

RandomScene random_scene(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(-3.5, 3.5);
  std::uniform_real_distribution<double> uy(-2.5, 2.5);
  std::uniform_real_distribution<double> us(0.3, 1.4);
  std::uniform_real_distribution<double> uh(0.5, 3.0);
  std::uniform_real_distribution<double> uyaw(-common::kPi, common::kPi);
  std::uniform_real_distribution<double> upitch(-0.3, 0.3);
  std::uniform_real_distribution<double> uz(0.8, 2.0);
  RandomScene rs;
  rs.scene.room = mapping::testing::Box{Vector3d(-4, -3, 0), Vector3d(4, 3, 3)};
  const int n = 3 + static_cast<int>(seed % 4);
  for (int i = 0; i < n; ++i) {
    const Vector3d c(ux(rng), uy(rng), 0.0);
    const Vector3d s(us(rng), us(rng), uh(rng));
    rs.scene.solids.push_back(mapping::testing::Box{c - Vector3d(s.x() / 2, s.y() / 2, 0),
                                                    c + Vector3d(s.x() / 2, s.y() / 2, s.z())});
  }
  while (rs.poses.size() < 10) {
    const Vector3d p(ux(rng), uy(rng), uz(rng));
    bool inside = false;
    for (const auto& b : rs.scene.solids) {
      inside = inside ||
               ((p.array() > b.min.array() - 0.2).all() && (p.array() < b.max.array() + 0.2).all());
    }
    if (inside) continue;
    Isometry3d T = Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(uyaw(rng), Vector3d::UnitZ()).toRotationMatrix() *
                 Eigen::AngleAxisd(upitch(rng), Vector3d::UnitY()).toRotationMatrix() *
                 common::R_body_from_optical();
    T.translation() = p;
    rs.poses.push_back(T);
  }
  return rs;
}

// Cluster contents keyed by voxel list (ids ignored).
std::map<std::vector<size_t>, const Frontier*> by_voxels(const VoxelMap& map,
                                                         const FrontierMap& fm) {
  std::map<std::vector<size_t>, const Frontier*> out;
  for (const auto* list : {&fm.frontiers(), &fm.tiny()}) {
    for (const Frontier* f : *list) {
      std::vector<size_t> key;
      for (const Vector3i& v : f->voxels) key.push_back(map.linear_index(v));
      EXPECT_TRUE(std::is_sorted(key.begin(), key.end()));
      out.emplace(std::move(key), f);
    }
  }
  return out;
}

void expect_same_viewpoints(const Frontier& a, const Frontier& b) {
  ASSERT_EQ(a.dormant, b.dormant);
  ASSERT_EQ(a.viewpoints.size(), b.viewpoints.size());
  for (size_t i = 0; i < a.viewpoints.size(); ++i) {
    EXPECT_EQ(a.viewpoints[i].position_m, b.viewpoints[i].position_m);
    EXPECT_EQ(a.viewpoints[i].yaw_rad, b.viewpoints[i].yaw_rad);
    EXPECT_EQ(a.viewpoints[i].visib_num, b.viewpoints[i].visib_num);
    EXPECT_EQ(a.viewpoints[i].unknown_score_voxels, b.viewpoints[i].unknown_score_voxels);
    EXPECT_EQ(a.viewpoints[i].near_obstacle, b.viewpoints[i].near_obstacle);
  }
}

// The checks of (e) after one update: frontier voxels == brute force (all FREE), clusters
// partition them, tiny iff the component is, regular clusters stay in one split tile and are
// small enough, equal to a from-scratch rebuild (voxels, geometry, fresh viewpoints), and the
// viewpoint rules of `brute_clusters` clusters match the brute-force versions.
void check_frame(const VoxelMap& map, const FrontierMap& fm, const FrontierConfig& cfg,
                 std::set<FrontierId>& ever, FrontierId& max_id, size_t brute_clusters) {
  // Frontier voxels == brute force; every one is FREE.
  const std::vector<uint8_t> flags = testing::brute_force_frontier_flags(map, cfg);
  int64_t count = 0;
  for (size_t i = 0; i < flags.size(); ++i) {
    const Vector3i v = map.voxel_of_index(i);
    ASSERT_EQ(fm.is_frontier_voxel(v), flags[i] != 0) << v.transpose();
    ASSERT_EQ(fm.owner_of_index(i) != kNoFrontier, flags[i] != 0) << v.transpose();
    if (flags[i]) {
      ++count;
      ASSERT_EQ(map.state(v), VoxelState::kFree);
    }
  }
  EXPECT_EQ(fm.frontier_voxel_count(), count);

  // Clusters partition the frontier voxels; owners agree.
  int64_t total = 0;
  std::set<FrontierId> ids;
  for (const auto* list : {&fm.frontiers(), &fm.tiny()}) {
    for (const Frontier* f : *list) {
      EXPECT_TRUE(ids.insert(f->id).second);
      ever.insert(f->id);
      max_id = std::max(max_id, f->id);
      total += static_cast<int64_t>(f->voxel_count());
      for (const Vector3i& v : f->voxels) ASSERT_EQ(fm.owner(v), f->id);
      if (!f->tiny) {
        if (cfg.split_tile_xy_m > 0.0) {  // inside one split tile
          const int tile_voxels =
              static_cast<int>(std::lround(cfg.split_tile_xy_m / map.resolution_m()));
          auto tile = [&](int i) { return i / tile_voxels; };
          for (const Vector3i& v : f->voxels) {
            EXPECT_EQ(tile(v.x()), tile(f->voxels[0].x()));
            EXPECT_EQ(tile(v.y()), tile(f->voxels[0].y()));
          }
        }
        for (const Vector3d& c : f->downsampled_m) {
          EXPECT_LE((c - f->mean_m).head<2>().norm(), cfg.cluster_size_xy_m + 1e-9);
        }
      } else {
        EXPECT_TRUE(f->viewpoints.empty());
      }
    }
  }
  EXPECT_EQ(total, count);
  // Components: one tiny cluster, or regular pieces only, each inside its component.
  for (const auto& comp : testing::brute_force_components(map, flags)) {
    std::set<FrontierId> owners;
    for (size_t i : comp) owners.insert(fm.owner_of_index(i));
    int64_t sum = 0;
    for (FrontierId id : owners) {
      const Frontier* f = fm.find(id);
      ASSERT_NE(f, nullptr);
      sum += static_cast<int64_t>(f->voxel_count());
      EXPECT_EQ(f->tiny, static_cast<int64_t>(comp.size()) <= fm.effective_cluster_min_voxels());
    }
    EXPECT_EQ(sum, static_cast<int64_t>(comp.size()));
    if (static_cast<int64_t>(comp.size()) <= fm.effective_cluster_min_voxels()) {
      EXPECT_EQ(owners.size(), 1u);
    }
  }

  // From scratch: same clusters (voxels, geometry), same viewpoints where just computed.
  FrontierMap scratch = make_fm(map, cfg);
  auto sr = scratch.rebuild(map);
  ASSERT_TRUE(sr.ok());
  const auto inc = by_voxels(map, fm);
  const auto ref = by_voxels(map, scratch);
  ASSERT_EQ(inc.size(), ref.size());
  for (const auto& [key, f] : inc) {
    auto it = ref.find(key);
    ASSERT_NE(it, ref.end()) << "cluster " << f->id << " not in the from-scratch result";
    const Frontier& g = *it->second;
    EXPECT_EQ(f->tiny, g.tiny);
    EXPECT_EQ(f->mean_m, g.mean_m);
    EXPECT_EQ(f->downsampled_m, g.downsampled_m);
    if (f->viewpoints_update == fm.update_count()) expect_same_viewpoints(*f, g);
  }

  // Brute-force viewpoint rules for every candidate of the first two clusters.
  for (size_t c = 0; c < std::min(brute_clusters, fm.frontiers().size()); ++c) {
    const Frontier& f = *fm.frontiers()[c];
    for (size_t ri = 0; ri < cfg.viewpoint_radii_m.size(); ri += 3) {
      for (int a = 0; a < 24; a += 2) {
        const double phi = -common::kPi + a * 15.0 * common::kPi / 180.0;
        const Vector3d p =
            f.mean_m + cfg.viewpoint_radii_m[ri] * Vector3d(std::cos(phi), std::sin(phi), 0);
        const CandidateClass cls = classify_viewpoint_candidate(map, cfg, p);
        EXPECT_EQ(cls, testing::brute_force_candidate_class(map, cfg, p));
        if (cls == CandidateClass::kInvalid) continue;
        const double yaw = mean_bearing_yaw(f.downsampled_m, p);
        EXPECT_EQ(count_visible_cells(map, cfg, f.downsampled_m, p, yaw),
                  testing::brute_force_visible_cells(map, cfg, f.downsampled_m, p, yaw));
        EXPECT_EQ(unknown_ray_score(map, cfg, p, yaw),
                  testing::brute_force_unknown_ray_score(map, cfg, p, yaw));
      }
    }
  }
}

struct RunTrace {
  std::vector<std::vector<FrontierId>> ids;
  std::vector<std::vector<FrontierId>> added, removed, changed;
};

// (e) incremental == brute force == from scratch, after every update.
void run_random(uint32_t seed, double res, double tile_m, bool check, RunTrace& trace) {
  SCOPED_TRACE("seed " + std::to_string(seed) + " res " + std::to_string(res) + " tile " +
               std::to_string(tile_m));
  const RandomScene rs = random_scene(seed);
  VoxelMapConfig mc;
  mc.resolution_m = res;
  mc.box_min_m = Vector3d(-4.5, -3.5, -0.2);
  mc.box_max_m = Vector3d(4.5, 3.5, 3.2);
  mc.pixel_stride = 2;
  VoxelMap map = std::move(VoxelMap::create(mc)).value();
  common::PinholeIntrinsics K;
  K.width = 160;
  K.height = 120;
  K.fx = K.fy = 80.0;
  K.cx = 79.5;
  K.cy = 59.5;
  FrontierConfig cfg;
  cfg.layer_boundaries_m = {1.5};
  cfg.split_tile_xy_m = tile_m;
  FrontierMap fm = make_fm(map, cfg);
  std::set<FrontierId> ever;
  FrontierId max_id = 0;
  for (size_t n = 0; n < rs.poses.size(); ++n) {
    SCOPED_TRACE("frame " + std::to_string(n));
    const common::Image depth = mapping::testing::render_depth(rs.scene, K, rs.poses[n]);
    auto box = map.integrate_depth(depth, K, rs.poses[n]);
    EXPECT_TRUE(box.ok());
    if (n == 3) continue;  // skip one update: the next one uses the accumulated box
    std::vector<FrontierId> before;
    for (const Frontier* f : fm.frontiers()) before.push_back(f->id);
    const FrontierUpdateReport r = step(map, fm);
    std::vector<FrontierId> after;
    for (const Frontier* f : fm.frontiers()) after.push_back(f->id);
    trace.ids.push_back(after);
    trace.added.push_back(r.added);
    trace.removed.push_back(r.removed);
    trace.changed.push_back(r.changed);
    if (!check) continue;

    // Report bookkeeping.
    std::set<FrontierId> expect(before.begin(), before.end());
    for (FrontierId id : r.removed) EXPECT_EQ(expect.erase(id), 1u);
    for (FrontierId id : r.added) EXPECT_TRUE(expect.insert(id).second);
    EXPECT_EQ(std::vector<FrontierId>(expect.begin(), expect.end()), after);
    EXPECT_TRUE(std::is_sorted(after.begin(), after.end()));
    for (FrontierId id : r.added) {
      if (!ever.count(id)) {
        EXPECT_GT(id, max_id);  // fresh ids increase and are never reused
        max_id = id;
      }
    }

    check_frame(map, fm, cfg, ever, max_id, 2);
  }
}

TEST(FrontierRandomTest, IncrementalEqualsBruteForceAndFromScratch) {
  const double tiles[3] = {5.0, 2.0, 0.0};
  for (uint32_t seed : {1u, 2u, 3u}) {
    RunTrace t;
    run_random(seed, 0.1, tiles[seed - 1], true, t);
  }
}

// Random box edits (any state to any state) on a small map with small thresholds, so that
// blocks merge, split, cross tiles and flip between tiny and regular all the time.
TEST(FrontierRandomTest, RandomEditsMatchBruteForceAndFromScratch) {
  for (uint32_t seed : {21u, 22u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(4, 4, 1.5));  // 40 x 40 x 15
    map.set_state(vbox(0, 0, 0, 39, 39, 14), VoxelState::kFree);
    map.set_state(vbox(0, 0, 0, 39, 39, 0), VoxelState::kOccupied);
    FrontierConfig cfg;
    cfg.cluster_min_voxels = 20;
    cfg.split_tile_xy_m = seed == 21u ? 1.0 : 0.5;
    cfg.cluster_size_xy_m = 0.6;
    cfg.viewpoint_radii_m = {0.8, 1.2};
    cfg.min_visib_num = 2;
    cfg.camera_range_m = 2.0;  // cheap viewpoints: these tests are about the clusters
    cfg.unknown_rays_per_side = 3;
    FrontierMap fm = make_fm(map, cfg);
    std::set<FrontierId> ever;
    FrontierId max_id = 0;
    std::uniform_int_distribution<int> pos(0, 39);
    std::uniform_int_distribution<int> zpos(0, 14);
    std::uniform_int_distribution<int> size(0, 5);
    std::uniform_int_distribution<int> kind(0, 9);
    std::uniform_int_distribution<int> edits(1, 3);
    for (int n = 0; n < 80; ++n) {
      SCOPED_TRACE("step " + std::to_string(n));
      for (int e = edits(rng); e > 0; --e) {
        const int i = pos(rng);
        const int j = pos(rng);
        const int k = zpos(rng);
        const int kd = kind(rng);
        const VoxelState s =
            kd < 4 ? VoxelState::kUnknown : (kd < 7 ? VoxelState::kFree : VoxelState::kOccupied);
        map.set_state(vbox(i, j, k, i + size(rng), j + size(rng), k + size(rng) / 2), s);
      }
      std::vector<FrontierId> before;
      for (const Frontier* f : fm.frontiers()) before.push_back(f->id);
      const FrontierUpdateReport r = step(map, fm);
      std::set<FrontierId> expect(before.begin(), before.end());
      for (FrontierId id : r.removed) EXPECT_EQ(expect.erase(id), 1u);
      for (FrontierId id : r.added) EXPECT_TRUE(expect.insert(id).second);
      std::vector<FrontierId> after;
      for (const Frontier* f : fm.frontiers()) after.push_back(f->id);
      EXPECT_EQ(std::vector<FrontierId>(expect.begin(), expect.end()), after);
      check_frame(map, fm, cfg, ever, max_id, n % 10 == 0 ? 1 : 0);
      if (::testing::Test::HasFatalFailure()) return;
    }
    EXPECT_GT(fm.next_id(), 10);  // the edits did create and retire clusters
  }
}

// Holes opened and closed at random in a wall (x = 2.0..2.1) in front of unknown space: the
// frontier is the set of holes, a 2-D pattern whose components keep crossing tile borders,
// losing the part in one tile, and flipping between tiny and regular.
TEST(FrontierRandomTest, WallHolesMatchBruteForceAndFromScratch) {
  std::mt19937 rng(31);
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(4, 4, 1.5));  // 40 x 40 x 15
  map.set_state(vbox(0, 0, 0, 19, 39, 14), VoxelState::kFree);
  map.set_state(vbox(20, 0, 0, 20, 39, 14), VoxelState::kOccupied);
  FrontierConfig cfg;
  cfg.cluster_min_voxels = 10;
  cfg.split_tile_xy_m = 0.6;
  cfg.cluster_size_xy_m = 0.5;
  cfg.viewpoint_radii_m = {0.8};
  cfg.min_visib_num = 1;
  cfg.camera_range_m = 2.0;
  cfg.unknown_rays_per_side = 3;
  FrontierMap fm = make_fm(map, cfg);
  std::set<FrontierId> ever;
  FrontierId max_id = 0;
  std::uniform_int_distribution<int> pj(0, 39);
  std::uniform_int_distribution<int> pk(1, 13);
  std::uniform_int_distribution<int> size(0, 3);
  std::uniform_int_distribution<int> coin(0, 1);
  int64_t tiny_seen = 0;
  for (int n = 0; n < 400; ++n) {
    SCOPED_TRACE("step " + std::to_string(n));
    const int j = pj(rng);
    const int k = pk(rng);
    map.set_state(vbox(20, j, k, 20, j + size(rng), k + size(rng)),
                  coin(rng) ? VoxelState::kFree : VoxelState::kOccupied);
    step(map, fm);
    tiny_seen += static_cast<int64_t>(fm.tiny().size());
    check_frame(map, fm, cfg, ever, max_id, 0);
    if (::testing::Test::HasFatalFailure()) return;
  }
  EXPECT_GT(tiny_seen, 0);
  EXPECT_GT(fm.next_id(), 20);
}

TEST(FrontierRandomTest, CoarseResolution) {
  // res 0.2 > 0.15: cluster_min 50, visib threshold 12.
  RunTrace t;
  run_random(11, 0.2, 5.0, true, t);
}

TEST(FrontierRandomTest, Deterministic) {
  RunTrace a;
  RunTrace b;
  run_random(5, 0.1, 3.0, false, a);
  run_random(5, 0.1, 3.0, false, b);
  EXPECT_EQ(a.ids, b.ids);
  EXPECT_EQ(a.added, b.added);
  EXPECT_EQ(a.removed, b.removed);
  EXPECT_EQ(a.changed, b.changed);
  size_t seen = 0;
  for (const auto& ids : a.ids) seen += ids.size();
  EXPECT_GT(seen, 0u);  // the scenes do produce frontiers
}

}  // namespace
}  // namespace sage::planning
