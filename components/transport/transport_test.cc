#include <unistd.h>

#include <cstdlib>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "sage_msgs/reflection.h"

#include "components/transport/clock_feed.h"
#include "components/transport/convert.h"
#include "components/transport/endpoint.h"
#include "components/transport/participant.h"
#include "components/transport/sequence.h"
#include "components/transport/topics.h"

namespace sage::transport {
namespace {

// A private domain + tag per test so ctest -j runs them in parallel.
DomainOptions private_domain(const std::string& name) {
  DomainOptions o;
  o.domain_id = 1 + static_cast<uint32_t>((std::hash<std::string>{}(name) + getpid()) % 230);
  o.tag = "u" + std::to_string(getpid()) + "_" + name;
  o.config_uri = std::string("file://") + SAGE_SOURCE_DIR + "/deploy/dds/localhost.xml";
  return o;
}

TEST(DomainOptions, FlagsOverrideAndAreConsumed) {
  DomainOptions o;
  std::vector<std::string> args{"echo", "--domain", "42", "rt/x", "--tag", "abc", "--count", "3"};
  o.consume_flags(args);
  EXPECT_EQ(o.domain_id, 42u);
  EXPECT_EQ(o.tag, "abc");
  EXPECT_EQ(args, (std::vector<std::string>{"echo", "rt/x", "--count", "3"}));
}

TEST(DomainOptions, RejectsBadValues) {
  DomainOptions o;
  std::vector<std::string> a1{"--domain", "233"};
  EXPECT_THROW(o.consume_flags(a1), std::invalid_argument);
  std::vector<std::string> a2{"--domain", "x1"};
  EXPECT_THROW(o.consume_flags(a2), std::invalid_argument);
  std::vector<std::string> a3{"--tag"};
  EXPECT_THROW(o.consume_flags(a3), std::invalid_argument);
  std::vector<std::string> a4{"--tag", "a b<"};
  EXPECT_THROW(o.consume_flags(a4), std::invalid_argument);
}

TEST(DomainOptions, FromEnvironment) {
  setenv("SAGE_DDS_DOMAIN", "17", 1);
  setenv("SAGE_DDS_TAG", "envtag", 1);
  auto o = DomainOptions::from_environment();
  EXPECT_EQ(o.domain_id, 17u);
  EXPECT_EQ(o.tag, "envtag");
  setenv("SAGE_DDS_DOMAIN", "-3", 1);
  EXPECT_THROW(DomainOptions::from_environment(), std::invalid_argument);
  unsetenv("SAGE_DDS_DOMAIN");
  unsetenv("SAGE_DDS_TAG");
}

TEST(DomainOptions, TagIsLayeredAfterTheProfile) {
  DomainOptions o;
  o.config_uri = "file:///x.xml";
  o.tag = "t1";
  const std::string c = o.cyclone_config();
  EXPECT_EQ(c.rfind("file:///x.xml,", 0), 0u) << c;
  EXPECT_NE(c.find("<Tag>t1</Tag>"), std::string::npos) << c;
}

TEST(Topics, NamesAreUniqueRosStyleAndTypesAreKnown) {
  std::set<std::string_view> names;
  for (const auto& t : all_topics()) {
    EXPECT_TRUE(names.insert(t.name).second) << "duplicate topic " << t.name;
    EXPECT_TRUE(t.name == "rt/clock" || t.name.rfind("rt/sage/", 0) == 0) << t.name;
    const auto* type = msgs::find_type(t.type_name);
    ASSERT_NE(type, nullptr) << t.type_name;
    EXPECT_STREQ(type->descriptor->m_typename, std::string(t.type_name).c_str());
    EXPECT_NE(t.type_name.find("::msg::dds_::"), std::string_view::npos) << t.type_name;
  }
}

TEST(Topics, CoreTopicsMatchTheArchitectureTable) {
  // The names in docs/architecture.md's core topic table are part of the interface.
  const std::vector<std::pair<std::string_view, std::string_view>> core = {
      {"rt/clock", "rosgraph_msgs::msg::dds_::Clock_"},
      {"rt/sage/camera/depth", "sensor_msgs::msg::dds_::Image_"},
      {"rt/sage/camera/depth/camera_info", "sensor_msgs::msg::dds_::CameraInfo_"},
      {"rt/sage/camera/color", "sensor_msgs::msg::dds_::Image_"},
      {"rt/sage/camera/color/compressed", "sensor_msgs::msg::dds_::CompressedImage_"},
      {"rt/sage/camera/color/camera_info", "sensor_msgs::msg::dds_::CameraInfo_"},
      {"rt/sage/odometry", "nav_msgs::msg::dds_::Odometry_"},
      {"rt/sage/clip/patches", "sage_msgs::msg::dds_::PatchEmbeddings_"},
      {"rt/sage/clip/query", "sage_msgs::msg::dds_::TextQuery_"},
      {"rt/sage/clip/query_embedding", "sage_msgs::msg::dds_::QueryEmbedding_"},
      {"rt/sage/mission/command", "sage_msgs::msg::dds_::MissionCommand_"},
      {"rt/sage/mission/status", "sage_msgs::msg::dds_::MissionStatus_"},
      {"rt/sage/planner/trajectory", "sage_msgs::msg::dds_::PolyTrajectory_"},
      {"rt/sage/planner/setpoint", "sage_msgs::msg::dds_::Setpoint_"},
      {"rt/sage/semantics/objects", "sage_msgs::msg::dds_::ObjectInstances_"},
      {"rt/sage/map/octomap", "octomap_msgs::msg::dds_::Octomap_"},
      {"rt/sage/viz/markers", "visualization_msgs::msg::dds_::MarkerArray_"},
      {"rt/sage/sim/instance", "sensor_msgs::msg::dds_::Image_"},
      {"rt/sage/sim/ground_truth", "sage_msgs::msg::dds_::SimGroundTruth_"},
  };
  for (const auto& [name, type] : core) {
    const TopicInfo* t = find_topic(name);
    ASSERT_NE(t, nullptr) << name;
    EXPECT_EQ(t->type_name, type) << name;
  }
  EXPECT_EQ(find_topic("rt/sage/nope"), nullptr);
}

TEST(Profiles, EveryDeployedProfileIsAcceptedByCyclone) {
  setenv("SAGE_DDS_IFACE", "lo", 1);
  setenv("SAGE_DDS_PEER", "127.0.0.1", 1);
  uint32_t domain = 200 + static_cast<uint32_t>(getpid() % 30);
  for (const char* profile : {"localhost.xml", "wifi-drone.xml", "wifi-workstation.xml"}) {
    DomainOptions o;
    o.domain_id = domain++;
    o.config_uri = std::string("file://") + SAGE_SOURCE_DIR + "/deploy/dds/" + profile;
    o.tag = "profiletest";
    EXPECT_NO_THROW({ Participant p(o); }) << profile;
  }
  DomainOptions bad;
  bad.domain_id = domain;
  bad.config_uri = "<CycloneDDS><Domain><NoSuchElement>1</NoSuchElement></Domain></CycloneDDS>";
  EXPECT_THROW({ Participant p(bad); }, DdsError);
}

common::Image pattern_image(uint32_t w, uint32_t h, uint32_t seq) {
  auto img = common::Image::create(w, h, common::Encoding::kDepth16UC1,
                                   common::Time::from_nanoseconds(1000 + seq), "depth_optical");
  for (uint32_t y = 0; y < h; ++y) {
    for (uint32_t x = 0; x < w; ++x) {
      img.set<uint16_t>(x, y, static_cast<uint16_t>((x * 7 + y * 13 + seq * 31) & 0xffff));
    }
  }
  return img;
}

TEST(Endpoints, ImageRoundTripIsBitExact) {
  Participant pub(private_domain("roundtrip"));
  Participant sub(private_domain("roundtrip"));
  Writer<sensor_msgs_msg_dds__Image_> w(pub, topics::kDepth);
  Reader<sensor_msgs_msg_dds__Image_> r(sub, topics::kDepth);
  ASSERT_TRUE(w.wait_for_readers(1, std::chrono::seconds(10)));
  const auto img = pattern_image(640, 480, 5);
  auto msg = borrow_msg(img);
  ASSERT_EQ(w.write(msg), WriteResult::kOk);
  std::optional<common::Image> got;
  for (int i = 0; i < 100 && !got; ++i) {
    r.wait(std::chrono::milliseconds(100));
    r.take([&](const sensor_msgs_msg_dds__Image_& m, const dds_sample_info_t&) {
      auto c = from_msg(m);
      ASSERT_TRUE(c.ok()) << c.rejection.detail;
      got = std::move(*c.value);
    });
  }
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->data, img.data);
  EXPECT_EQ(got->stamp, img.stamp);
  EXPECT_EQ(got->frame_id, "depth_optical");
  EXPECT_EQ(got->encoding, common::Encoding::kDepth16UC1);
}

TEST(Endpoints, LatchedTopicReachesALateJoiner) {
  Participant pub(private_domain("latched"));
  Writer<sage_msgs_msg_dds__MissionStatus_> w(pub, topics::kMissionStatus);
  sage_msgs_msg_dds__MissionStatus_ st{};
  std::string id = "m1", planner = "falcon", query = "chair", message = "ok";
  st.mission_id = borrow(id);
  st.planner = borrow(planner);
  st.query = borrow(query);
  st.message = borrow(message);
  st.header.frame_id = borrow(id);
  st.explored_m3 = 12.5;
  ASSERT_EQ(w.write(st), WriteResult::kOk);
  // The reader appears after the write.
  Participant sub(private_domain("latched"));
  Reader<sage_msgs_msg_dds__MissionStatus_> r(sub, topics::kMissionStatus);
  double explored = -1;
  for (int i = 0; i < 100 && explored < 0; ++i) {
    r.wait(std::chrono::milliseconds(100));
    r.take([&](const sage_msgs_msg_dds__MissionStatus_& m, const dds_sample_info_t&) {
      explored = m.explored_m3;
      EXPECT_EQ(view_string(m.query), "chair");
    });
  }
  EXPECT_EQ(explored, 12.5);
}

// Several text queries written at once all reach a reader that is there and one that joins
// later (the requests profile keeps 16; latched would keep only the last).
TEST(Endpoints, SeveralRequestsAllReachLiveAndLateReaders) {
  Participant pub(private_domain("requests"));
  Writer<sage_msgs_msg_dds__TextQuery_> w(pub, topics::kTextQuery);
  Participant sub(private_domain("requests"));
  Reader<sage_msgs_msg_dds__TextQuery_> live(sub, topics::kTextQuery);
  ASSERT_TRUE(w.wait_for_readers(1, std::chrono::seconds(5)));
  const std::vector<std::string> texts = {"bed", "sofa", "door"};
  for (size_t k = 0; k < texts.size(); ++k) {
    const TextQuery q{static_cast<uint32_t>(k + 1), common::Time::from_seconds(1), texts[k]};
    ASSERT_EQ(w.write(borrow_msg(q)), WriteResult::kOk);
  }
  auto collect = [&](Reader<sage_msgs_msg_dds__TextQuery_>& r) {
    std::vector<std::string> got;
    for (int i = 0; i < 50 && got.size() < texts.size(); ++i) {
      r.wait(std::chrono::milliseconds(100));
      r.take([&](const sage_msgs_msg_dds__TextQuery_& m, const dds_sample_info_t&) {
        got.emplace_back(view_string(m.text));
      });
    }
    return got;
  };
  EXPECT_EQ(collect(live), texts);
  Reader<sage_msgs_msg_dds__TextQuery_> late(sub, topics::kTextQuery);
  EXPECT_EQ(collect(late), texts);
}

TEST(Endpoints, ADomainCannotBeReconfiguredInOneProcess) {
  // Tag isolation across processes is tested in tests/integration; in one process
  // a domain id has one configuration, and a conflicting one is refused clearly.
  DomainOptions a = private_domain("reconfigure");
  DomainOptions b = a;
  b.tag += "_other";
  Participant pa(a);
  Participant pb(a);  // same configuration: shares the domain
  EXPECT_THROW({ Participant pc(b); }, std::invalid_argument);
}

TEST(SimClockFeed, SimulationTimeComesFromRtClockAndNeverGoesBack) {
  Participant pub(private_domain("clockfeed"));
  Participant sub(private_domain("clockfeed"));
  Writer<rosgraph_msgs_msg_dds__Clock_> w(pub, topics::kClock);
  common::SimClock clock;
  SimClockFeed feed(sub, clock);
  ASSERT_TRUE(w.wait_for_readers(1, std::chrono::seconds(10)));
  auto send = [&](double s) {
    rosgraph_msgs_msg_dds__Clock_ c;
    c.clock = to_msg(common::Time::from_seconds(s));
    w.write(c);
  };
  send(5.0);
  send(5.5);
  send(4.0);  // backwards: rejected
  size_t applied = 0;
  for (int i = 0; i < 100 && applied + feed.rejected() < 3; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    applied += feed.pump();
  }
  EXPECT_EQ(applied, 2u);
  EXPECT_EQ(feed.rejected(), 1u);
  EXPECT_EQ(clock.now(), common::Time::from_seconds(5.5));
  EXPECT_TRUE(clock.is_simulated());
}

}  // namespace
}  // namespace sage::transport
