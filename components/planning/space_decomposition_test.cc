#include "components/planning/space_decomposition.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "components/planning/testing/hand_built_maps.h"

namespace sage::planning {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3i;
using mapping::VoxelBox;
using mapping::VoxelMap;
using mapping::VoxelState;
using testing::fill;
using testing::fill_free;
using testing::make_map;

SpaceDecomposition make_dec(const VoxelMap& map, SpaceDecompositionConfig cfg = {}) {
  auto r = SpaceDecomposition::create(cfg, map);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return std::move(r).value();
}

void rebuild(SpaceDecomposition& dec, const VoxelMap& map) {
  auto r = dec.rebuild(map);
  ASSERT_TRUE(r.ok()) << r.error().message;
}

// Corridor along x: 20 x 5 x 3 m, walls at y < 0.55 (voxel rows 0..4) and y >= 4.45 (rows
// 44..49). FREE samples (even rows with ESDF > 0.5 m) are rows 10..38: 15 rows x 25 columns
// per cell; the centroid is the sample (column 24 + 50 * cell, row 24).
VoxelMap corridor() {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(20, 5, 3));
  fill_free(map);
  fill(map, Vector3d(0, 0, 0), Vector3d(20, 0.55, 3), VoxelState::kOccupied);
  fill(map, Vector3d(0, 4.45, 0), Vector3d(20, 5, 3), VoxelState::kOccupied);
  map.update_esdf();
  return map;
}

TEST(SpaceDecomposition, CellLayout2D) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(12, 7, 3));
  SpaceDecomposition dec = make_dec(map);
  EXPECT_EQ(dec.cell_grid_dims(), Vector3i(3, 2, 1));
  ASSERT_EQ(dec.cells().size(), 6u);
  const Cell& last = dec.cell(5);
  EXPECT_EQ(last.index, Vector3i(2, 1, 0));
  EXPECT_EQ(last.box.min, Vector3i(100, 50, 0));
  EXPECT_EQ(last.box.max, Vector3i(119, 69, 29));  // partial cell, full height
  EXPECT_EQ(dec.cell(0).neighbours, (std::vector<CellId>{1, 3}));
  EXPECT_EQ(dec.cell(4).neighbours, (std::vector<CellId>{1, 3, 5}));
  EXPECT_EQ(dec.cell(0).sample_count, 25u * 25u);
  EXPECT_EQ(last.sample_count, 10u * 10u);
  EXPECT_EQ(dec.cell_of(Vector3d(11.9, 6.9, 2.9)), 5u);
  EXPECT_EQ(dec.cell_of(Vector3d(4.99, 0.0, 0.0)), 0u);
  EXPECT_EQ(dec.cell_of(Vector3d(5.01, 0.0, 0.0)), 1u);
  EXPECT_FALSE(dec.cell_of(Vector3d(12.1, 0.0, 0.0)));
  EXPECT_FALSE(dec.cell_of(Vector3d(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0)));
}

TEST(SpaceDecomposition, LayersIn3D) {
  SpaceDecompositionConfig cfg;
  cfg.two_d = false;
  const std::vector<std::pair<double, int>> cases{{3.0, 2}, {7.0, 3}, {12.0, 4}, {27.5, 5}};
  for (const auto& [h, layers] : cases) {
    VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(10, 5, h), 0.5);
    SpaceDecomposition dec = make_dec(map, cfg);
    EXPECT_EQ(dec.cell_grid_dims().z(), layers) << h;
    // Layers tile the height; 6-neighbourhood.
    int covered = 0;
    for (int l = 0; l < layers; ++l) {
      const Cell& c = dec.cell(static_cast<CellId>(2 * l));
      EXPECT_EQ(c.layer, l);
      EXPECT_EQ(c.box.min.z(), covered);
      covered = c.box.max.z() + 1;
    }
    EXPECT_EQ(covered, map.dims().z());
    const Cell& c1 = dec.cell(2);  // (0, 0, 1)
    EXPECT_EQ(c1.neighbours,
              layers > 2 ? (std::vector<CellId>{0, 3, 4}) : (std::vector<CellId>{0, 3}));
    EXPECT_EQ(dec.cell_of(Vector3d(1, 1, h - 0.01)), static_cast<CellId>(2 * (layers - 1)));
  }
}

TEST(SpaceDecomposition, CorridorHasOneFreeZonePerCell) {
  VoxelMap map = corridor();
  SpaceDecomposition dec = make_dec(map);
  auto cells = dec.rebuild(map);
  ASSERT_TRUE(cells.ok());
  EXPECT_EQ(cells.value(), (std::vector<CellId>{0, 1, 2, 3}));
  for (CellId c = 0; c < 4; ++c) {
    const Cell& cell = dec.cell(c);
    ASSERT_EQ(cell.zones.size(), 1u) << c;
    EXPECT_EQ(cell.free_zone_count, 1);
    const Zone& z = cell.zones[0];
    EXPECT_EQ(z.id, c * 10);
    EXPECT_EQ(z.kind, ZoneKind::kFree);
    EXPECT_EQ(z.sample_count(), 15u * 25u);
    EXPECT_EQ(z.centre_voxel.x(), 24 + 50 * static_cast<int>(c));
    EXPECT_EQ(z.centre_voxel.y(), 24);
    EXPECT_EQ(z.centre_voxel.z(), map.voxel_of(Vector3d(0, 0, 1.0)).z());
    EXPECT_EQ(dec.zone(z.id), &z);
  }
  EXPECT_EQ(dec.zone_count(), 4u);
  EXPECT_EQ(dec.zone(1), nullptr);
  EXPECT_EQ(dec.zone(40), nullptr);
  // zone_of: nearest lattice sample; 2-D zones are columns (z ignored); walls have no zone.
  EXPECT_EQ(dec.zone_of(Vector3d(7.0, 2.5, 0.2)), 10u);
  EXPECT_EQ(dec.zone_of(Vector3d(7.0, 2.5, 2.8)), 10u);
  EXPECT_FALSE(dec.zone_of(Vector3d(7.0, 0.2, 1.0)));
  EXPECT_FALSE(dec.zone_of(Vector3d(7.0, 0.7, 1.0)));  // free but within 0.5 m of the wall
  EXPECT_FALSE(dec.zone_of(Vector3d(25.0, 2.5, 1.0)));
}

// One 5 x 5 m cell split by a wall at x in [2.35, 2.65) with a door at y in [2.5 - w/2, 2.5 +
// w/2).
VoxelMap split_cell(double door_w) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(5, 5, 3));
  fill_free(map);
  fill(map, Vector3d(2.35, 0, 0), Vector3d(2.65, 5, 3), VoxelState::kOccupied);
  fill(map, Vector3d(2.35, 2.5 - door_w / 2, 0), Vector3d(2.65, 2.5 + door_w / 2, 3),
       VoxelState::kFree);
  map.update_esdf();
  return map;
}

TEST(SpaceDecomposition, FreeZonesNeedClearanceToGrowThroughADoor) {
  {
    VoxelMap map = split_cell(2.0);
    SpaceDecomposition dec = make_dec(map);
    rebuild(dec, map);
    ASSERT_EQ(dec.cell(0).zones.size(), 1u);
  }
  {
    VoxelMap map = split_cell(0.8);  // door centre row is 0.4 m from the jambs
    SpaceDecomposition dec = make_dec(map);
    rebuild(dec, map);
    const Cell& c = dec.cell(0);
    ASSERT_EQ(c.zones.size(), 2u);
    EXPECT_EQ(c.free_zone_count, 2);
    // Mirror images: equal size, the tie goes to the smaller first sample (the x < 2.35 room).
    EXPECT_EQ(c.zones[0].sample_count(), c.zones[1].sample_count());
    EXPECT_LT(c.zones[0].centre_m.x(), 2.35);
    EXPECT_GT(c.zones[1].centre_m.x(), 2.65);
    // Without the clearance rule the door joins them.
    SpaceDecompositionConfig cfg;
    cfg.free_clearance_m = 0.0;
    SpaceDecomposition loose = make_dec(map, cfg);
    rebuild(loose, map);
    EXPECT_EQ(loose.cell(0).zones.size(), 1u);
  }
}

TEST(SpaceDecomposition, DropRulesAndZoneOrder) {
  // 25 one-sample-wide FREE strips (even columns) separated by OCCUPIED odd columns; strip
  // c < 15 has 10 + c samples, the others 5 (< 10, dropped). Clearance 0 so that single
  // columns count. The 10 largest (sizes 24..15) are kept, largest first.
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(5, 5, 3));
  VoxelBox all;
  all.min = Vector3i::Zero();
  all.max = map.dims() - Vector3i::Ones();
  map.set_state(all, VoxelState::kOccupied);
  for (int c = 0; c < 25; ++c) {
    const int len = c < 15 ? 10 + c : 5;
    VoxelBox strip;
    strip.min = Vector3i(2 * c, 0, 0);
    strip.max = Vector3i(2 * c, 2 * (len - 1), 29);
    map.set_state(strip, VoxelState::kFree);
  }
  map.update_esdf();
  SpaceDecompositionConfig cfg;
  cfg.free_clearance_m = 0.0;
  SpaceDecomposition dec = make_dec(map, cfg);
  rebuild(dec, map);
  const Cell& cell = dec.cell(0);
  ASSERT_EQ(cell.zones.size(), 10u);
  for (size_t i = 0; i < 10; ++i) {
    EXPECT_EQ(cell.zones[i].sample_count(), 24u - i);
    EXPECT_EQ(cell.zones[i].index, i);
    EXPECT_EQ(cell.zones[i].centre_voxel.x(), 2 * (14 - static_cast<int>(i)));
  }
  // max_zones_per_cell = 3
  cfg.max_zones_per_cell = 3;
  SpaceDecomposition three = make_dec(map, cfg);
  rebuild(three, map);
  ASSERT_EQ(three.cell(0).zones.size(), 3u);
  EXPECT_EQ(three.cell(0).zones[2].sample_count(), 22u);
}

TEST(SpaceDecomposition, UnknownZonesBelowTenPercentAreDropped) {
  // FREE cell with an UNKNOWN square; the cell has 625 samples, 10 % = 62.5.
  for (const auto& [side, kept] : std::vector<std::pair<double, bool>>{{1.0, false}, {2.0, true}}) {
    VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(5, 5, 3));
    fill_free(map);
    fill(map, Vector3d(1, 1, 0), Vector3d(1 + side, 1 + side, 3), VoxelState::kUnknown);
    map.update_esdf();
    SpaceDecomposition dec = make_dec(map);
    rebuild(dec, map);
    const Cell& c = dec.cell(0);
    EXPECT_EQ(c.free_zone_count, 1);
    ASSERT_EQ(c.zones.size(), kept ? 2u : 1u) << side;
    // FREE ring: 625 - unknown samples (UNKNOWN is not OCCUPIED: no clearance loss).
    const size_t unknown = static_cast<size_t>(std::lround(side / 0.2) * std::lround(side / 0.2));
    EXPECT_EQ(c.zones[0].sample_count(), 625u - unknown);
    if (kept) {
      EXPECT_EQ(c.zones[1].kind, ZoneKind::kUnknown);
      EXPECT_EQ(c.zones[1].sample_count(), unknown);
      EXPECT_EQ(c.zones[1].id, 1u);
    }
  }
}

// Every zone: samples ascending, of the zone's kind, on the lattice, inside the cell, labelled
// (zone_of at the sample), disjoint within the cell; centre is a sample; size rules.
void expect_zone_properties(const SpaceDecomposition& dec, const VoxelMap& map) {
  const SpaceDecompositionConfig& cfg = dec.config();
  const int s = cfg.sample_stride_voxels;
  const int slice = map.voxel_of(Vector3d(0, 0, cfg.slice_height_m)).z();
  for (const Cell& cell : dec.cells()) {
    std::set<uint32_t> used;
    ASSERT_LE(cell.zones.size(), static_cast<size_t>(cfg.max_zones_per_cell));
    for (size_t i = 0; i < cell.zones.size(); ++i) {
      const Zone& z = cell.zones[i];
      EXPECT_EQ(z.id, cell.id * 10 + i);
      EXPECT_EQ(z.cell, cell.id);
      EXPECT_EQ(z.kind == ZoneKind::kFree, static_cast<int>(i) < cell.free_zone_count);
      EXPECT_GE(z.sample_count(), static_cast<size_t>(cfg.min_zone_samples));
      if (z.kind == ZoneKind::kUnknown) {
        EXPECT_GE(static_cast<double>(z.sample_count()), 0.1 * cell.sample_count);
      }
      if (i > 0 && cell.zones[i - 1].kind == z.kind) {
        EXPECT_GE(cell.zones[i - 1].sample_count(), z.sample_count());
      }
      EXPECT_TRUE(std::is_sorted(z.samples.begin(), z.samples.end()));
      EXPECT_TRUE(std::binary_search(z.samples.begin(), z.samples.end(),
                                     static_cast<uint32_t>(map.linear_index(z.centre_voxel))));
      for (uint32_t vi : z.samples) {
        const Vector3i v = map.voxel_of_index(vi);
        EXPECT_TRUE(cell.box.contains(v));
        EXPECT_EQ(v.x() % s, 0);
        EXPECT_EQ(v.y() % s, 0);
        if (cfg.two_d) {
          EXPECT_EQ(v.z(), slice);
        } else {
          EXPECT_EQ(v.z() % s, 0);
        }
        if (z.kind == ZoneKind::kFree) {
          EXPECT_TRUE(dec.is_free_sample(map, v));
          EXPECT_EQ(map.state(v), VoxelState::kFree);
        } else {
          EXPECT_EQ(map.state(v), VoxelState::kUnknown);
        }
        EXPECT_TRUE(used.insert(vi).second) << "zones of cell " << cell.id << " overlap";
        EXPECT_EQ(dec.zone_of(map.center_of(v)), z.id);
      }
    }
  }
}

bool same_zones(const SpaceDecomposition& a, const SpaceDecomposition& b, std::string* why) {
  if (a.cells().size() != b.cells().size()) return false;
  for (size_t c = 0; c < a.cells().size(); ++c) {
    const Cell& ca = a.cells()[c];
    const Cell& cb = b.cells()[c];
    if (ca.zones.size() != cb.zones.size() || ca.free_zone_count != cb.free_zone_count) {
      *why = "cell " + std::to_string(c) + " zone count";
      return false;
    }
    for (size_t i = 0; i < ca.zones.size(); ++i) {
      const Zone& za = ca.zones[i];
      const Zone& zb = cb.zones[i];
      if (za.id != zb.id || za.kind != zb.kind || za.samples != zb.samples ||
          za.centre_voxel != zb.centre_voxel) {
        *why = "zone " + std::to_string(za.id);
        return false;
      }
    }
  }
  return true;
}

void run_incremental(bool two_d, uint32_t seed) {
  const testing::ScanSequence seq = testing::make_scan_sequence(seed, 16.0, 9.0, 5, 7);
  VoxelMap map = std::move(VoxelMap::create(seq.map_config)).value();
  SpaceDecompositionConfig cfg;
  cfg.two_d = two_d;
  SpaceDecomposition inc = make_dec(map, cfg);
  rebuild(inc, map);  // all UNKNOWN
  size_t total_updated = 0;
  for (size_t f = 0; f < seq.frames.size(); ++f) {
    auto box = map.integrate_depth(seq.frames[f], seq.K, seq.poses[f]);
    ASSERT_TRUE(box.ok()) << box.error().message;
    map.update_esdf();
    auto updated = inc.update(map, box.value());
    ASSERT_TRUE(updated.ok()) << updated.error().message;
    total_updated += updated->size();
    EXPECT_TRUE(std::is_sorted(updated->begin(), updated->end()));
    SpaceDecomposition scratch = make_dec(map, cfg);
    rebuild(scratch, map);
    std::string why;
    EXPECT_TRUE(same_zones(inc, scratch, &why)) << "frame " << f << ": " << why;
    expect_zone_properties(inc, map);
  }
  // The scans are partial: some frames leave cells untouched, and zones exist.
  EXPECT_LT(total_updated, seq.frames.size() * inc.cells().size());
  EXPECT_GT(inc.zone_count(), inc.cells().size());
}

TEST(SpaceDecomposition, IncrementalEqualsFromScratch2D) {
  for (uint32_t seed : {1u, 2u, 3u}) run_incremental(true, seed);
}

TEST(SpaceDecomposition, IncrementalEqualsFromScratch3D) {
  for (uint32_t seed : {4u, 5u}) run_incremental(false, seed);
}

TEST(SpaceDecomposition, UpdateOnlyRelabelsTouchedCells) {
  VoxelMap map = corridor();
  SpaceDecomposition dec = make_dec(map);
  rebuild(dec, map);
  // A pillar in cell 2 (x in [12, 12.4)): cells 1..3 within the margin? Only 2.
  fill(map, Vector3d(12.0, 2.0, 0), Vector3d(12.4, 2.4, 3), VoxelState::kOccupied);
  map.update_esdf();
  VoxelBox box = testing::voxels_in(map, Vector3d(12.0, 2.0, 0), Vector3d(12.4, 2.4, 3));
  auto cells = dec.update(map, box);
  ASSERT_TRUE(cells.ok());
  EXPECT_EQ(cells.value(), (std::vector<CellId>{2}));
  EXPECT_LT(dec.cell(2).zones[0].sample_count(), 375u);
  EXPECT_EQ(dec.cell(1).zones[0].sample_count(), 375u);
  // Change within the clearance margin of the cell 1 / 2 boundary: both relabelled.
  fill(map, Vector3d(10.2, 2.0, 0), Vector3d(10.4, 2.2, 3), VoxelState::kOccupied);
  map.update_esdf();
  cells = dec.update(map, testing::voxels_in(map, Vector3d(10.2, 2.0, 0), Vector3d(10.4, 2.2, 3)));
  ASSERT_TRUE(cells.ok());
  EXPECT_EQ(cells.value(), (std::vector<CellId>{1, 2}));
  EXPECT_TRUE(dec.update(map, VoxelBox{}).value().empty());
}

TEST(SpaceDecomposition, Activation) {
  VoxelMap map = split_cell(0.8);  // two free zones in cell 0
  SpaceDecomposition dec = make_dec(map);
  rebuild(dec, map);
  const Cell& c = dec.cell(0);
  ASSERT_EQ(c.free_zone_count, 2);
  const ZoneId left = c.zones[0].id;
  const ZoneId right = c.zones[1].id;
  std::vector<ViewpointRef> vps{
      {7, Vector3d(1.0, 1.0, 1.0)},   // left room
      {8, Vector3d(1.0, 4.0, 1.0)},   // left room
      {9, Vector3d(4.0, 4.0, 1.0)},   // right room
      {10, Vector3d(9.0, 9.0, 1.0)},  // outside the task box
  };
  auto r = dec.activate(map, vps, {});
  ASSERT_TRUE(r.ok()) << r.error().message;
  // Both rooms are connected through the door for A* (no clearance), but the own room's
  // centre is cheaper.
  EXPECT_EQ(r->assignments[0], (std::vector<ZoneId>{left}));
  EXPECT_EQ(r->assignments[1], (std::vector<ZoneId>{left}));
  EXPECT_EQ(r->assignments[2], (std::vector<ZoneId>{right}));
  EXPECT_TRUE(r->assignments[3].empty());
  EXPECT_EQ(r->unassigned, 1);
  EXPECT_EQ(r->unreachable, 0);
  const Zone* zl = dec.zone(left);
  const Zone* zr = dec.zone(right);
  EXPECT_TRUE(zl->active);
  EXPECT_EQ(zl->frontier_ids, (std::vector<uint64_t>{7, 8}));
  // Mean (1.0, 2.5, 1.0) snapped to the nearest sample (even voxel indices, slice row).
  EXPECT_NEAR(zl->active_centre_m.x(), 1.05, 1e-9);
  EXPECT_NEAR(zl->active_centre_m.y(), 2.45, 1e-9);
  EXPECT_TRUE(zr->active);
  EXPECT_NEAR(zr->active_centre_m.x(), 4.05, 1e-9);

  // No viewpoints: free zones inactive.
  ASSERT_TRUE(dec.activate(map, {}, {}).ok());
  EXPECT_FALSE(dec.zone(left)->active);

  // Door closed: a viewpoint walled in a pocket reaches no zone centre -> every free zone.
  VoxelMap closed = split_cell(0.0);
  fill(closed, Vector3d(0.0, 0.0, 0), Vector3d(0.6, 0.6, 3), VoxelState::kOccupied);
  fill(closed, Vector3d(0.1, 0.1, 0), Vector3d(0.5, 0.5, 3), VoxelState::kFree);
  closed.update_esdf();
  SpaceDecomposition dc = make_dec(closed);
  rebuild(dc, closed);
  ASSERT_EQ(dc.cell(0).free_zone_count, 2);
  auto r2 = dc.activate(closed, {{1, Vector3d(0.3, 0.3, 1.0)}}, {});
  ASSERT_TRUE(r2.ok());
  EXPECT_EQ(r2->unreachable, 1);
  EXPECT_EQ(r2->assignments[0], (std::vector<ZoneId>{0, 1}));
  EXPECT_TRUE(dc.zone(0)->active);
  EXPECT_TRUE(dc.zone(1)->active);
}

TEST(SpaceDecomposition, ActivationInASingleFreeZoneCellNeedsNoSearch) {
  VoxelMap map = split_cell(2.0);  // a wide door: one free zone in cell 0
  SpaceDecomposition dec = make_dec(map);
  rebuild(dec, map);
  ASSERT_EQ(dec.cell(0).free_zone_count, 1);
  const ZoneId only = dec.cell(0).zones[0].id;
  auto r = dec.activate(map, {{3, Vector3d(1.0, 1.0, 1.0)}, {4, Vector3d(4.0, 4.0, 1.0)}}, {});
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->assignments[0], (std::vector<ZoneId>{only}));
  EXPECT_EQ(r->assignments[1], (std::vector<ZoneId>{only}));
  EXPECT_EQ(r->astar_expansions, 0u);
  EXPECT_EQ(dec.zone(only)->frontier_ids, (std::vector<uint64_t>{3, 4}));
}

TEST(SpaceDecomposition, UnknownZonesActiveUnlessHoles) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(5, 5, 3));
  fill_free(map);
  fill(map, Vector3d(1, 1, 0), Vector3d(3, 3, 3), VoxelState::kUnknown);
  map.update_esdf();
  SpaceDecomposition dec = make_dec(map);
  rebuild(dec, map);
  ASSERT_EQ(dec.cell(0).zones.size(), 2u);
  ASSERT_TRUE(dec.activate(map, {}, {}).ok());
  EXPECT_TRUE(dec.zone(1)->active);
  EXPECT_EQ(dec.zone(1)->active_centre_m, dec.zone(1)->centre_m);
  ASSERT_TRUE(dec.activate(map, {}, {1}).ok());
  EXPECT_FALSE(dec.zone(1)->active);
}

TEST(SpaceDecomposition, Errors) {
  VoxelMap map = corridor();
  SpaceDecomposition dec = make_dec(map);
  map.set_state(Vector3i(3, 3, 3), VoxelState::kOccupied);  // ESDF now pending
  EXPECT_FALSE(dec.rebuild(map).ok());
  map.update_esdf();
  EXPECT_TRUE(dec.rebuild(map).ok());
  VoxelMap other = make_map(Vector3d(0, 0, 0), Vector3d(10, 5, 3));
  EXPECT_FALSE(dec.rebuild(other).ok());
  EXPECT_FALSE(dec.activate(other, {}, {}).ok());
  SpaceDecompositionConfig bad;
  bad.max_zones_per_cell = 11;
  EXPECT_FALSE(SpaceDecomposition::create(bad, map).ok());
  bad = SpaceDecompositionConfig{};
  bad.slice_height_m = 7.0;  // above the 3 m box
  EXPECT_FALSE(SpaceDecomposition::create(bad, map).ok());
  bad = SpaceDecompositionConfig{};
  bad.astar.time_budget_s = 0.01;  // needs a clock: not allowed (deterministic)
  EXPECT_FALSE(SpaceDecomposition::create(bad, map).ok());
  // Non-finite viewpoints are unassigned, not an error.
  auto r = dec.activate(map, {{1, Vector3d(std::numeric_limits<double>::quiet_NaN(), 0, 0)}}, {});
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->unassigned, 1);
}

}  // namespace
}  // namespace sage::planning
