// OctoMap interop against OctoMap itself (liboctomap): the bytes equal those of an
// octomap::OcTree holding the same leaves after prune(), OctoMap's reader decodes them to the
// map, .bt files round-trip through octomap::OcTree(path), and .bt files written by OctoMap
// (insertPointCloud trees) load into the map.
#include "components/mapping/octomap_io.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include "components/common/frames.h"
#include "components/mapping/testing/reference_voxel_map.h"

namespace sage::mapping {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;
using Eigen::Vector3i;

// Unique per process and test (ctest runs the tests of this file in parallel).
std::string temp_path(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return ::testing::TempDir() + "sage_octomap_io_" + std::to_string(getpid()) + "_" +
         (info ? info->name() : "none") + "_" + name;
}

VoxelMap make_map(const Vector3d& lo, const Vector3d& hi, double res = 0.1) {
  VoxelMapConfig c;
  c.box_min_m = lo;
  c.box_max_m = hi;
  c.resolution_m = res;
  auto r = VoxelMap::create(c);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return std::move(r).value();
}

octomap::OcTreeKey key_of(const Vector3i& k) {
  return octomap::OcTreeKey(static_cast<octomap::key_type>(k.x()),
                            static_cast<octomap::key_type>(k.y()),
                            static_cast<octomap::key_type>(k.z()));
}

// OctoMap's own tree with the map's known voxels as leaves, pruned as writeBinary would.
void fill_reference_tree(const VoxelMap& m, octomap::OcTree& t) {
  const Vector3i k0 = octomap_key_offset(m).value();
  for (size_t i = 0; i < m.voxel_count(); ++i) {
    const auto s = static_cast<VoxelState>(m.state_data()[i]);
    if (s == VoxelState::kUnknown) continue;
    const float v =
        s == VoxelState::kOccupied ? t.getClampingThresMaxLog() : t.getClampingThresMinLog();
    t.setNodeValue(key_of(k0 + m.voxel_of_index(i)), v, true);
  }
  t.updateInnerOccupancy();
  t.prune();
}

std::string octomap_bytes(const octomap::OcTree& t) {
  std::ostringstream s;
  t.writeBinaryData(s);
  return s.str();
}

VoxelState octomap_state(const octomap::OcTree& t, const octomap::OcTreeKey& k) {
  const octomap::OcTreeNode* n = t.search(k);
  if (!n) return VoxelState::kUnknown;
  return t.isNodeOccupied(n) ? VoxelState::kOccupied : VoxelState::kFree;
}

// Every voxel of the map has the state OctoMap's tree gives its key.
void expect_tree_equals_map(const octomap::OcTree& t, const VoxelMap& m) {
  const Vector3i k0 = octomap_key_offset(m).value();
  int64_t bad = 0;
  for (size_t i = 0; i < m.voxel_count(); ++i) {
    const VoxelState want = static_cast<VoxelState>(m.state_data()[i]);
    bad += octomap_state(t, key_of(k0 + m.voxel_of_index(i))) != want;
  }
  EXPECT_EQ(bad, 0);
}

// Random occupancy with structure at every scale: uniform cubes of 2^k voxels, some noise.
void random_blocks(VoxelMap& m, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> state(0, 2), level(0, 4);
  for (int n = 0; n < 60; ++n) {
    const int size = 1 << level(rng);
    Vector3i lo;
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::uniform_int_distribution<int>(-size / 2, m.dims()[a] - 1)(rng) / size * size;
    }
    VoxelBox b;
    b.expand(lo);
    b.expand(lo + Vector3i::Constant(size - 1));
    m.set_state(b, static_cast<VoxelState>(state(rng)));
  }
  std::uniform_int_distribution<size_t> any(0, m.voxel_count() - 1);
  for (int n = 0; n < 300; ++n)
    m.set_state(m.voxel_of_index(any(rng)), static_cast<VoxelState>(state(rng)));
}

// A room map from integrated depth frames.
void integrate_room(VoxelMap& m, int frames) {
  testing::Scene s;
  s.room = testing::Box{Vector3d(-3.97, -2.96, 0.01), Vector3d(4.02, 3.03, 2.71)};
  s.solids.push_back(testing::Box{Vector3d(1.03, -0.52, 0.01), Vector3d(1.77, 0.61, 1.43)});
  common::PinholeIntrinsics K;
  K.width = 160;
  K.height = 120;
  K.fx = K.fy = 80.0;
  K.cx = 79.5;
  K.cy = 59.5;
  for (int f = 0; f < frames; ++f) {
    Isometry3d T = Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(0.9 * f, Vector3d::UnitZ()).toRotationMatrix() *
                 common::R_body_from_optical();
    T.translation() = Vector3d(-2.0 + 0.5 * f, 0.3, 1.2);
    ASSERT_TRUE(m.integrate_depth(testing::render_depth(s, K, T), K, T).ok());
  }
}

std::vector<uint8_t> states(const VoxelMap& m) {
  return std::vector<uint8_t>(m.state_data(), m.state_data() + m.voxel_count());
}

std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

TEST(OctomapIo, KeyOffsetPutsEachVoxelCentreInItsCell) {
  for (const Vector3d& lo :
       {Vector3d(-2.0, 0.0, -0.5), Vector3d(-1.234, 0.0711, -0.55), Vector3d(0.05, -3.25, 1.0)}) {
    VoxelMap m = make_map(lo, lo + Vector3d(1.5, 1.2, 0.7));
    const Vector3i k0 = octomap_key_offset(m).value();
    for (size_t i = 0; i < m.voxel_count(); ++i) {
      const Vector3i v = m.voxel_of_index(i);
      const Vector3d c = m.center_of(v);
      for (int a = 0; a < 3; ++a) {
        const double cell_lo = (k0[a] + v[a] - kOctomapKeyCenter) * 0.1;
        ASSERT_GE(c[a], cell_lo - 1e-6) << lo.transpose();
        ASSERT_LT(c[a], cell_lo + 0.1 + 1e-9) << lo.transpose();
      }
    }
  }
  // The aligned case is the identity on cells: voxel [0, 0.1) is key 32768.
  VoxelMap a = make_map(Vector3d(0, 0, 0), Vector3d(1, 1, 1));
  EXPECT_EQ(octomap_key_offset(a).value(), Vector3i::Constant(kOctomapKeyCenter));
  VoxelMap far = make_map(Vector3d(3270, 0, 0), Vector3d(3280, 1, 1));
  auto r = to_octomap_binary(far);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("key range"), std::string::npos) << r.error().message;
}

TEST(OctomapIo, HandBuiltTreeBytes) {
  // Box [0, 0.8)^3: keys 32768..32775, one octree node at level 3 (8 voxels per axis).
  VoxelMap m = make_map(Vector3d(0, 0, 0), Vector3d(0.8, 0.8, 0.8));
  auto empty = to_octomap_binary(m);
  ASSERT_TRUE(empty.ok());
  EXPECT_TRUE(empty->data.empty());
  EXPECT_EQ(empty->node_count, 0u);
  // One occupied voxel at key (32768, 32768, 32768): the path from the root goes through
  // child 7 (all keys >= 32768) at depth 1, then child 0 down to the leaf.
  m.set_state(Vector3i(0, 0, 0), VoxelState::kOccupied);
  auto one = to_octomap_binary(m);
  ASSERT_TRUE(one.ok());
  std::string want;
  want += static_cast<char>(0x00);  // root: children 0-3 absent
  want += static_cast<char>(0xC0);  // child 7 inner (bits 6, 7)
  for (int d = 1; d < 15; ++d) {
    want += static_cast<char>(0x03);  // child 0 inner
    want += static_cast<char>(0x00);
  }
  want += static_cast<char>(0x02);  // depth 15: child 0 an occupied leaf
  want += static_cast<char>(0x00);
  EXPECT_EQ(one->data, want);
  EXPECT_EQ(one->node_count, 17u);
  // All 8 voxels of the level-1 cell free: one pruned free leaf at depth 15.
  VoxelBox b;
  b.expand(Vector3i(0, 0, 0));
  b.expand(Vector3i(1, 1, 1));
  m.set_state(b, VoxelState::kFree);
  auto pruned = to_octomap_binary(m);
  ASSERT_TRUE(pruned.ok());
  EXPECT_EQ(pruned->data.size(), 30u);
  EXPECT_EQ(static_cast<uint8_t>(pruned->data[28]), 0x01);  // depth 14: child 0 free leaf
  EXPECT_EQ(pruned->free_leaves, 1);
  octomap::OcTree t(0.1);
  fill_reference_tree(m, t);
  EXPECT_EQ(octomap_bytes(t), pruned->data);
  EXPECT_EQ(t.size(), pruned->node_count);
}

// The leaves as metric boxes, checked against OctoMap's own iteration of the same tree.
TEST(OctomapIo, LeafBoxesAreOctomapsLeaves) {
  VoxelMap m = make_map(Vector3d(-1.0, 0.5, 0), Vector3d(1.2, 2.1, 1.0));
  VoxelBox free_box;
  free_box.expand(Vector3i(0, 0, 0));
  free_box.expand(Vector3i(15, 9, 5));
  m.set_state(free_box, VoxelState::kFree);
  m.set_state(Vector3i(3, 4, 2), VoxelState::kOccupied);
  m.set_state(Vector3i(12, 1, 0), VoxelState::kOccupied);
  auto bin = to_octomap_binary(m);
  ASSERT_TRUE(bin.ok());
  auto boxes = octomap_leaf_boxes(bin->data, 0.1);
  ASSERT_TRUE(boxes.ok()) << boxes.error().message;
  octomap::OcTree t(0.1);
  fill_reference_tree(m, t);
  std::vector<OctomapLeafBox> want;
  for (auto it = t.begin_leafs(); it != t.end_leafs(); ++it) {
    OctomapLeafBox b;
    const double h = it.getSize() / 2;
    b.min_m = Vector3d(it.getX() - h, it.getY() - h, it.getZ() - h);
    b.max_m = Vector3d(it.getX() + h, it.getY() + h, it.getZ() + h);
    b.occupied = t.isNodeOccupied(*it);
    want.push_back(b);
  }
  ASSERT_EQ(boxes->size(), want.size());
  int occupied = 0;
  for (const auto& w : want) {
    bool found = false;
    for (const auto& g : *boxes) {
      found = found || ((g.min_m - w.min_m).norm() < 1e-9 && (g.max_m - w.max_m).norm() < 1e-9 &&
                        g.occupied == w.occupied);
    }
    EXPECT_TRUE(found) << w.min_m.transpose() << " - " << w.max_m.transpose();
    occupied += w.occupied;
  }
  EXPECT_EQ(occupied, 2);
  EXPECT_FALSE(octomap_leaf_boxes(bin->data.substr(0, bin->data.size() / 2), 0.1).ok());
  EXPECT_FALSE(octomap_leaf_boxes(bin->data, 0.0).ok());
}

TEST(OctomapIo, BytesEqualOctomapsForRandomMaps) {
  const Vector3d origins[] = {Vector3d(-1.6, -0.8, 0.0), Vector3d(-1.234, 0.0711, -0.55),
                              Vector3d(0.05, 0.05, 0.05)};
  uint32_t seed = 1;
  for (const Vector3d& lo : origins) {
    for (int rep = 0; rep < 3; ++rep, ++seed) {
      VoxelMap m = make_map(lo, lo + Vector3d(3.3, 2.5, 1.7));
      random_blocks(m, seed);
      auto bin = to_octomap_binary(m);
      ASSERT_TRUE(bin.ok()) << bin.error().message;
      octomap::OcTree t(0.1);
      fill_reference_tree(m, t);
      ASSERT_EQ(octomap_bytes(t), bin->data) << "origin " << lo.transpose() << " seed " << seed;
      EXPECT_EQ(t.size(), bin->node_count);
      // OctoMap's reader gives back exactly the map (what an octomap_msgs subscriber sees).
      octomap::OcTree back(0.1);
      std::istringstream in(bin->data);
      back.readBinaryData(in);
      EXPECT_EQ(back.size(), bin->node_count);
      expect_tree_equals_map(back, m);
      int64_t occ_leaves = 0;
      for (auto it = back.begin_leafs(); it != back.end_leafs(); ++it) {
        occ_leaves += back.isNodeOccupied(*it);
      }
      EXPECT_EQ(occ_leaves, bin->occupied_leaves);
    }
  }
}

TEST(OctomapIo, IntegratedMapBytesEqualOctomaps) {
  for (const Vector3d& lo : {Vector3d(-4.2, -3.2, -0.1), Vector3d(-4.17, -3.23, -0.14)}) {
    VoxelMap m = make_map(lo, Vector3d(4.2, 3.2, 2.9));
    integrate_room(m, 5);
    ASSERT_GT(m.known_voxel_count(), 10000);
    auto bin = to_octomap_binary(m);
    ASSERT_TRUE(bin.ok());
    octomap::OcTree t(0.1);
    fill_reference_tree(m, t);
    EXPECT_EQ(octomap_bytes(t), bin->data);
    EXPECT_GT(bin->free_leaves, 100);
    EXPECT_GT(bin->occupied_leaves, 100);
  }
}

TEST(OctomapIo, ExportBtReadByOctomapAndLoadedBack) {
  for (const Vector3d& lo : {Vector3d(-4.2, -3.2, -0.1), Vector3d(-4.17, -3.23, -0.14)}) {
    VoxelMap m = make_map(lo, Vector3d(4.2, 3.2, 2.9));
    integrate_room(m, 4);
    const std::string path = temp_path("roundtrip.bt");
    ASSERT_TRUE(export_bt(m, path).ok());
    octomap::OcTree t(path);  // OctoMap's .bt reader (what octovis uses)
    EXPECT_DOUBLE_EQ(t.getResolution(), 0.1);
    EXPECT_EQ(t.size(), to_octomap_binary(m)->node_count);
    expect_tree_equals_map(t, m);
    // map -> bt -> map: identical states.
    VoxelMap back = make_map(lo, Vector3d(4.2, 3.2, 2.9));
    OctomapLoadStats st;
    ASSERT_TRUE(load_bt(path, back, &st).ok());
    EXPECT_EQ(states(back), states(m));
    EXPECT_EQ(back.known_voxel_count(), m.known_voxel_count());
    EXPECT_EQ(st.leaves_outside, 0);
    EXPECT_EQ(st.leaves_clipped, 0);
    EXPECT_EQ(st.node_count, t.size());
    std::remove(path.c_str());
  }
}

TEST(OctomapIo, LoadsOctomapsInsertPointCloudTrees) {
  // OctoMap maps a sphere of points around a sensor; the map's box covers part of it.
  octomap::OcTree t(0.1);
  octomap::Pointcloud cloud;
  std::mt19937 rng(2);
  std::normal_distribution<float> g(0.0f, 1.0f);
  for (int i = 0; i < 20000; ++i) {
    octomap::point3d d(g(rng), g(rng), g(rng) * 0.3f);
    d.normalize();
    cloud.push_back(d * 2.5f + octomap::point3d(0.31f, -0.12f, 1.13f));
  }
  t.insertPointCloud(cloud, octomap::point3d(0.31f, -0.12f, 1.13f));
  // A large uniform block so that pruned coarse leaves appear: keys aligned to 32.
  for (int x = 0; x < 32; ++x) {
    for (int y = 0; y < 32; ++y) {
      for (int z = 0; z < 32; ++z) {
        t.setNodeValue(octomap::OcTreeKey(static_cast<octomap::key_type>(32768 + 64 + x),
                                          static_cast<octomap::key_type>(32768 - 32 + y),
                                          static_cast<octomap::key_type>(32768 + z)),
                       t.getClampingThresMinLog(), true);
      }
    }
  }
  t.updateInnerOccupancy();
  const std::string path = temp_path("octomap_written.bt");
  ASSERT_TRUE(t.writeBinary(path));  // max-likelihood + prune + header, as octomap tools do
  bool coarse = false;
  for (auto it = t.begin_leafs(); it != t.end_leafs(); ++it) coarse |= it.getDepth() <= 12;
  ASSERT_TRUE(coarse);

  // Box [-1.5, 8) x [-2, 1.5) x [0.05, 2.95): clips the sphere, contains the block.
  VoxelMap m = make_map(Vector3d(-1.5, -2.0, 0.05), Vector3d(8.0, 1.5, 2.95));
  OctomapLoadStats st;
  auto s = load_bt(path, m, &st);
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_GT(st.leaves_outside, 100);
  EXPECT_GT(st.leaves_clipped, 0);
  EXPECT_EQ(st.node_count, t.size());
  expect_tree_equals_map(t, m);
  EXPECT_EQ(m.state_at(Vector3d(9.5, -1.5, 1.5)), VoxelState::kUnknown);  // outside
  EXPECT_EQ(m.state_at(Vector3d(7.95, -0.05, 1.55)), VoxelState::kFree);  // in the block
  std::remove(path.c_str());
}

TEST(OctomapIo, VoxelsNoLeafCoversKeepTheirState) {
  VoxelMap src = make_map(Vector3d(0, 0, 0), Vector3d(1.6, 1.6, 1.6));
  src.set_state(Vector3i(3, 4, 5), VoxelState::kOccupied);
  const std::string path = temp_path("one.bt");
  ASSERT_TRUE(export_bt(src, path).ok());
  VoxelMap dst = make_map(Vector3d(0, 0, 0), Vector3d(1.6, 1.6, 1.6));
  VoxelBox all;
  all.expand(Vector3i(0, 0, 0));
  all.expand(dst.dims() - Vector3i::Ones());
  dst.set_state(all, VoxelState::kFree);
  OctomapLoadStats st;
  ASSERT_TRUE(load_bt(path, dst, &st).ok());
  EXPECT_EQ(st.leaves, 1);
  EXPECT_EQ(st.voxels_set, 1);
  EXPECT_EQ(dst.state(Vector3i(3, 4, 5)), VoxelState::kOccupied);
  EXPECT_EQ(dst.state(Vector3i(3, 4, 6)), VoxelState::kFree);
  std::remove(path.c_str());
}

class OctomapLoadErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    src_ = std::make_unique<VoxelMap>(make_map(Vector3d(0, 0, 0), Vector3d(1.2, 0.8, 0.6)));
    random_blocks(*src_, 7);
    ASSERT_TRUE(export_bt(*src_, path_).ok());
    good_ = read_file(path_);
    data_at_ = good_.find("data\n") + 5;
    ASSERT_GT(good_.size(), data_at_ + 10);
  }
  void TearDown() override { std::remove(path_.c_str()); }

  // Loading `bytes` fails with `text` and leaves a pre-filled map unchanged.
  void expect_error(const std::string& bytes, const std::string& text) {
    write_file(path_, bytes);
    VoxelMap m = make_map(Vector3d(0, 0, 0), Vector3d(1.2, 0.8, 0.6));
    m.set_state(Vector3i(1, 1, 1), VoxelState::kOccupied);
    const std::vector<uint8_t> before = states(m);
    const int64_t known = m.known_voxel_count();
    auto s = load_bt(path_, m);
    ASSERT_FALSE(s.ok()) << text << " (" << bytes.size() << " bytes)";
    EXPECT_NE(s.error().message.find(text), std::string::npos) << s.error().message;
    EXPECT_EQ(states(m), before);
    EXPECT_EQ(m.known_voxel_count(), known);
  }
  std::string header_with(const std::string& from, const std::string& to) {
    std::string h = good_.substr(0, data_at_);
    h.replace(h.find(from), from.size(), to);
    return h + good_.substr(data_at_);
  }

  std::unique_ptr<VoxelMap> src_;
  std::string path_ = temp_path("errors.bt");  // the fixture is built inside the test
  std::string good_;
  size_t data_at_ = 0;
};

TEST_F(OctomapLoadErrors, MissingFile) {
  VoxelMap m = make_map(Vector3d(0, 0, 0), Vector3d(1, 1, 1));
  auto s = load_bt(temp_path("does_not_exist.bt"), m);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("cannot open"), std::string::npos);
}

TEST_F(OctomapLoadErrors, EveryTruncationIsAnErrorAndChangesNothing) {
  for (size_t n = 0; n < good_.size(); ++n) {
    std::string text = n < data_at_ ? "" : "truncated OctoMap data";
    if (n == data_at_) text = "header says";  // no data at all: an empty tree
    expect_error(good_.substr(0, n), text);
  }
  VoxelMap m = make_map(Vector3d(0, 0, 0), Vector3d(1.2, 0.8, 0.6));
  write_file(path_, good_);
  ASSERT_TRUE(load_bt(path_, m).ok());
  EXPECT_EQ(states(m), states(*src_));
}

TEST_F(OctomapLoadErrors, CorruptOrForeignFiles) {
  expect_error(good_ + std::string(2, '\0'), "bytes after the end of the tree");
  expect_error(header_with("size ", "size 1"), "header says");
  expect_error(header_with("id OcTree", "id ColorOcTree"), "tree id 'ColorOcTree'");
  expect_error(header_with("res 0.1", "res 0.2"), "resolution 0.2");
  expect_error(header_with("res 0.1", "res -1"), "bad 'res'");
  expect_error(header_with("res 0.1\n", ""), "no 'res'");
  expect_error("# Octomap OcTree file\nid OcTree\nsize 1\nres 0.1\ndata\n", ".ot (full)");
  expect_error("P6\n640 480\n", "not an OctoMap .bt file");
  // An inner node at the finest level: child 0 "has children" 17 levels down.
  std::string deep;
  for (int d = 0; d < 17; ++d) deep += std::string("\x03\x00", 2);
  expect_error("# Octomap OcTree binary file\nid OcTree\nsize 18\nres 0.1\ndata\n" + deep,
               "inner node below the finest level");
}

}  // namespace
}  // namespace sage::mapping
