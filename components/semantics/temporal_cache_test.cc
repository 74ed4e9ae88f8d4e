#include "components/semantics/temporal_cache.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <map>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "components/common/frames.h"
#include "components/mapping/testing/reference_voxel_map.h"
#include "components/semantics/depth_frame.h"

namespace sage::semantics {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;
using Eigen::Vector3i;
using mapping::VoxelMap;
using mapping::VoxelMapConfig;
using mapping::VoxelState;

// ---------------------------------------------------------------- oracles (test only)

// Parameter interval [lo, hi] of A + t D (t in [0, 1]) inside the closed box [lo_b, hi_b]
// (grid units); empty when lo > hi.
std::pair<double, double> slab(const Vector3d& A, const Vector3d& D, const Vector3d& lo_b,
                               const Vector3d& hi_b) {
  double lo = 0.0, hi = 1.0;
  for (int a = 0; a < 3; ++a) {
    if (D[a] == 0.0) {
      if (A[a] < lo_b[a] || A[a] > hi_b[a]) return {1.0, 0.0};
      continue;
    }
    double ta = (lo_b[a] - A[a]) / D[a], tb = (hi_b[a] - A[a]) / D[a];
    if (ta > tb) std::swap(ta, tb);
    lo = std::max(lo, ta);
    hi = std::min(hi, tb);
  }
  return {lo, hi};
}

struct SlabVoxel {
  Vector3i v;
  double t_lo;
  double length_vox;
};

// Every grid voxel the segment crosses, with its crossing length (grid units), by testing
// every voxel of the segment's bounding box; sorted by entry parameter.
std::vector<SlabVoxel> slab_voxels(const VoxelGrid& g, const Vector3d& a_m, const Vector3d& b_m) {
  const Vector3d A = (a_m - g.origin_m) / g.resolution_m;
  const Vector3d B = (b_m - g.origin_m) / g.resolution_m;
  const Vector3d D = B - A;
  Vector3i lo, hi;
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::max(0, static_cast<int>(std::floor(std::min(A[a], B[a]))) - 1);
    hi[a] = std::min(g.dims[a] - 1, static_cast<int>(std::floor(std::max(A[a], B[a]))) + 1);
  }
  std::vector<SlabVoxel> out;
  for (int k = lo.z(); k <= hi.z(); ++k) {
    for (int j = lo.y(); j <= hi.y(); ++j) {
      for (int i = lo.x(); i <= hi.x(); ++i) {
        const Vector3d b0(i, j, k);
        auto [t0, t1] = slab(A, D, b0, b0 + Vector3d::Ones());
        if (t1 < t0) continue;
        out.push_back({Vector3i(i, j, k), t0, (t1 - t0) * D.norm()});
      }
    }
  }
  std::sort(out.begin(), out.end(),
            [](const SlabVoxel& x, const SlabVoxel& y) { return x.t_lo < y.t_lo; });
  return out;
}

std::vector<Vector3i> dda(const VoxelGrid& g, const Vector3d& a, const Vector3d& b) {
  std::vector<Vector3i> out;
  const size_t n = for_each_segment_voxel(g, a, b, [&](const Vector3i& v, size_t idx) {
    EXPECT_EQ(idx, g.linear_index(v));
    out.push_back(v);
  });
  EXPECT_EQ(n, out.size());
  return out;
}

using Key = std::tuple<int, int, int>;
Key key(const Vector3i& v) { return {v.x(), v.y(), v.z()}; }

// ---------------------------------------------------------------- fixtures

VoxelMap make_map(const Vector3d& lo, const Vector3d& hi, double res) {
  VoxelMapConfig cfg;
  cfg.resolution_m = res;
  cfg.box_min_m = lo;
  cfg.box_max_m = hi;
  auto r = VoxelMap::create(cfg);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return std::move(r).value();
}

TemporalCache make_cache(const TemporalCacheConfig& cfg = {}) {
  auto r = TemporalCache::create(cfg);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return std::move(r).value();
}

std::vector<float> unit(std::vector<float> v) {
  EXPECT_TRUE(clip::l2_normalize(v));
  return v;
}

// A rows x cols grid over a width x height image (full-frame crop); patch i gets
// embeddings[i].
std::shared_ptr<clip::PatchEmbeddings> make_patches(const std::vector<std::vector<float>>& emb,
                                                    uint32_t rows, uint32_t cols, uint32_t width,
                                                    uint32_t height,
                                                    const std::string& model = "test-model") {
  auto p = std::make_shared<clip::PatchEmbeddings>();
  p->model_id = model;
  p->feature_type = "oracle";
  p->rows = rows;
  p->cols = cols;
  p->dim = static_cast<uint32_t>(emb.at(0).size());
  p->image_width = width;
  p->image_height = height;
  p->crop = {0.0f, 0.0f, static_cast<float>(width), static_cast<float>(height)};
  p->global = emb.at(0);
  for (uint32_t i = 0; i < rows * cols; ++i) {
    const std::vector<float>& e = emb.at(i % emb.size());
    p->patches.insert(p->patches.end(), e.begin(), e.end());
  }
  return p;
}

// Optical frame at `from` whose +z axis points at `to`.
Isometry3d look_at(const Vector3d& from, const Vector3d& to) {
  const Vector3d z = (to - from).normalized();
  const Vector3d helper = std::abs(z.z()) < 0.9 ? Vector3d::UnitZ() : Vector3d::UnitX();
  const Vector3d x = helper.cross(z).normalized();
  const Vector3d y = z.cross(x);
  Isometry3d T = Isometry3d::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = from;
  return T;
}

// A 1x1 depth frame whose only ray runs from `from` to `to`.
DepthFrame ray_frame(const Vector3d& from, const Vector3d& to) {
  DepthFrame f;
  f.depth = common::Image::create(1, 1, common::Encoding::kDepth32FC1);
  f.depth.set<float>(0, 0, static_cast<float>((to - from).norm()));
  f.depth_K = {1, 1, 1.0, 1.0, 0.0, 0.0};
  f.color_K = f.depth_K;
  f.T_world_depth = look_at(from, to);
  return f;
}

void add_ray(TemporalCache& cache, const VoxelMap& map, const Vector3d& from, const Vector3d& to,
             const std::vector<float>& e, const std::string& model = "test-model") {
  auto r = cache.add_frame(make_patches({e}, 1, 1, 1, 1, model), ray_frame(from, to), map);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->rays, 1);
}

// Every voxel's reference, for "unchanged" checks.
std::vector<int64_t> snapshot(const TemporalCache& cache, const VoxelMap& map) {
  std::vector<int64_t> out;
  for (size_t i = 0; i < map.voxel_count(); ++i) {
    auto r = cache.ref_at(map.voxel_of_index(i));
    out.push_back(r ? (static_cast<int64_t>(r->frame_seq) << 16 | r->patch) : -1);
  }
  return out;
}

planning::Frontier make_frontier(planning::FrontierId id, std::vector<Vector3i> voxels) {
  planning::Frontier f;
  f.id = id;
  f.voxels = std::move(voxels);
  return f;
}

void expect_vec_near(const std::vector<float>& got, const std::vector<double>& want,
                     double tol = 1e-6) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_NEAR(static_cast<double>(got[i]), want[i], tol) << "component " << i;
  }
}

std::vector<double> normalised(std::vector<double> v) {
  double n = 0.0;
  for (double x : v) n += x * x;
  n = std::sqrt(n);
  for (double& x : v) x /= n;
  return v;
}

class FakeObjects : public ObjectEmbeddingSource {
 public:
  std::vector<std::vector<float>> objects;
  mutable std::vector<std::tuple<Vector3d, Vector3d, double>> calls;
  std::vector<std::span<const float>> embeddings_near_segment(const Vector3d& a, const Vector3d& b,
                                                              double radius_m) const override {
    calls.emplace_back(a, b, radius_m);
    std::vector<std::span<const float>> out;
    for (const auto& o : objects) out.emplace_back(o.data(), o.size());
    return out;
  }
};

const std::vector<float> kE1{1, 0, 0, 0}, kE2{0, 1, 0, 0}, kE3{0, 0, 1, 0}, kE4{0, 0, 0, 1};

// ---------------------------------------------------------------- DepthFrame

TEST(DepthFrameTest, ValidateNamesTheProblem) {
  DepthFrame f;
  f.depth = common::Image::create(4, 3, common::Encoding::kDepth16UC1);
  f.depth_K = {4, 3, 2.0, 2.0, 1.5, 1.0};
  f.color_K = f.depth_K;
  EXPECT_TRUE(f.validate().ok());

  DepthFrame g = f;
  g.depth = common::Image::create(4, 3, common::Encoding::kMono8);
  EXPECT_NE(g.validate().error().message.find("not 16UC1 or 32FC1"), std::string::npos);
  g = f;
  g.depth_K.width = 5;
  EXPECT_NE(g.validate().error().message.find("!= depth_K"), std::string::npos);
  g = f;
  g.T_world_depth.translation().x() = std::nan("");
  EXPECT_NE(g.validate().error().message.find("T_world_depth is not finite"), std::string::npos);
  g = f;
  g.T_color_depth.linear() *= 2.0;
  EXPECT_NE(g.validate().error().message.find("T_color_depth rotation"), std::string::npos);
  g = f;
  g.color_K.fx = 0.0;
  EXPECT_NE(g.validate().error().message.find("color_K"), std::string::npos);
}

TEST(DepthFrameTest, DepthDecoding) {
  DepthFrame f;
  f.depth = common::Image::create(3, 1, common::Encoding::kDepth16UC1);
  f.depth.set<uint16_t>(0, 0, 1234);
  f.depth.set<uint16_t>(1, 0, 0);
  EXPECT_DOUBLE_EQ(*f.depth_at(0, 0), 1.234);
  EXPECT_FALSE(f.depth_at(1, 0));
  EXPECT_FALSE(f.depth_at(3, 0));  // outside
  f.depth = common::Image::create(3, 1, common::Encoding::kDepth32FC1);
  f.depth.set<float>(0, 0, 2.5f);
  f.depth.set<float>(1, 0, std::nanf(""));
  f.depth.set<float>(2, 0, -1.0f);
  EXPECT_DOUBLE_EQ(*f.depth_at(0, 0), 2.5);
  EXPECT_FALSE(f.depth_at(1, 0));
  EXPECT_FALSE(f.depth_at(2, 0));
}

TEST(DepthFrameTest, PixelToPatchSameCameraAndCentreCrop) {
  DepthFrame f;
  f.depth = common::Image::create(640, 480, common::Encoding::kDepth16UC1);
  f.depth_K = {640, 480, 320.0, 320.0, 319.5, 239.5};
  f.color_K = f.depth_K;
  auto p = make_patches({kE1}, 7, 7, 640, 480);
  p->crop = clip::grid_crop(640, 480, clip::CropMode::kCenter);  // x 80 .. 560, 480 wide
  ASSERT_TRUE(f.check_patches(*p).ok());
  // Pixel u covers [u, u + 1) in edge coordinates; col = floor((u + 0.5 - 80) * 7 / 480).
  for (uint32_t u = 0; u < 640; u += 7) {
    for (uint32_t v = 0; v < 480; v += 11) {
      const double x = u + 0.5 - 80.0, y = v + 0.5;
      std::optional<uint32_t> want;
      if (x >= 0 && x < 480) {
        want = static_cast<uint32_t>(std::floor(y * 7 / 480)) * 7 +
               static_cast<uint32_t>(std::floor(x * 7 / 480));
      }
      EXPECT_EQ(f.pixel_to_patch(u, v, 2.0, *p), want) << u << "," << v;
    }
  }
  // Edges of the crop: u = 79 is outside (covers [79, 80)), u = 80 is column 0, 559 col 6.
  EXPECT_FALSE(f.pixel_to_patch(79, 100, 1.0, *p));
  EXPECT_EQ(f.pixel_to_patch(80, 0, 1.0, *p), 0u);
  EXPECT_EQ(f.pixel_to_patch(559, 479, 1.0, *p), 48u);
  EXPECT_FALSE(f.pixel_to_patch(560, 100, 1.0, *p));
}

TEST(DepthFrameTest, PixelToPatchWithBaselineAndOtherColourCamera) {
  DepthFrame f;
  f.depth = common::Image::create(100, 80, common::Encoding::kDepth16UC1);
  f.depth_K = {100, 80, 50.0, 50.0, 49.5, 39.5};
  f.color_K = {200, 160, 100.0, 100.0, 99.5, 79.5};
  // Colour camera 0.1 m to the right of the depth camera (+x optical): a point at depth z
  // appears fx_c * 0.1 / z px further left.
  f.T_color_depth = Isometry3d::Identity();
  f.T_color_depth.translation() = Vector3d(-0.1, 0.0, 0.0);
  auto p = make_patches({kE1}, 4, 5, 200, 160);
  ASSERT_TRUE(f.check_patches(*p).ok());
  for (double z : {0.5, 1.0, 4.0}) {
    for (uint32_t u = 0; u < 100; u += 9) {
      for (uint32_t v = 0; v < 80; v += 7) {
        const Vector3d pd((u - 49.5) / 50.0 * z, (v - 39.5) / 50.0 * z, z);
        const double uc = 100.0 * (pd.x() - 0.1) / z + 99.5, vc = 100.0 * pd.y() / z + 79.5;
        const double gx = (uc + 0.5) * 5 / 200, gy = (vc + 0.5) * 4 / 160;
        std::optional<uint32_t> want;
        if (gx >= 0 && gx < 5 && gy >= 0 && gy < 4) {
          want = static_cast<uint32_t>(gy) * 5 + static_cast<uint32_t>(gx);
        }
        EXPECT_EQ(f.pixel_to_patch(u, v, z, *p), want) << u << "," << v << " z " << z;
      }
    }
  }
  // Behind the colour camera.
  f.T_color_depth.translation() = Vector3d(0.0, 0.0, -5.0);
  EXPECT_FALSE(f.pixel_to_patch(50, 40, 1.0, *p));
  // point_world follows T_world_depth.
  f.T_world_depth = look_at(Vector3d(1, 2, 3), Vector3d(2, 2, 3));
  EXPECT_TRUE((f.point_world(49.5, 39.5, 2.0) - Vector3d(3, 2, 3)).norm() < 1e-12);
}

TEST(DepthFrameTest, CheckPatchesRejectsMismatches) {
  DepthFrame f;
  f.depth = common::Image::create(10, 10, common::Encoding::kDepth16UC1);
  f.depth_K = {10, 10, 5.0, 5.0, 4.5, 4.5};
  f.color_K = f.depth_K;
  auto p = make_patches({kE1}, 2, 2, 10, 10);
  EXPECT_TRUE(f.check_patches(*p).ok());
  auto q = std::make_shared<clip::PatchEmbeddings>(*p);
  q->rows = 0;
  EXPECT_NE(f.check_patches(*q).error().message.find("empty grid"), std::string::npos);
  q = std::make_shared<clip::PatchEmbeddings>(*p);
  q->image_width = 20;
  EXPECT_NE(f.check_patches(*q).error().message.find("!= color_K"), std::string::npos);
  q = std::make_shared<clip::PatchEmbeddings>(*p);
  q->crop.width = 11;
  EXPECT_NE(f.check_patches(*q).error().message.find("crop"), std::string::npos);
  q = std::make_shared<clip::PatchEmbeddings>(*p);
  q->patches.pop_back();
  EXPECT_NE(f.check_patches(*q).error().message.find("values"), std::string::npos);
}

// ---------------------------------------------------------------- DDA

TEST(SegmentTraversalTest, HandBuiltCases) {
  const VoxelGrid g{Vector3d(0, 0, 0), Vector3i(8, 8, 8), 1.0};
  // Along +x from a voxel centre to another: exactly the row.
  std::vector<Vector3i> want;
  for (int i = 0; i <= 4; ++i) want.emplace_back(i, 1, 1);
  EXPECT_EQ(dda(g, Vector3d(0.5, 1.5, 1.5), Vector3d(4.5, 1.5, 1.5)), want);
  // Reversed.
  std::reverse(want.begin(), want.end());
  EXPECT_EQ(dda(g, Vector3d(4.5, 1.5, 1.5), Vector3d(0.5, 1.5, 1.5)), want);
  // Clipped at both ends of the box.
  std::vector<Vector3i> row;
  for (int i = 0; i < 8; ++i) row.emplace_back(i, 2, 3);
  EXPECT_EQ(dda(g, Vector3d(-5, 2.5, 3.5), Vector3d(20, 2.5, 3.5)), row);
  // Exact diagonal through voxel corners: only the diagonal voxels (corners are stepped over).
  EXPECT_EQ(dda(g, Vector3d(1, 1, 1), Vector3d(4, 4, 4)),
            (std::vector<Vector3i>{{1, 1, 1}, {2, 2, 2}, {3, 3, 3}}));
  // Ends exactly on a face: the voxel beyond is only touched at the end point.
  EXPECT_EQ(dda(g, Vector3d(0.5, 0.5, 0.5), Vector3d(2.0, 0.5, 0.5)),
            (std::vector<Vector3i>{{0, 0, 0}, {1, 0, 0}}));
  // Starts exactly on a face moving down: the lower voxel.
  EXPECT_EQ(dda(g, Vector3d(3.0, 0.5, 0.5), Vector3d(1.5, 0.5, 0.5)),
            (std::vector<Vector3i>{{2, 0, 0}, {1, 0, 0}}));
  // Outside the box, along a face of the box, degenerate, non-finite.
  EXPECT_TRUE(dda(g, Vector3d(-1, -1, -1), Vector3d(-2, 5, 5)).empty());
  EXPECT_TRUE(dda(g, Vector3d(8, 1, 1), Vector3d(8, 5, 5)).empty());
  EXPECT_TRUE(dda(g, Vector3d(2.5, 2.5, 2.5), Vector3d(2.5, 2.5, 2.5)).empty());
  EXPECT_TRUE(dda(g, Vector3d(std::nan(""), 1, 1), Vector3d(2, 2, 2)).empty());
}

// Random segments against (a) the slab oracle: the same voxels in the same order, and
// (b) a fine-step sampler: every sampled voxel is visited, and every visited voxel the
// sampler missed is crossed over less than two sample steps.
TEST(SegmentTraversalTest, MatchesSlabOracleAndFineSampler) {
  std::mt19937 rng(1234);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const std::vector<VoxelGrid> grids = {
      {Vector3d(0, 0, 0), Vector3i(12, 9, 7), 1.0},
      {Vector3d(-2.0, -1.5, 0.0), Vector3i(20, 16, 10), 0.25},
      {Vector3d(-10.3, 4.7, -0.9), Vector3i(31, 17, 23), 0.137},
  };
  int checked = 0, sampler_misses = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const int kind = trial % 6;
    // Integer starts and exact diagonals on the unit grid (exact in binary), else any grid.
    const VoxelGrid& g = kind == 2 || kind == 3 ? grids[0] : grids[trial / 6 % grids.size()];
    const Vector3d n = g.dims.cast<double>();
    auto rand_point = [&] {
      Vector3d p;
      for (int a = 0; a < 3; ++a) p[a] = -3.0 + u01(rng) * (n[a] + 6.0);
      return p;
    };
    Vector3d A = rand_point(), B = rand_point();  // grid units
    if (kind == 1) B[trial % 3] = A[trial % 3];   // parallel to a face
    if (kind == 2) A = A.array().round();         // integer start (on faces / edges / corners)
    if (kind == 3) {                              // exact diagonal through edges / corners
      A = A.array().round();
      const double s = std::round(2.0 + u01(rng) * 5.0) * (u01(rng) < 0.5 ? -1.0 : 1.0);
      B = A + Vector3d(s, s, trial % 2 ? s : 0.0);
    }
    const Vector3d a_m = g.origin_m + A * g.resolution_m, b_m = g.origin_m + B * g.resolution_m;
    const std::vector<Vector3i> got = dda(g, a_m, b_m);

    std::vector<Vector3i> want;
    std::map<Key, double> length;
    for (const SlabVoxel& s : slab_voxels(g, a_m, b_m)) {
      length[key(s.v)] = s.length_vox;
      if (s.length_vox > 1e-9) want.push_back(s.v);
    }
    ASSERT_EQ(got, want) << "trial " << trial;

    const int kSamples = 100000;
    const Vector3d Ag = (a_m - g.origin_m) / g.resolution_m;
    const Vector3d Dg = (b_m - a_m) / g.resolution_m;
    std::set<Key> sampled;
    for (int s = 0; s < kSamples; ++s) {
      const Vector3d p = Ag + (s + 0.5) / kSamples * Dg;
      const Vector3i v(static_cast<int>(std::floor(p.x())), static_cast<int>(std::floor(p.y())),
                       static_cast<int>(std::floor(p.z())));
      if (g.contains(v)) sampled.insert(key(v));
    }
    const std::set<Key> visited = [&] {
      std::set<Key> k;
      for (const Vector3i& v : got) k.insert(key(v));
      return k;
    }();
    for (const Key& k : sampled) EXPECT_TRUE(visited.count(k)) << "trial " << trial;
    for (const Key& k : visited) {
      if (sampled.count(k)) continue;
      ++sampler_misses;
      EXPECT_LT(length[k], 2.0 * Dg.norm() / kSamples) << "trial " << trial;
    }
    ++checked;
  }
  EXPECT_EQ(checked, 600);
  std::printf("[ info ] DDA: 600 segments, %d voxels crossed over < 2 sample steps\n",
              sampler_misses);
}

// ---------------------------------------------------------------- add_frame

TEST(TemporalCacheTest, ConfigIsValidated) {
  EXPECT_TRUE(TemporalCache::create({}).ok());
  TemporalCacheConfig c;
  c.pixel_stride = 0;
  EXPECT_FALSE(TemporalCache::create(c).ok());
  c = {};
  c.min_range_m = 6.0;
  EXPECT_FALSE(TemporalCache::create(c).ok());
  c = {};
  c.object_fallback_confidence = 1.5;
  EXPECT_FALSE(TemporalCache::create(c).ok());
  FrontierEmbeddingStoreConfig s;
  s.max_changed_fraction = -0.1;
  EXPECT_FALSE(FrontierEmbeddingStore::create(s).ok());
}

TEST(TemporalCacheTest, EveryVoxelAlongTheRayIncludingFreeGetsAReference) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(8, 8, 8), 1.0);
  map.set_state(mapping::VoxelBox{Vector3i(0, 0, 0), Vector3i(3, 7, 7)}, VoxelState::kFree);
  map.set_state(Vector3i(4, 1, 1), VoxelState::kOccupied);
  TemporalCache cache = make_cache();
  add_ray(cache, map, Vector3d(0.5, 1.5, 1.5), Vector3d(4.5, 1.5, 1.5), kE1);
  EXPECT_EQ(cache.entry_count(), 5u);
  for (int i = 0; i <= 4; ++i) {
    std::span<const float> e = cache.embedding_at(Vector3i(i, 1, 1));
    ASSERT_EQ(e.size(), 4u) << i;
    EXPECT_EQ(std::vector<float>(e.begin(), e.end()), kE1);
    EXPECT_EQ(cache.ref_at(Vector3i(i, 1, 1))->frame_seq, 0u);
  }
  EXPECT_TRUE(cache.embedding_at(Vector3i(5, 1, 1)).empty());  // beyond the end point
  EXPECT_TRUE(cache.embedding_at(Vector3i(2, 2, 1)).empty());
  EXPECT_TRUE(cache.embedding_at(Vector3i(-1, 1, 1)).empty());
  // A later ray through the same voxels replaces their references.
  add_ray(cache, map, Vector3d(2.5, 0.5, 1.5), Vector3d(2.5, 3.5, 1.5), kE2);
  EXPECT_EQ(cache.entry_count(), 8u);
  EXPECT_EQ(cache.ref_at(Vector3i(2, 1, 1))->frame_seq, 1u);
  EXPECT_EQ(cache.embedding_at(Vector3i(2, 1, 1))[1], 1.0f);
  EXPECT_EQ(cache.embedding_at(Vector3i(1, 1, 1))[0], 1.0f);
}

TEST(TemporalCacheTest, RaysAreShortenedToMaxRangeAndShortRaysSkipped) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(20, 4, 4), 1.0);
  TemporalCacheConfig cfg;
  cfg.max_range_m = 3.0;
  cfg.min_range_m = 0.5;
  TemporalCache cache = make_cache(cfg);
  auto r = cache.add_frame(make_patches({kE1}, 1, 1, 1, 1),
                           ray_frame(Vector3d(0.5, 1.5, 1.5), Vector3d(15.5, 1.5, 1.5)), map);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->clipped_rays, 1);
  EXPECT_EQ(cache.entry_count(), 4u);  // x in [0.5, 3.5]: voxels 0..3
  EXPECT_FALSE(cache.embedding_at(Vector3i(3, 1, 1)).empty());
  EXPECT_TRUE(cache.embedding_at(Vector3i(4, 1, 1)).empty());
  r = cache.add_frame(make_patches({kE1}, 1, 1, 1, 1),
                      ray_frame(Vector3d(5.5, 1.5, 1.5), Vector3d(5.9, 1.5, 1.5)), map);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->no_depth, 1);
  EXPECT_EQ(r->rays, 0);
  EXPECT_EQ(cache.entry_count(), 4u);
}

// A room scene, two frames with a colour camera that differs from the depth camera, against
// a replay oracle (own projection, slab traversal, last write wins).
TEST(TemporalCacheTest, MatchesReplayOracleOnRoomScene) {
  VoxelMap map = make_map(Vector3d(-1.0, -1.0, 0.0), Vector3d(5.0, 5.0, 3.0), 0.2);
  const VoxelGrid g = VoxelGrid::of(map);
  mapping::testing::Scene scene;
  scene.room = mapping::testing::Box{Vector3d(-0.63, -0.71, 0.07), Vector3d(4.37, 4.41, 2.83)};
  scene.solids.push_back({Vector3d(2.11, 1.33, 0.07), Vector3d(2.87, 2.29, 1.13)});
  TemporalCacheConfig cfg;
  cfg.pixel_stride = 3;
  cfg.max_range_m = 3.3;
  TemporalCache cache = make_cache(cfg);

  std::vector<std::vector<float>> emb;
  std::mt19937 rng(7);
  std::normal_distribution<float> nd(0.0f, 1.0f);
  for (int i = 0; i < 20; ++i) emb.push_back(unit({nd(rng), nd(rng), nd(rng), nd(rng), nd(rng)}));

  std::map<Key, std::pair<uint32_t, uint32_t>> oracle;  // voxel -> (seq, patch)
  const std::vector<std::pair<Vector3d, Vector3d>> poses = {
      {Vector3d(0.2, 0.3, 1.2), Vector3d(3.0, 2.0, 0.8)},
      {Vector3d(1.1, 3.2, 1.9), Vector3d(2.4, 0.5, 0.6)},
  };
  for (uint32_t seq = 0; seq < poses.size(); ++seq) {
    DepthFrame f;
    f.depth_K = {60, 45, 30.0, 30.0, 29.5, 22.0};
    f.T_world_depth = look_at(poses[seq].first, poses[seq].second);
    f.depth = mapping::testing::render_depth(scene, f.depth_K, f.T_world_depth);
    if (seq == 1) f.depth = mapping::testing::to_16uc1(f.depth);
    f.color_K = {80, 60, 44.0, 44.0, 40.2, 29.7};
    f.T_color_depth = Isometry3d::Identity();
    f.T_color_depth.linear() = Eigen::AngleAxisd(0.05, Vector3d::UnitY()).toRotationMatrix();
    f.T_color_depth.translation() = Vector3d(0.04, -0.01, 0.0);
    auto patches = make_patches(emb, 4, 5, 80, 60);
    patches->crop = {6.0f, 3.0f, 70.0f, 52.0f};
    ASSERT_TRUE(cache.add_frame(patches, f, map).ok());

    for (uint32_t v = 0; v < 45; v += 3) {
      for (uint32_t u = 0; u < 60; u += 3) {
        const std::optional<double> z = f.depth_at(u, v);
        if (!z) continue;
        Vector3d p((u - 29.5) / 30.0 * *z, (v - 22.0) / 30.0 * *z, *z);
        const double range = p.norm();
        if (range < cfg.min_range_m) continue;
        const Vector3d pc = f.T_color_depth * p;
        if (pc.z() <= 0) continue;
        const double gx = (44.0 * pc.x() / pc.z() + 40.2 + 0.5 - 6.0) * 5 / 70.0;
        const double gy = (44.0 * pc.y() / pc.z() + 29.7 + 0.5 - 3.0) * 4 / 52.0;
        if (!(gx >= 0 && gx < 5 && gy >= 0 && gy < 4)) continue;
        const uint32_t patch = static_cast<uint32_t>(gy) * 5 + static_cast<uint32_t>(gx);
        if (range > cfg.max_range_m) p *= cfg.max_range_m / range;
        const Vector3d a = f.T_world_depth.translation(), b = f.T_world_depth * p;
        for (const SlabVoxel& s : slab_voxels(g, a, b)) {
          if (s.length_vox > 1e-9) oracle[key(s.v)] = {seq, patch};
        }
      }
    }
  }
  ASSERT_GT(oracle.size(), 500u);
  EXPECT_EQ(cache.entry_count(), oracle.size());
  size_t mismatches = 0;
  for (size_t i = 0; i < map.voxel_count(); ++i) {
    const Vector3i v = map.voxel_of_index(i);
    const auto r = cache.ref_at(v);
    const auto it = oracle.find(key(v));
    if (it == oracle.end()) {
      mismatches += r.has_value();
    } else {
      mismatches += !r || r->frame_seq != it->second.first || r->patch != it->second.second;
    }
  }
  EXPECT_EQ(mismatches, 0u);
}

TEST(TemporalCacheTest, EntriesAreReferencesNotCopies) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(8, 8, 8), 0.1);
  auto run = [&](uint32_t dim, size_t* entries) {
    TemporalCache cache = make_cache();
    std::vector<float> e(dim, 0.0f);
    e[0] = 1.0f;
    auto patches = make_patches({e}, 1, 1, 1, 1);
    EXPECT_TRUE(
        cache.add_frame(patches, ray_frame(Vector3d(0.05, 0.05, 0.05), Vector3d(4, 5, 3)), map)
            .ok());
    // The entry points into the frame's own storage.
    const std::span<const float> got = cache.embedding_at(Vector3i(0, 0, 0));
    EXPECT_EQ(got.data(), patches->patches.data());
    EXPECT_EQ(got.size(), dim);
    *entries = cache.entry_count();
    return cache.table_bytes();
  };
  size_t n8 = 0, n512 = 0;
  const size_t b8 = run(8, &n8), b512 = run(512, &n512);
  EXPECT_EQ(n8, n512);
  EXPECT_EQ(b8, b512);  // independent of the embedding dimension
  EXPECT_GT(n8, 60u);
  EXPECT_LE(b8, std::max<size_t>(1024 * 8, n8 * 32));  // <= 32 bytes per entry (load >= 1/4)
}

TEST(TemporalCacheTest, ResetDropsEverythingAndReleasesFrames) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(8, 8, 8), 1.0);
  TemporalCache cache = make_cache();
  auto patches = make_patches({kE1}, 1, 1, 1, 1);
  ASSERT_TRUE(
      cache.add_frame(patches, ray_frame(Vector3d(0.5, 1.5, 1.5), Vector3d(4.5, 1.5, 1.5)), map)
          .ok());
  EXPECT_EQ(patches.use_count(), 2);
  EXPECT_GT(cache.footprint_bytes(), cache.table_bytes());
  cache.reset();
  EXPECT_EQ(patches.use_count(), 1);
  EXPECT_EQ(cache.entry_count(), 0u);
  EXPECT_EQ(cache.frame_count(), 0u);
  EXPECT_EQ(cache.dim(), 0u);
  EXPECT_TRUE(cache.model_id().empty());
  EXPECT_FALSE(cache.layout().has_value());
  EXPECT_TRUE(cache.embedding_at(Vector3i(1, 1, 1)).empty());
  // After reset another model and another map layout are accepted.
  VoxelMap other = make_map(Vector3d(0, 0, 0), Vector3d(4, 4, 4), 0.5);
  ASSERT_TRUE(cache
                  .add_frame(make_patches({{0, 1}}, 1, 1, 1, 1, "other"),
                             ray_frame(Vector3d(0.25, 0.25, 0.25), Vector3d(2.25, 0.25, 0.25)),
                             other)
                  .ok());
  EXPECT_EQ(cache.dim(), 2u);
  EXPECT_EQ(cache.entry_count(), 5u);
}

TEST(TemporalCacheTest, OldestFrameIsDroppedBeyondMaxFrames) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(8, 8, 8), 1.0);
  TemporalCacheConfig cfg;
  cfg.max_frames = 2;
  TemporalCache cache = make_cache(cfg);
  auto p0 = make_patches({kE1}, 1, 1, 1, 1);
  ASSERT_TRUE(
      cache.add_frame(p0, ray_frame(Vector3d(0.5, 1.5, 1.5), Vector3d(4.5, 1.5, 1.5)), map).ok());
  add_ray(cache, map, Vector3d(0.5, 3.5, 1.5), Vector3d(4.5, 3.5, 1.5), kE2);
  EXPECT_FALSE(cache.embedding_at(Vector3i(2, 1, 1)).empty());
  auto r = cache.add_frame(make_patches({kE3}, 1, 1, 1, 1),
                           ray_frame(Vector3d(2.5, 1.5, 0.5), Vector3d(2.5, 1.5, 4.5)), map);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->dropped_frame);
  EXPECT_EQ(p0.use_count(), 1);  // released
  EXPECT_EQ(cache.frame_count(), 2u);
  EXPECT_EQ(cache.frames_since_reset(), 3u);
  EXPECT_TRUE(cache.embedding_at(Vector3i(1, 1, 1)).empty());  // frame 0's: gone
  EXPECT_EQ(cache.embedding_at(Vector3i(2, 1, 1))[2], 1.0f);   // overwritten by frame 2
  EXPECT_EQ(cache.embedding_at(Vector3i(1, 3, 1))[1], 1.0f);   // frame 1's: still there
}

TEST(TemporalCacheTest, BadInputIsRejectedAndLeavesTheCacheUnchanged) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(8, 8, 8), 1.0);
  TemporalCache cache = make_cache();
  add_ray(cache, map, Vector3d(0.5, 1.5, 1.5), Vector3d(4.5, 1.5, 1.5), kE1);
  const std::vector<int64_t> before = snapshot(cache, map);
  const size_t footprint = cache.footprint_bytes();
  const DepthFrame good = ray_frame(Vector3d(0.5, 5.5, 5.5), Vector3d(6.5, 5.5, 5.5));
  auto expect_rejected = [&](std::shared_ptr<const clip::PatchEmbeddings> p, const DepthFrame& f,
                             const VoxelMap& m, const std::string& what) {
    auto r = cache.add_frame(std::move(p), f, m);
    ASSERT_FALSE(r.ok()) << what;
    EXPECT_NE(r.error().message.find(what), std::string::npos) << r.error().message;
    EXPECT_EQ(snapshot(cache, map), before) << what;
    EXPECT_EQ(cache.frames_since_reset(), 1u);
    EXPECT_EQ(cache.footprint_bytes(), footprint);
  };
  expect_rejected(nullptr, good, map, "null patch");
  DepthFrame f = good;
  f.T_world_depth.translation().y() = std::nan("");
  expect_rejected(make_patches({kE1}, 1, 1, 1, 1), f, map, "not finite");
  f = good;
  f.depth = common::Image::create(1, 1, common::Encoding::kMono16);
  expect_rejected(make_patches({kE1}, 1, 1, 1, 1), f, map, "not 16UC1 or 32FC1");
  auto zero_grid = make_patches({kE1}, 1, 1, 1, 1);
  zero_grid->rows = 0;
  zero_grid->patches.clear();
  expect_rejected(zero_grid, good, map, "empty grid");
  auto not_unit = make_patches({{2, 0, 0, 0}}, 1, 1, 1, 1);
  expect_rejected(not_unit, good, map, "patches:");
  expect_rejected(make_patches({kE1}, 1, 1, 2, 1), good, map, "!= color_K");
  expect_rejected(make_patches({kE1}, 1, 1, 1, 1, "another-model"), good, map, "model");
  expect_rejected(make_patches({{1, 0}}, 1, 1, 1, 1), good, map, "dim 2");
  VoxelMap other = make_map(Vector3d(0, 0, 0), Vector3d(8, 8, 8), 0.5);
  expect_rejected(make_patches({kE1}, 1, 1, 1, 1), good, other, "layout");
  auto huge = make_patches({kE1}, 65, 64, 1, 1);
  expect_rejected(huge, good, map, "more than 4096");
}

// ---------------------------------------------------------------- frontier embedding

// Rays: e1 along y = 1, e2 along y = 3 (z = 1, x = 0..4), unit grid.
struct TwoRows {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(8, 8, 8), 1.0);
  TemporalCache cache;
  explicit TwoRows(const TemporalCacheConfig& cfg = {}) : cache(make_cache(cfg)) {
    add_ray(cache, map, Vector3d(0.5, 1.5, 1.5), Vector3d(4.5, 1.5, 1.5), kE1);
    add_ray(cache, map, Vector3d(0.5, 3.5, 1.5), Vector3d(4.5, 3.5, 1.5), kE2);
  }
};

// Direct: (2,1,1), (3,1,1) -> e1, (2,3,1) -> e2. Fused: (2,2,1) sees e1 x 3 and e2 x 3 among
// its 26 neighbours. Unsupported: (6,6,6).
planning::Frontier hand_frontier() {
  return make_frontier(7, {{2, 1, 1}, {3, 1, 1}, {2, 2, 1}, {2, 3, 1}, {6, 6, 6}});
}

TEST(FrontierEmbeddingTest, HandMadeCaseWithNeighbourFusion) {
  TwoRows s;
  const FrontierEmbedding e = s.cache.frontier_embedding(hand_frontier(), std::nullopt);
  const double r = 1.0 / std::sqrt(2.0);
  expect_vec_near(e.e, normalised({2.0 + r, 1.0 + r, 0.0, 0.0}));
  EXPECT_DOUBLE_EQ(e.c, 4.0 / 5.0);
  EXPECT_TRUE(e.from_cache);
  EXPECT_FALSE(e.from_previous);
  EXPECT_FALSE(e.from_objects);
  EXPECT_EQ(e.voxels, 5);
  EXPECT_EQ(e.direct_voxels, 3);
  EXPECT_EQ(e.fused_voxels, 1);
  EXPECT_DOUBLE_EQ(e.pool_supported, 4.0);
  EXPECT_DOUBLE_EQ(e.pool_total, 5.0);
}

TEST(FrontierEmbeddingTest, WithoutFusionOnlyDirectEntriesCount) {
  TemporalCacheConfig cfg;
  cfg.neighbour_fusion = false;
  TwoRows s(cfg);
  const FrontierEmbedding e = s.cache.frontier_embedding(hand_frontier(), std::nullopt);
  expect_vec_near(e.e, normalised({2.0, 1.0, 0.0, 0.0}));
  EXPECT_DOUBLE_EQ(e.c, 3.0 / 5.0);
  EXPECT_EQ(e.fused_voxels, 0);
}

TEST(FrontierEmbeddingTest, FusionIsTheMeanOfTheNeighbours) {
  TwoRows s;
  // (1,2,1): neighbours (0..2, 1, 1) -> e1 x 3 and (0..2, 3, 1) -> e2 x 3; (0,0,0): (0,1,1)
  // and (1,1,1) -> e1 only. Per voxel one unit vector: ((e1+e2)/sqrt2 + e1).
  const FrontierEmbedding e =
      s.cache.frontier_embedding(make_frontier(1, {{0, 0, 0}, {1, 2, 1}}), std::nullopt);
  const double r = 1.0 / std::sqrt(2.0);
  expect_vec_near(e.e, normalised({1.0 + r, r, 0.0, 0.0}));
  EXPECT_DOUBLE_EQ(e.c, 1.0);
  EXPECT_EQ(e.fused_voxels, 2);
  EXPECT_EQ(e.direct_voxels, 0);
}

TEST(FrontierEmbeddingTest, MergesWithThePreviousPool) {
  TwoRows s;
  const PreviousEmbedding prev{kE3, 2.0, 4.0};
  const FrontierEmbedding e = s.cache.frontier_embedding(hand_frontier(), prev);
  const double r = 1.0 / std::sqrt(2.0);
  const std::vector<double> cur = normalised({2.0 + r, 1.0 + r, 0.0, 0.0});
  expect_vec_near(e.e, normalised({4.0 * cur[0], 4.0 * cur[1], 2.0, 0.0}));
  EXPECT_DOUBLE_EQ(e.pool_supported, 6.0);
  EXPECT_DOUBLE_EQ(e.pool_total, 9.0);
  EXPECT_DOUBLE_EQ(e.c, 6.0 / 9.0);
  EXPECT_TRUE(e.from_cache);
  EXPECT_TRUE(e.from_previous);

  // No support this cycle: the previous pool passes through unchanged.
  const FrontierEmbedding p = s.cache.frontier_embedding(make_frontier(2, {{6, 6, 6}}), prev);
  expect_vec_near(p.e, {0, 0, 1, 0});
  EXPECT_DOUBLE_EQ(p.c, 0.5);
  EXPECT_FALSE(p.from_cache);
  EXPECT_TRUE(p.from_previous);

  // Invalid previous pools are ignored.
  for (const PreviousEmbedding& bad :
       {PreviousEmbedding{{0, 0, 1}, 2.0, 4.0}, PreviousEmbedding{kE3, 0.0, 4.0},
        PreviousEmbedding{kE3, 3.0, 2.0}, PreviousEmbedding{{0, 0, std::nanf(""), 0}, 1.0, 1.0}}) {
    const FrontierEmbedding q = s.cache.frontier_embedding(make_frontier(2, {{6, 6, 6}}), bad);
    EXPECT_FALSE(q.from_previous);
    EXPECT_DOUBLE_EQ(q.c, 0.0);
  }
}

TEST(FrontierEmbeddingTest, ObjectFallbackWithHalfConfidence) {
  TwoRows s;
  FakeObjects objs;
  objs.objects = {kE1, kE4, {1.0f, 0.0f}};  // the last has another dimension: ignored
  const ObjectFallback fb{&objs, Vector3d(1, 1, 1), Vector3d(6, 6, 5)};
  const FrontierEmbedding e =
      s.cache.frontier_embedding(make_frontier(3, {{6, 6, 6}, {7, 7, 7}}), std::nullopt, &fb);
  expect_vec_near(e.e, normalised({1, 0, 0, 1}));
  EXPECT_DOUBLE_EQ(e.c, 0.5);
  EXPECT_TRUE(e.from_objects);
  EXPECT_FALSE(e.from_cache);
  EXPECT_EQ(e.object_count, 2);
  EXPECT_DOUBLE_EQ(e.pool_supported, 0.0);
  ASSERT_EQ(objs.calls.size(), 1u);
  EXPECT_EQ(std::get<0>(objs.calls[0]), Vector3d(1, 1, 1));
  EXPECT_EQ(std::get<1>(objs.calls[0]), Vector3d(6, 6, 5));
  EXPECT_DOUBLE_EQ(std::get<2>(objs.calls[0]), 1.0);
  // Cache support wins: the fallback is not consulted.
  const FrontierEmbedding c = s.cache.frontier_embedding(hand_frontier(), std::nullopt, &fb);
  EXPECT_TRUE(c.from_cache);
  EXPECT_EQ(objs.calls.size(), 1u);
}

TEST(FrontierEmbeddingTest, ZeroWhenNothing) {
  TwoRows s;
  FakeObjects none;
  const ObjectFallback fb{&none, Vector3d(1, 1, 1), Vector3d(6, 6, 5)};
  const FrontierEmbedding e =
      s.cache.frontier_embedding(make_frontier(3, {{6, 6, 6}}), std::nullopt, &fb);
  EXPECT_EQ(e.e, std::vector<float>(4, 0.0f));
  EXPECT_DOUBLE_EQ(e.c, 0.0);
  EXPECT_FALSE(e.from_objects || e.from_cache || e.from_previous || e.has_embedding());
  // Empty frontier, and an empty cache (no dimension known).
  EXPECT_DOUBLE_EQ(s.cache.frontier_embedding(make_frontier(4, {}), std::nullopt).c, 0.0);
  s.cache.reset();
  const FrontierEmbedding z = s.cache.frontier_embedding(hand_frontier(), std::nullopt);
  EXPECT_TRUE(z.e.empty());
  EXPECT_DOUBLE_EQ(z.c, 0.0);
}

// Random caches and frontiers against a brute-force oracle over the public lookups.
TEST(FrontierEmbeddingTest, MatchesOracleOnRandomCaches) {
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<float> nd(0.0f, 1.0f);
  for (int trial = 0; trial < 20; ++trial) {
    VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(3, 3, 2), 0.1);
    TemporalCache cache = make_cache();
    const int rays = 5 + trial;
    for (int r = 0; r < rays; ++r) {
      const Vector3d a(u01(rng) * 3, u01(rng) * 3, u01(rng) * 2);
      const Vector3d b(u01(rng) * 3, u01(rng) * 3, u01(rng) * 2);
      if ((b - a).norm() < 0.2) continue;
      add_ray(cache, map, a, b, unit({nd(rng), nd(rng), nd(rng)}));
    }
    std::vector<Vector3i> voxels;
    for (int i = 0; i < 200; ++i) {
      voxels.emplace_back(static_cast<int>(u01(rng) * 30), static_cast<int>(u01(rng) * 30),
                          static_cast<int>(u01(rng) * 20));
    }
    const planning::Frontier f = make_frontier(1, voxels);
    const FrontierEmbedding got = cache.frontier_embedding(f, std::nullopt);

    std::vector<double> sum(3, 0.0);
    int supported = 0;
    for (const Vector3i& v : voxels) {
      std::span<const float> e = cache.embedding_at(v);
      std::vector<double> w(3, 0.0);
      if (e.empty()) {
        int found = 0;
        for (int d = 0; d < 27; ++d) {
          const Vector3i n = v + Vector3i(d % 3 - 1, d / 3 % 3 - 1, d / 9 - 1);
          if (n == v) continue;
          std::span<const float> ne = cache.embedding_at(n);
          if (ne.empty()) continue;
          for (int i = 0; i < 3; ++i) w[i] += static_cast<double>(ne[i]);
          ++found;
        }
        if (found == 0) continue;
        w = normalised(w);
      } else {
        for (int i = 0; i < 3; ++i) w[i] = static_cast<double>(e[i]);
      }
      for (int i = 0; i < 3; ++i) sum[i] += w[i];
      ++supported;
    }
    EXPECT_DOUBLE_EQ(got.c, supported / 200.0) << trial;
    if (supported > 0) expect_vec_near(got.e, normalised(sum), 1e-5);
  }
}

// ---------------------------------------------------------------- FrontierEmbeddingStore

FrontierEmbeddingStore make_store(const FrontierEmbeddingStoreConfig& cfg = {}) {
  auto r = FrontierEmbeddingStore::create(cfg);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return std::move(r).value();
}

StoreUpdateReport update(FrontierEmbeddingStore& store, const TemporalCache& cache,
                         const std::vector<const planning::Frontier*>& fs,
                         const ObjectEmbeddingSource* objects = nullptr) {
  std::vector<FrontierInput> in;
  for (const planning::Frontier* f : fs) in.push_back({f, Vector3d(1, 1, 1), Vector3d(6, 6, 6)});
  auto r = store.update(in, cache, objects);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return r.ok() ? r.value() : StoreUpdateReport{};
}

TEST(FrontierEmbeddingStoreTest, PoolsPersistMergeAndDrop) {
  TwoRows s;
  FrontierEmbeddingStore store = make_store();
  planning::Frontier a = make_frontier(1, {{2, 1, 1}, {3, 1, 1}});
  const planning::Frontier b = make_frontier(2, {{6, 6, 6}});
  StoreUpdateReport r = update(store, s.cache, {&b, &a});  // any order
  EXPECT_EQ(store.ids(), (std::vector<planning::FrontierId>{1, 2}));
  EXPECT_EQ(r.from_cache, 1);
  EXPECT_EQ(r.zero, 1);
  // (2,1,1) and (3,1,1) are direct e1 hits.
  expect_vec_near(store.get(1)->e, {1, 0, 0, 0});
  EXPECT_DOUBLE_EQ(store.get(1)->c, 1.0);
  EXPECT_EQ(store.get(2)->e, std::vector<float>(4, 0.0f));

  // Next cycle: the cache only has the y = 3 row, b is gone. a's pool carries over.
  s.cache.reset();
  add_ray(s.cache, s.map, Vector3d(0.5, 3.5, 1.5), Vector3d(4.5, 3.5, 1.5), kE2);
  r = update(store, s.cache, {&a});
  EXPECT_EQ(r.carried, 1);
  EXPECT_EQ(r.forgotten, 1);
  EXPECT_EQ(store.get(2), nullptr);
  expect_vec_near(store.get(1)->e, {1, 0, 0, 0});
  EXPECT_DOUBLE_EQ(store.get(1)->c, 1.0);

  // a grows over the y = 3 row (none of its voxels left): merged 2 x e1 + 2 x e2, c = 4/6.
  a.voxels = {{2, 1, 1}, {3, 1, 1}, {2, 3, 1}, {3, 3, 1}};
  r = update(store, s.cache, {&a});
  EXPECT_EQ(r.merged, 1);
  expect_vec_near(store.get(1)->e, normalised({2, 2, 0, 0}));
  EXPECT_DOUBLE_EQ(store.get(1)->c, 4.0 / 6.0);
  EXPECT_DOUBLE_EQ(store.get(1)->pool_total, 6.0);

  // Half of a's voxels leave (changed 0.5 <= 0.5): the pool is kept at half weight.
  a.voxels = {{2, 3, 1}, {3, 3, 1}, {6, 6, 6}};
  r = update(store, s.cache, {&a});
  EXPECT_EQ(r.merged, 1);
  // prev (e = (1,1)/sqrt2, s = 2, t = 3) + current (e2, s = 2, t = 3).
  const double q = 1.0 / std::sqrt(2.0);
  expect_vec_near(store.get(1)->e, normalised({2 * q, 2 * q + 2, 0, 0}));
  EXPECT_DOUBLE_EQ(store.get(1)->c, 4.0 / 6.0);

  // Most voxels replaced: the pool is dropped; no support -> zero.
  a.voxels = {{6, 6, 6}, {7, 7, 7}, {6, 7, 7}};
  r = update(store, s.cache, {&a});
  EXPECT_EQ(r.pools_dropped, 1);
  EXPECT_EQ(r.zero, 1);
  EXPECT_DOUBLE_EQ(store.get(1)->c, 0.0);
}

TEST(FrontierEmbeddingStoreTest, DecayModelChangeFallbackAndErrors) {
  TwoRows s;
  FrontierEmbeddingStoreConfig cfg;
  cfg.pool_decay = 0.5;
  FrontierEmbeddingStore store = make_store(cfg);
  const planning::Frontier a = make_frontier(1, {{2, 1, 1}, {3, 1, 1}});
  update(store, s.cache, {&a});
  // Decayed previous (e1, 1, 1) + current (e1 again, 2, 2): c stays 1, pool total 3.
  update(store, s.cache, {&a});
  EXPECT_DOUBLE_EQ(store.get(1)->pool_total, 3.0);

  // Errors leave the store unchanged.
  const std::vector<FrontierInput> dup = {{&a, Vector3d::Zero(), Vector3d::Zero()},
                                          {&a, Vector3d::Zero(), Vector3d::Zero()}};
  EXPECT_FALSE(store.update(dup, s.cache, nullptr).ok());
  const std::vector<FrontierInput> null_in = {{nullptr, Vector3d::Zero(), Vector3d::Zero()}};
  EXPECT_FALSE(store.update(null_in, s.cache, nullptr).ok());
  const std::vector<FrontierInput> nan_in = {{&a, Vector3d(std::nan(""), 0, 0), Vector3d::Zero()}};
  EXPECT_FALSE(store.update(nan_in, s.cache, nullptr).ok());
  EXPECT_DOUBLE_EQ(store.get(1)->pool_total, 3.0);
  EXPECT_EQ(store.update_count(), 2u);

  // A new model after reset: the old pool is dropped; the object fallback takes over.
  s.cache.reset();
  add_ray(s.cache, s.map, Vector3d(0.5, 6.5, 6.5), Vector3d(4.5, 6.5, 6.5), kE2, "model-b");
  FakeObjects objs;
  objs.objects = {kE3};
  StoreUpdateReport r = update(store, s.cache, {&a}, &objs);
  EXPECT_EQ(r.pools_dropped, 1);
  EXPECT_EQ(r.from_objects, 1);
  expect_vec_near(store.get(1)->e, {0, 0, 1, 0});
  EXPECT_DOUBLE_EQ(store.get(1)->c, 0.5);
  // An object-fallback result is not a pool: next cycle without anything -> zero.
  s.cache.reset();
  r = update(store, s.cache, {&a});
  EXPECT_EQ(r.zero, 1);
  EXPECT_EQ(store.get(1)->e, std::vector<float>(4, 0.0f));  // padded to the known dim
  EXPECT_GT(store.footprint_bytes(), 0u);
}

// The FrontierMap path: a corridor whose open end is a frontier, a camera looking down the
// corridor at a wall beyond it.
TEST(FrontierEmbeddingStoreTest, FrontierMapCorridor) {
  VoxelMap map = make_map(Vector3d(0, 0, 0), Vector3d(5, 2, 2), 0.1);
  using mapping::VoxelBox;
  map.set_state(VoxelBox{Vector3i(0, 0, 0), Vector3i(49, 19, 19)}, VoxelState::kOccupied);
  map.set_state(VoxelBox{Vector3i(0, 3, 2), Vector3i(29, 17, 16)}, VoxelState::kFree);
  map.set_state(VoxelBox{Vector3i(30, 0, 0), Vector3i(49, 19, 19)}, VoxelState::kUnknown);
  map.update_esdf();
  auto fm_r = planning::FrontierMap::create(planning::FrontierConfig{}, map);
  ASSERT_TRUE(fm_r.ok()) << fm_r.error().message;
  planning::FrontierMap fm = std::move(fm_r).value();
  ASSERT_TRUE(fm.rebuild(map).ok());
  ASSERT_EQ(fm.frontiers().size(), 1u);
  const planning::Frontier& f = *fm.frontiers()[0];

  TemporalCacheConfig cfg;
  cfg.pixel_stride = 2;
  TemporalCache cache = make_cache(cfg);
  mapping::testing::Scene scene;
  scene.room = mapping::testing::Box{Vector3d(-1.0, 0.27, 0.17), Vector3d(4.43, 1.83, 1.73)};
  DepthFrame frame;
  frame.depth_K = {64, 48, 32.0, 32.0, 31.5, 23.5};
  frame.color_K = frame.depth_K;
  frame.T_world_depth = look_at(Vector3d(1.0, 1.05, 0.95), Vector3d(3.0, 1.05, 0.95));
  frame.depth = mapping::testing::render_depth(scene, frame.depth_K, frame.T_world_depth);
  auto patches = make_patches({kE1, kE2, kE3, kE4}, 2, 2, 64, 48);
  ASSERT_TRUE(cache.add_frame(patches, frame, map).ok());

  FrontierEmbeddingStore store = make_store();
  FakeObjects objs;
  objs.objects = {kE4};
  const Vector3d robot(1.0, 1.05, 0.95);
  auto r = store.update(fm, cache, robot, &objs);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const FrontierEmbedding* e = store.get(f.id);
  ASSERT_NE(e, nullptr);
  EXPECT_TRUE(e->from_cache);
  EXPECT_GT(e->c, 0.5);
  EXPECT_EQ(e->voxels, static_cast<int64_t>(f.voxel_count()));
  // The four quadrants of the view each cover part of the frontier.
  for (int i = 0; i < 4; ++i) EXPECT_GT(e->e[static_cast<size_t>(i)], 0.2f) << i;
  EXPECT_TRUE(objs.calls.empty());

  // Next cycle without frames: the pool carries over; with store.clear() the object
  // fallback is asked along robot -> best viewpoint.
  cache.reset();
  ASSERT_TRUE(store.update(fm, cache, robot, &objs).ok());
  EXPECT_TRUE(store.get(f.id)->from_previous);
  store.clear();
  ASSERT_TRUE(store.update(fm, cache, robot, &objs).ok());
  EXPECT_TRUE(store.get(f.id)->from_objects);
  ASSERT_EQ(objs.calls.size(), 1u);
  const planning::Viewpoint* vp = fm.best_viewpoint(f, robot);
  ASSERT_NE(vp, nullptr);
  EXPECT_EQ(std::get<0>(objs.calls[0]), robot);
  EXPECT_EQ(std::get<1>(objs.calls[0]), vp->position_m);
  EXPECT_FALSE(store.update(fm, cache, Vector3d(std::nan(""), 0, 0), &objs).ok());
}

// ---------------------------------------------------------------- cost (informational)

double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

// 640 x 480 EPEE camera (f = 320 px) in a furnished 8 x 6 x 3 m room, 0.1 m map over
// 20 x 20 x 3 m, default config. Prints the time per frame; asserts only the ray count.
TEST(TemporalCacheCost, AddFrame640x480DefaultStride) {
  VoxelMap map = make_map(Vector3d(-10, -10, 0), Vector3d(10, 10, 3), 0.1);
  mapping::testing::Scene scene;
  scene.room = mapping::testing::Box{Vector3d(-4.03, -3.02, 0.01), Vector3d(4.04, 3.03, 2.97)};
  scene.solids.push_back({Vector3d(1.0, -1.0, 0.0), Vector3d(2.0, 0.5, 0.9)});
  scene.solids.push_back({Vector3d(-2.5, 1.5, 0.0), Vector3d(-1.7, 2.4, 1.8)});
  const common::PinholeIntrinsics K{640, 480, 320.0, 320.0, 319.5, 239.5};
  std::vector<std::vector<float>> emb;
  std::mt19937 rng(3);
  std::normal_distribution<float> nd(0.0f, 1.0f);
  for (int i = 0; i < 49; ++i) {
    std::vector<float> e(512);
    for (float& x : e) x = nd(rng);
    emb.push_back(unit(e));
  }
  auto patches = make_patches(emb, 7, 7, 640, 480);
  patches->crop = clip::grid_crop(640, 480, clip::CropMode::kCenter);
  std::vector<DepthFrame> frames;
  const int kFrames = 12;
  for (int i = 0; i < kFrames; ++i) {
    const double yaw = 2.0 * common::kPi * i / kFrames;
    DepthFrame f;
    f.depth_K = K;
    f.color_K = K;
    f.T_world_depth =
        look_at(Vector3d(0.3, -0.2, 1.2), Vector3d(0.3 + std::cos(yaw), -0.2 + std::sin(yaw), 1.1));
    f.depth = mapping::testing::to_16uc1(mapping::testing::render_depth(scene, K, f.T_world_depth));
    frames.push_back(std::move(f));
  }
  TemporalCache cache = make_cache();
  // Cycle 0 grows the table from empty; after reset() the capacity is kept (steady state).
  for (int cycle = 0; cycle < 3; ++cycle) {
    cache.reset();
    double total_ms = 0.0, cpu_ms = 0.0;
    int64_t writes = 0, rays = 0;
    for (const DepthFrame& f : frames) {
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = thread_cpu_ms();
      auto r = cache.add_frame(patches, f, map);
      cpu_ms += thread_cpu_ms() - c0;
      const auto t1 = std::chrono::steady_clock::now();
      ASSERT_TRUE(r.ok()) << r.error().message;
      EXPECT_EQ(r->pixels, 80 * 60);
      total_ms += std::chrono::duration<double, std::milli>(t1 - t0).count();
      writes += r->voxel_writes;
      rays += r->rays;
    }
    std::printf(
        "[ info ] cycle %d: add_frame 640x480 stride %d: %.2f ms/frame wall, %.2f ms/frame CPU, "
        "%.0f rays/frame, %.0f voxel writes/frame; after %d frames %zu entries, table %.2f MB, "
        "footprint %.2f MB\n",
        cycle, cache.config().pixel_stride, total_ms / kFrames, cpu_ms / kFrames,
        static_cast<double>(rays) / kFrames, static_cast<double>(writes) / kFrames, kFrames,
        cache.entry_count(), static_cast<double>(cache.table_bytes()) / 1e6,
        static_cast<double>(cache.footprint_bytes()) / 1e6);
  }
}

}  // namespace
}  // namespace sage::semantics
