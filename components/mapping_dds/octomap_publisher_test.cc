// OctomapPublisher in one process on a private DDS domain: the sample a Reader takes
// decodes with OctoMap's own reader into exactly the map, and the rate limit holds.
#include "components/mapping_dds/octomap_publisher.h"

#include <chrono>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include "components/common/frames.h"
#include "components/mapping/octomap_io.h"
#include "components/mapping/testing/reference_voxel_map.h"
#include "components/transport/convert.h"
#include "components/transport/sequence.h"
#include "tests/harness/process_group.h"

namespace sage::mapping {
namespace {

using common::Duration;
using common::Time;
using Eigen::Isometry3d;
using Eigen::Vector3d;
using Eigen::Vector3i;

transport::DomainOptions private_domain(const std::string& test) {
  const sage::testing::DdsTestEnv env = sage::testing::DdsTestEnv::make_private(test);
  transport::DomainOptions o;
  o.domain_id = env.domain_id;
  o.tag = env.tag;
  o.config_uri = env.config_uri;
  return o;
}

VoxelMap room_map() {
  VoxelMapConfig c;
  c.box_min_m = Vector3d(-4.17, -3.2, -0.1);  // not a multiple of the resolution
  c.box_max_m = Vector3d(4.2, 3.2, 2.9);
  VoxelMap m = std::move(VoxelMap::create(c)).value();
  testing::Scene s;
  s.room = testing::Box{Vector3d(-3.97, -2.96, 0.01), Vector3d(4.02, 3.03, 2.71)};
  s.solids.push_back(testing::Box{Vector3d(1.03, -0.52, 0.01), Vector3d(1.77, 0.61, 1.43)});
  common::PinholeIntrinsics K;
  K.width = 160;
  K.height = 120;
  K.fx = K.fy = 80.0;
  K.cx = 79.5;
  K.cy = 59.5;
  for (int f = 0; f < 3; ++f) {
    Isometry3d T = Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(1.3 * f, Vector3d::UnitZ()).toRotationMatrix() *
                 common::R_body_from_optical();
    T.translation() = Vector3d(-1.0 + 0.5 * f, 0.3, 1.2);
    EXPECT_TRUE(m.integrate_depth(testing::render_depth(s, K, T), K, T).ok());
  }
  return m;
}

struct Received {
  Time stamp;
  std::string frame_id, id;
  bool binary = false;
  double resolution = 0.0;
  std::string data;
};

std::vector<Received> take_all(transport::Reader<octomap_msgs_msg_dds__Octomap_>& r) {
  std::vector<Received> out;
  r.take([&](const octomap_msgs_msg_dds__Octomap_& m, const dds_sample_info_t&) {
    Received x;
    x.stamp = transport::from_msg(m.header.stamp);
    x.frame_id = std::string(transport::view_string(m.header.frame_id));
    x.id = std::string(transport::view_string(m.id));
    x.binary = m.binary;
    x.resolution = m.resolution;
    const auto bytes = transport::view(m.data);
    x.data.assign(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    out.push_back(std::move(x));
  });
  return out;
}

// Waits for one sample (DDS delivery is asynchronous; the wait is not a timing assertion).
std::vector<Received> wait_take(transport::Reader<octomap_msgs_msg_dds__Octomap_>& r) {
  std::vector<Received> got;
  for (int i = 0; i < 100 && got.empty(); ++i) {
    r.wait(std::chrono::milliseconds(100));
    got = take_all(r);
  }
  return got;
}

void expect_decodes_to(const Received& msg, const VoxelMap& map) {
  EXPECT_TRUE(msg.binary);
  EXPECT_EQ(msg.id, "OcTree");
  EXPECT_DOUBLE_EQ(msg.resolution, map.resolution_m());
  octomap::OcTree tree(msg.resolution);
  std::istringstream s(msg.data);
  tree.readBinaryData(s);
  ASSERT_GT(tree.size(), 0u);
  const Vector3i k0 = octomap_key_offset(map).value();
  int64_t bad = 0;
  int64_t occupied = 0;
  for (size_t i = 0; i < map.voxel_count(); ++i) {
    const Vector3i k = k0 + map.voxel_of_index(i);
    const octomap::OcTreeNode* n = tree.search(octomap::OcTreeKey(
        static_cast<octomap::key_type>(k.x()), static_cast<octomap::key_type>(k.y()),
        static_cast<octomap::key_type>(k.z())));
    VoxelState s_tree = VoxelState::kUnknown;
    if (n) s_tree = tree.isNodeOccupied(n) ? VoxelState::kOccupied : VoxelState::kFree;
    bad += s_tree != static_cast<VoxelState>(map.state_data()[i]);
    occupied += s_tree == VoxelState::kOccupied;
  }
  EXPECT_EQ(bad, 0);
  EXPECT_GT(occupied, 100);
}

TEST(OctomapPublisher, ConfigValidation) {
  transport::Participant p(private_domain("OctomapPublisherConfig"));
  OctomapPublisherConfig c;
  EXPECT_DOUBLE_EQ(c.publish_rate_hz, 0.2);
  EXPECT_EQ(c.frame_id, "world");
  c.publish_rate_hz = 0.0;
  EXPECT_FALSE(OctomapPublisher::create(p, c).ok());
  c = {};
  c.frame_id = "";
  auto r = OctomapPublisher::create(p, c);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("frame_id"), std::string::npos);
}

TEST(OctomapPublisher, PublishesDecodableMapsAtMostAtTheRate) {
  transport::Participant p(private_domain("OctomapPublisherRate"));
  auto pub = OctomapPublisher::create(p, {});
  ASSERT_TRUE(pub.ok()) << pub.error().message;
  transport::Reader<octomap_msgs_msg_dds__Octomap_> reader(p, transport::topics::kOctomap);
  ASSERT_TRUE(reader.wait_for_writers(1, std::chrono::seconds(10)));

  // An empty map is not published and does not use up the slot.
  VoxelMapConfig small;
  small.box_min_m = Vector3d(0, 0, 0);
  small.box_max_m = Vector3d(1, 1, 1);
  const VoxelMap empty = std::move(VoxelMap::create(small)).value();
  const Time t0 = Time::from_seconds(100.0);
  auto e = (*pub)->maybe_publish(empty, t0);
  ASSERT_TRUE(e.ok());
  EXPECT_FALSE(*e);

  VoxelMap map = room_map();
  auto first = (*pub)->maybe_publish(map, t0);
  ASSERT_TRUE(first.ok()) << first.error().message;
  EXPECT_TRUE(*first);
  std::vector<Received> got = wait_take(reader);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].stamp, t0);
  EXPECT_EQ(got[0].frame_id, "world");
  expect_decodes_to(got[0], map);

  // 0.2 Hz: nothing before t0 + 5 s, then the next map.
  for (double dt : {0.1, 1.0, 4.999}) {
    auto r = (*pub)->maybe_publish(map, t0 + Duration::from_seconds(dt));
    ASSERT_TRUE(r.ok());
    EXPECT_FALSE(*r) << dt;
  }
  EXPECT_EQ((*pub)->published(), 1u);
  VoxelBox b;
  b.expand(Vector3i(5, 5, 5));
  b.expand(Vector3i(12, 9, 7));
  map.set_state(b, VoxelState::kOccupied);
  const Time t1 = t0 + Duration::from_seconds(5.0);
  auto second = (*pub)->maybe_publish(map, t1);
  ASSERT_TRUE(second.ok());
  EXPECT_TRUE(*second);
  got = wait_take(reader);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].stamp, t1);
  expect_decodes_to(got[0], map);
  EXPECT_TRUE(take_all(reader).empty());
  EXPECT_EQ((*pub)->published(), 2u);
  EXPECT_EQ((*pub)->writer().raw().written(), 2u);

  // A clock that restarts (earlier stamp) publishes again.
  auto restarted = (*pub)->maybe_publish(map, Time::from_seconds(1.0));
  ASSERT_TRUE(restarted.ok());
  EXPECT_TRUE(*restarted);

  // Latched: a reader created later gets the last map.
  transport::Reader<octomap_msgs_msg_dds__Octomap_> late(p, transport::topics::kOctomap);
  got = wait_take(late);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].stamp, Time::from_seconds(1.0));
  expect_decodes_to(got[0], map);
}

TEST(OctomapPublisher, MapBeyondTheKeyRangeIsAnError) {
  transport::Participant p(private_domain("OctomapPublisherRange"));
  auto pub = OctomapPublisher::create(p, {});
  ASSERT_TRUE(pub.ok());
  VoxelMapConfig c;
  c.box_min_m = Vector3d(3270, 0, 0);
  c.box_max_m = Vector3d(3280, 1, 1);
  VoxelMap far = std::move(VoxelMap::create(c)).value();
  far.set_state(Vector3i(0, 0, 0), VoxelState::kOccupied);
  auto r = (*pub)->maybe_publish(far, Time::from_seconds(1.0));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("key range"), std::string::npos);
  EXPECT_EQ((*pub)->published(), 0u);
}

}  // namespace
}  // namespace sage::mapping
