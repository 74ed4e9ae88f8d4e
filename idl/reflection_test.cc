// Tests of the generated message library: type table, traits, printers, @final/XCDR1.
#include "sage_msgs/reflection.h"

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>
#include <dds/ddsi/ddsi_sertype.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "sage_msgs/builtin_interfaces.h"
#include "sage_msgs/geometry_msgs.h"
#include "sage_msgs/nav_msgs.h"
#include "sage_msgs/octomap_msgs.h"
#include "sage_msgs/printers.h"
#include "sage_msgs/rosgraph_msgs.h"
#include "sage_msgs/sage_msgs.h"
#include "sage_msgs/sensor_msgs.h"
#include "sage_msgs/traits.h"
#include "sage_msgs/visualization_msgs.h"

namespace sage::msgs {
namespace {

using nlohmann::json;

// Every struct defined in idl/*.idl (kept by hand on purpose: adding a type without
// touching this list fails AllStructsAreListed).
const std::set<std::string> kExpectedTypes = {
    "builtin_interfaces::msg::dds_::Duration_",
    "builtin_interfaces::msg::dds_::Time_",
    "geometry_msgs::msg::dds_::Point_",
    "geometry_msgs::msg::dds_::Pose_",
    "geometry_msgs::msg::dds_::PoseStamped_",
    "geometry_msgs::msg::dds_::PoseWithCovariance_",
    "geometry_msgs::msg::dds_::Quaternion_",
    "geometry_msgs::msg::dds_::Twist_",
    "geometry_msgs::msg::dds_::TwistWithCovariance_",
    "geometry_msgs::msg::dds_::Vector3_",
    "nav_msgs::msg::dds_::Odometry_",
    "octomap_msgs::msg::dds_::Octomap_",
    "rosgraph_msgs::msg::dds_::Clock_",
    "sage_msgs::msg::dds_::Ack_",
    "sage_msgs::msg::dds_::Box_",
    "sage_msgs::msg::dds_::ComponentHealth_",
    "sage_msgs::msg::dds_::Detection_",
    "sage_msgs::msg::dds_::Detections_",
    "sage_msgs::msg::dds_::GoalDecision_",
    "sage_msgs::msg::dds_::FoundObject_",
    "sage_msgs::msg::dds_::Heartbeat_",
    "sage_msgs::msg::dds_::MissionCommand_",
    "sage_msgs::msg::dds_::MissionStatus_",
    "sage_msgs::msg::dds_::ObjectCandidate_",
    "sage_msgs::msg::dds_::ObjectInstance_",
    "sage_msgs::msg::dds_::ObjectInstances_",
    "sage_msgs::msg::dds_::PatchEmbeddings_",
    "sage_msgs::msg::dds_::PolySegment_",
    "sage_msgs::msg::dds_::PolyTrajectory_",
    "sage_msgs::msg::dds_::QueryEmbedding_",
    "sage_msgs::msg::dds_::QueryStatus_",
    "sage_msgs::msg::dds_::Query_",
    "sage_msgs::msg::dds_::ReasonCount_",
    "sage_msgs::msg::dds_::Setpoint_",
    "sage_msgs::msg::dds_::SimGroundTruth_",
    "sage_msgs::msg::dds_::SimObject_",
    "sage_msgs::msg::dds_::StageTiming_",
    "sage_msgs::msg::dds_::TextQuery_",
    "std_msgs::msg::dds_::ColorRGBA_",
    "std_msgs::msg::dds_::Header_",
    "sensor_msgs::msg::dds_::CameraInfo_",
    "sensor_msgs::msg::dds_::CompressedImage_",
    "sensor_msgs::msg::dds_::Image_",
    "sensor_msgs::msg::dds_::RegionOfInterest_",
    "visualization_msgs::msg::dds_::Marker_",
    "visualization_msgs::msg::dds_::MarkerArray_",
    "visualization_msgs::msg::dds_::MeshFile_",
    "visualization_msgs::msg::dds_::UVCoordinate_",
};

template <class T>
T zeroed() {
  T v;
  std::memset(&v, 0, sizeof(v));
  return v;
}

char* cstr(const char* s) { return const_cast<char*>(s); }

// Control type: ops of an @appendable struct {int32 x;} as idlc emits them (DLC header).
constexpr uint32_t kAppendableInt32Ops[] = {
    static_cast<uint32_t>(DDS_OP_DLC),
    static_cast<uint32_t>(DDS_OP_ADR) | static_cast<uint32_t>(DDS_OP_TYPE_4BY), 0u,
    static_cast<uint32_t>(DDS_OP_RTS)};

// ---------------------------------------------------------------------------------------------
// Type table and traits

TEST(TypeTable, AllStructsAreListed) {
  std::set<std::string> names;
  for (const TypeInfo& t : all_types()) names.insert(std::string(t.name));
  EXPECT_EQ(names, kExpectedTypes);
  EXPECT_EQ(all_types().size(), kExpectedTypes.size()) << "duplicate entries";
}

TEST(TypeTable, DescriptorTypeNameAndSizeMatch) {
  for (const TypeInfo& t : all_types()) {
    SCOPED_TRACE(std::string(t.name));
    ASSERT_NE(t.descriptor, nullptr);
    EXPECT_EQ(std::string_view(t.descriptor->m_typename), t.name);
    EXPECT_EQ(t.descriptor->m_size, t.sample_size);
    EXPECT_EQ(t.descriptor->m_nkeys, 0u) << "types must be keyless (ROS 2)";
    EXPECT_NE(t.visit, nullptr);
  }
}

TEST(TypeTable, FindType) {
  for (const TypeInfo& t : all_types()) EXPECT_EQ(find_type(t.name), &t);
  EXPECT_EQ(find_type("sensor_msgs::msg::dds_::Image"), nullptr);
  EXPECT_EQ(find_type(""), nullptr);
  EXPECT_EQ(find_type("zzz"), nullptr);
}

TEST(Traits, MatchIdlcNamesAndTable) {
  EXPECT_STREQ(MsgTraits<sensor_msgs_msg_dds__Image_>::kTypeName, "sensor_msgs::msg::dds_::Image_");
  EXPECT_EQ(MsgTraits<sensor_msgs_msg_dds__Image_>::descriptor(),
            &sensor_msgs_msg_dds__Image__desc);
  EXPECT_EQ(MsgTraits<nav_msgs_msg_dds__Odometry_>::descriptor(),
            &nav_msgs_msg_dds__Odometry__desc);
  EXPECT_EQ(MsgTraits<sage_msgs_msg_dds__PatchEmbeddings_>::descriptor(),
            &sage_msgs_msg_dds__PatchEmbeddings__desc);
  static_assert(DdsMessage<visualization_msgs_msg_dds__MarkerArray_>);
  static_assert(!DdsMessage<int>);
  EXPECT_EQ(&type_info<rosgraph_msgs_msg_dds__Clock_>(),
            find_type("rosgraph_msgs::msg::dds_::Clock_"));
  EXPECT_EQ(type_info<sage_msgs_msg_dds__MissionStatus_>().sample_size,
            sizeof(sage_msgs_msg_dds__MissionStatus_));
}

TEST(Constants, RosValues) {
  EXPECT_EQ(visualization_msgs_msg_dds__Marker_Constants_TRIANGLE_LIST, 11);
  EXPECT_EQ(visualization_msgs_msg_dds__Marker_Constants_DELETEALL, 3);
  EXPECT_EQ(sage_msgs_msg_dds__MissionCommand_Constants_SET_QUERY, 2);
  EXPECT_EQ(sage_msgs_msg_dds__MissionStatus_Constants_FAILED, 7);
  EXPECT_STREQ(sage_msgs_msg_dds__MissionCommand_Constants_PLANNER_FALCON, "falcon");
}

// ---------------------------------------------------------------------------------------------
// @final / XCDR1 (what ROS 2 and Fast DDS need, dds-notes.md)

TEST(Extensibility, EveryTypeIsFinalAndXcdr1) {
  for (const TypeInfo& t : all_types()) {
    SCOPED_TRACE(std::string(t.name));
    const dds_topic_descriptor_t& d = *t.descriptor;
    ddsi_sertype_extensibility ext = DDSI_SERTYPE_EXT_MUTABLE;
    ASSERT_TRUE(dds_stream_extensibility(d.m_ops, &ext));
    EXPECT_EQ(ext, DDSI_SERTYPE_EXT_FINAL);
    // Walks nested types too: any appendable/mutable member type would force XCDR2.
    EXPECT_EQ(dds_stream_minimum_xcdr_version(d.m_ops), 1u);
    if (d.m_flagset & DDS_TOPIC_RESTRICT_DATA_REPRESENTATION) {
      EXPECT_NE(d.restrict_data_representation & DDS_DATA_REPRESENTATION_FLAG_XCDR1, 0u);
    }
  }
}

TEST(Extensibility, CheckDetectsAppendable) {
  const uint32_t* const kOps = kAppendableInt32Ops;
  ddsi_sertype_extensibility ext = DDSI_SERTYPE_EXT_FINAL;
  ASSERT_TRUE(dds_stream_extensibility(kOps, &ext));
  EXPECT_EQ(ext, DDSI_SERTYPE_EXT_APPENDABLE);
  EXPECT_EQ(dds_stream_minimum_xcdr_version(kOps), 2u);
}

// What a default-QoS writer of each type actually offers.
class WriterRepresentation : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string xml =
        "<General><Interfaces><NetworkInterface address=\"127.0.0.1\"/></Interfaces>"
        "<AllowMulticast>false</AllowMulticast></General>"
        "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
        "<Peers><Peer address=\"127.0.0.1\"/></Peers>"
        "<Tag>msgs_reflection_test_" +
        std::to_string(getpid()) + "</Tag></Discovery>";
    domain_ = dds_create_domain(kDomainId, xml.c_str());
    ASSERT_GT(domain_, 0) << dds_strretcode(domain_);
    participant_ = dds_create_participant(kDomainId, nullptr, nullptr);
    ASSERT_GT(participant_, 0) << dds_strretcode(participant_);
  }
  void TearDown() override {
    if (domain_ > 0) dds_delete(domain_);
  }

  // Data representations a default writer of the type offers.
  std::vector<dds_data_representation_id_t> writer_representations(
      const dds_topic_descriptor_t* desc, const std::string& topic_name) {
    std::vector<dds_data_representation_id_t> out;
    const dds_entity_t topic =
        dds_create_topic(participant_, desc, topic_name.c_str(), nullptr, nullptr);
    EXPECT_GT(topic, 0) << dds_strretcode(topic);
    if (topic <= 0) return out;
    const dds_entity_t writer = dds_create_writer(participant_, topic, nullptr, nullptr);
    EXPECT_GT(writer, 0) << dds_strretcode(writer);
    if (writer <= 0) return out;
    dds_qos_t* qos = dds_create_qos();
    EXPECT_EQ(dds_get_qos(writer, qos), DDS_RETCODE_OK);
    uint32_t n = 0;
    dds_data_representation_id_t* values = nullptr;
    if (dds_qget_data_representation(qos, &n, &values)) out.assign(values, values + n);
    dds_free(values);
    dds_delete_qos(qos);
    dds_delete(writer);
    dds_delete(topic);
    return out;
  }

  static constexpr dds_domainid_t kDomainId = 229;
  dds_entity_t domain_ = 0;
  dds_entity_t participant_ = 0;
};

// Cyclone 0.10.2 gives a default writer of an XCDR1-capable (@final) type the list
// {XCDR1, XCDR2} and serialises with the first entry; an @appendable type gets {XCDR2} only
// (the failure mode in dds-notes.md: matched, but ROS / Fast DDS never receive a sample).
TEST_F(WriterRepresentation, EveryTypeWritesXcdr1) {
  for (const TypeInfo& t : all_types()) {
    SCOPED_TRACE(std::string(t.name));
    std::string topic = "rt/sage/test/" + std::string(t.name);
    for (char& c : topic) {
      if (c == ':') c = '_';
    }
    const auto reprs = writer_representations(t.descriptor, topic);
    ASSERT_FALSE(reprs.empty());
    EXPECT_EQ(reprs.front(), DDS_DATA_REPRESENTATION_XCDR1);
  }
}

TEST_F(WriterRepresentation, AppendableControlWritesXcdr2) {
  struct Appendable {
    int32_t x;
  };
  const uint32_t* const kOps = kAppendableInt32Ops;
  const dds_topic_descriptor_t desc = {
      .m_size = sizeof(Appendable),
      .m_align = alignof(Appendable),
      .m_flagset = 0u,
      .m_nkeys = 0u,
      .m_typename = "sage_test::Appendable_",
      .m_keys = nullptr,
      .m_nops = 2u,
      .m_ops = kOps,
      .m_meta = "",
      .type_information = {.data = nullptr, .sz = 0u},
      .type_mapping = {.data = nullptr, .sz = 0u},
      .restrict_data_representation = 0u,
  };
  const std::vector<dds_data_representation_id_t> xcdr2 = {DDS_DATA_REPRESENTATION_XCDR2};
  EXPECT_EQ(writer_representations(&desc, "rt/sage/test/appendable"), xcdr2);
}

// ---------------------------------------------------------------------------------------------
// Printers

TEST(Printers, ImageSummarisesPixelData) {
  std::vector<uint8_t> pixels(640u * 480u * 2u);
  for (size_t i = 0; i < pixels.size(); ++i) pixels[i] = static_cast<uint8_t>(i * 7u);
  auto img = zeroed<sensor_msgs_msg_dds__Image_>();
  img.header.stamp.sec = 12;
  img.header.stamp.nanosec = 345;
  img.header.frame_id = cstr("camera_optical");
  img.height = 480;
  img.width = 640;
  img.encoding = cstr("16UC1");
  img.step = 1280;
  img.data._buffer = pixels.data();
  img.data._length = static_cast<uint32_t>(pixels.size());
  img.data._maximum = img.data._length;

  const std::string s = to_json(img);
  EXPECT_LT(s.size(), 1000u) << "pixel bytes must not be printed";
  const json j = json::parse(s);
  EXPECT_EQ(j["header"]["stamp"]["sec"], 12);
  EXPECT_EQ(j["header"]["stamp"]["nanosec"], 345);
  EXPECT_EQ(j["header"]["frame_id"], "camera_optical");
  EXPECT_EQ(j["height"], 480);
  EXPECT_EQ(j["width"], 640);
  EXPECT_EQ(j["encoding"], "16UC1");
  EXPECT_EQ(j["is_bigendian"], 0);
  EXPECT_EQ(j["step"], 1280);
  EXPECT_EQ(j["data"]["_summary"], "sequence<uint8>");
  EXPECT_EQ(j["data"]["length"], 614400);
  EXPECT_EQ(j["data"]["bytes"], 614400);
  EXPECT_EQ(j["data"]["first"], json::array({0, 7, 14, 21}));
  // Member order is the IDL order.
  EXPECT_LT(s.find("\"header\""), s.find("\"height\""));
  EXPECT_LT(s.find("\"step\""), s.find("\"data\""));

  const std::string t = to_text(img);
  EXPECT_NE(
      t.find("header:\n  stamp:\n    sec: 12\n    nanosec: 345\n  frame_id: camera_optical\n"),
      std::string::npos)
      << t;
  EXPECT_NE(t.find("\nencoding: 16UC1\n"), std::string::npos) << t;
  EXPECT_NE(t.find("\ndata: <sequence<uint8>, 614400 elements, 614400 bytes>\n"), std::string::npos)
      << t;
}

TEST(Printers, SmallSequencesPrintInFull) {
  std::vector<uint8_t> bytes = {1, 2, 255};
  auto img = zeroed<sensor_msgs_msg_dds__CompressedImage_>();
  img.format = cstr("jpeg");
  img.data._buffer = bytes.data();
  img.data._length = 3;
  const json j = json::parse(to_json(img));
  EXPECT_EQ(j["data"], json::array({1, 2, 255}));
  EXPECT_EQ(j["header"]["frame_id"], "") << "null char* prints as empty string";
  EXPECT_NE(to_text(img).find("data: [1, 2, 255]\n"), std::string::npos) << to_text(img);

  // Exactly max_array_elements: still in full; one more: summary.
  std::vector<float> emb(16, 0.25f);
  auto q = zeroed<sage_msgs_msg_dds__QueryEmbedding_>();
  q.embedding._buffer = emb.data();
  q.embedding._length = 16;
  EXPECT_TRUE(json::parse(to_json(q))["embedding"].is_array());
  emb.push_back(0.5f);
  q.embedding._buffer = emb.data();
  q.embedding._length = 17;
  const json jq = json::parse(to_json(q));
  EXPECT_EQ(jq["embedding"]["_summary"], "sequence<float>");
  EXPECT_EQ(jq["embedding"]["length"], 17);
  EXPECT_EQ(jq["embedding"]["bytes"], 68);
  EXPECT_EQ(jq["embedding"]["first"].size(), 4u);
  // Empty sequence.
  q.embedding._length = 0;
  q.embedding._buffer = nullptr;
  EXPECT_EQ(json::parse(to_json(q))["embedding"], json::array());
  EXPECT_NE(to_text(q).find("embedding: []\n"), std::string::npos);
}

TEST(Printers, OdometryNestedStructsAndCovariance) {
  auto odom = zeroed<nav_msgs_msg_dds__Odometry_>();
  odom.header.frame_id = cstr("world");
  odom.child_frame_id = cstr("body");
  odom.pose.pose.position.x = 1.5;
  odom.pose.pose.orientation.w = 1.0;
  for (int i = 0; i < 36; ++i) odom.pose.covariance[i] = i % 7 == 0 ? 0.01 : 0.0;
  odom.twist.twist.angular.z = -0.25;

  const json j = json::parse(to_json(odom));
  EXPECT_EQ(j["child_frame_id"], "body");
  EXPECT_EQ(j["pose"]["pose"]["position"]["x"], 1.5);
  EXPECT_EQ(j["pose"]["pose"]["orientation"]["w"], 1.0);
  EXPECT_EQ(j["twist"]["twist"]["angular"]["z"], -0.25);
  EXPECT_EQ(j["pose"]["covariance"]["_summary"], "double[36]");
  EXPECT_EQ(j["pose"]["covariance"]["length"], 36);
  EXPECT_EQ(j["pose"]["covariance"]["bytes"], 288);
  EXPECT_EQ(j["pose"]["covariance"]["first"], json::array({0.01, 0.0, 0.0, 0.0}));

  PrintOptions all;
  all.max_array_elements = 64;
  const json full = json::parse(to_json(odom, all));
  ASSERT_TRUE(full["pose"]["covariance"].is_array());
  ASSERT_EQ(full["pose"]["covariance"].size(), 36u);
  EXPECT_EQ(full["pose"]["covariance"][7], 0.01);
  EXPECT_EQ(full["twist"]["covariance"].size(), 36u);

  const std::string t = to_text(odom);
  EXPECT_NE(t.find("pose:\n  pose:\n    position:\n      x: 1.5\n      y: 0.0\n"),
            std::string::npos)
      << t;
  EXPECT_NE(t.find("  covariance: <double[36], 36 elements, 288 bytes>\n"), std::string::npos) << t;
  EXPECT_NE(to_text(odom, all).find("  covariance: [0.01, 0.0, 0.0"), std::string::npos);
}

TEST(Printers, StructSequencesAndEscaping) {
  sage_msgs_msg_dds__StageTiming_ stages[2] = {{cstr("map_update"), 1.25f},
                                               {cstr("a \"quoted\"\n\\name"), 0.5f}};
  auto st = zeroed<sage_msgs_msg_dds__MissionStatus_>();
  st.mission_id = cstr("m1");
  st.state = sage_msgs_msg_dds__MissionStatus_Constants_EXEC_TRAJ;
  st.planner = cstr("sage");
  st.query = cstr("chair");
  st.elapsed_s = 12.5;
  st.stage_timings._buffer = stages;
  st.stage_timings._length = 2;
  st.message = cstr("tab\there \x01 caf\xc3\xa9 bad\xff");

  const std::string s = to_json(st);
  const json j = json::parse(s);  // throws on invalid JSON / UTF-8
  EXPECT_EQ(j["state"], 4);
  ASSERT_EQ(j["stage_timings"].size(), 2u);
  EXPECT_EQ(j["stage_timings"][0]["name"], "map_update");
  EXPECT_EQ(j["stage_timings"][0]["duration_ms"], 1.25);
  EXPECT_EQ(j["stage_timings"][1]["name"], "a \"quoted\"\n\\name");
  EXPECT_EQ(j["message"], "tab\there \x01 caf\xc3\xa9 bad\xef\xbf\xbd");

  const std::string t = to_text(st);
  EXPECT_NE(t.find("stage_timings:\n- name: map_update\n  duration_ms: 1.25\n"
                   "- name: \"a \\\"quoted\\\"\\n\\\\name\"\n  duration_ms: 0.5\n"),
            std::string::npos)
      << t;
  EXPECT_NE(t.find("\nquery: chair\n"), std::string::npos) << t;

  st.stage_timings._length = 0;
  EXPECT_NE(to_text(st).find("\nstage_timings: []\n"), std::string::npos);
  EXPECT_EQ(json::parse(to_json(st))["stage_timings"], json::array());
}

TEST(Printers, NestedStructSequenceIndentation) {
  geometry_msgs_msg_dds__Point_ pts[2] = {{1.0, 2.0, 3.0}, {4.0, 5.0, 6.0}};
  auto marker = zeroed<visualization_msgs_msg_dds__Marker_>();
  marker.ns = cstr("objects");
  marker.id = 3;
  marker.type = visualization_msgs_msg_dds__Marker_Constants_SPHERE_LIST;
  marker.points._buffer = pts;
  marker.points._length = 2;
  auto array = zeroed<visualization_msgs_msg_dds__MarkerArray_>();
  array.markers._buffer = &marker;
  array.markers._length = 1;

  const json j = json::parse(to_json(array));
  ASSERT_EQ(j["markers"].size(), 1u);
  EXPECT_EQ(j["markers"][0]["type"], 7);
  EXPECT_EQ(j["markers"][0]["points"][1]["y"], 5.0);
  EXPECT_EQ(j["markers"][0]["texture"]["format"], "");
  EXPECT_TRUE(j["markers"][0].contains("mesh_use_embedded_materials"));

  const std::string t = to_text(array);
  EXPECT_EQ(t.rfind("markers:\n- header:\n    stamp:\n      sec: 0\n", 0), 0u) << t;
  EXPECT_NE(t.find("\n  ns: objects\n  id: 3\n"), std::string::npos) << t;
  EXPECT_NE(t.find("\n  points:\n  - x: 1.0\n    y: 2.0\n    z: 3.0\n  - x: 4.0\n"),
            std::string::npos)
      << t;
}

TEST(Printers, NonFiniteAndExtremeValues) {
  auto sp = zeroed<sage_msgs_msg_dds__Setpoint_>();
  sp.position.x = std::numeric_limits<double>::quiet_NaN();
  sp.position.y = std::numeric_limits<double>::infinity();
  sp.position.z = -std::numeric_limits<double>::infinity();
  sp.yaw_rad = 0.1;
  sp.trajectory_id = std::numeric_limits<uint32_t>::max();
  const json j = json::parse(to_json(sp));
  EXPECT_TRUE(j["position"]["x"].is_null());
  EXPECT_TRUE(j["position"]["y"].is_null());
  EXPECT_TRUE(j["position"]["z"].is_null());
  EXPECT_EQ(j["yaw_rad"], 0.1);
  EXPECT_EQ(j["trajectory_id"], 4294967295u);
  const std::string t = to_text(sp);
  EXPECT_NE(t.find("position:\n  x: nan\n  y: inf\n  z: -inf\n"), std::string::npos) << t;

  auto hb = zeroed<sage_msgs_msg_dds__Heartbeat_>();
  hb.node = cstr("sage-explorer");
  hb.sequence = std::numeric_limits<uint64_t>::max();
  hb.lockstep = true;
  const json jh = json::parse(to_json(hb));
  EXPECT_EQ(jh["sequence"].get<uint64_t>(), std::numeric_limits<uint64_t>::max());
  EXPECT_EQ(jh["lockstep"], true);

  auto oct = zeroed<octomap_msgs_msg_dds__Octomap_>();
  int8_t data[3] = {-128, 0, 127};
  oct.data._buffer = data;
  oct.data._length = 3;
  oct.resolution = 0.1;
  EXPECT_EQ(json::parse(to_json(oct))["data"], json::array({-128, 0, 127}));

  // Float members print their shortest float form, not the widened double.
  auto roi = zeroed<sage_msgs_msg_dds__PatchEmbeddings_>();
  roi.crop_x = 0.1f;
  EXPECT_NE(to_json(roi).find("\"crop_x\":0.1,"), std::string::npos) << to_json(roi);
}

TEST(Printers, TextStringsThatNeedQuotes) {
  auto h = zeroed<std_msgs_msg_dds__Header_>();
  const std::pair<const char*, const char*> cases[] = {
      {"", "frame_id: ''\n"},           {"true", "frame_id: \"true\"\n"},
      {"12", "frame_id: \"12\"\n"},     {"16UC1", "frame_id: 16UC1\n"},
      {"a: b", "frame_id: \"a: b\"\n"}, {"- x", "frame_id: \"- x\"\n"},
      {"#c", "frame_id: \"#c\"\n"},
  };
  for (const auto& [in, want] : cases) {
    h.frame_id = cstr(in);
    EXPECT_NE(to_text(h).find(want), std::string::npos) << in << " -> " << to_text(h);
  }
}

TEST(Printers, EveryTypePrintsZeroedSampleAsValidJson) {
  for (const TypeInfo& t : all_types()) {
    SCOPED_TRACE(std::string(t.name));
    std::vector<unsigned char> sample(t.sample_size + 16, 0);  // idlc samples are zero-valid
    const std::string s = to_json(t, sample.data(), {});
    EXPECT_TRUE(json::accept(s)) << s;
    EXPECT_FALSE(to_text(t, sample.data(), {}).empty());
  }
}

// Counts visitor calls: every begin has its end, fields precede values.
class CheckingVisitor final : public Visitor {
 public:
  void begin_struct(std::string_view type_name) override {
    EXPECT_FALSE(type_name.empty());
    ++depth_;
  }
  void end_struct() override { --depth_; }
  void field(std::string_view name) override {
    EXPECT_FALSE(name.empty());
    ++fields_;
  }
  void value(Prim, const void* v) override { EXPECT_NE(v, nullptr); }
  void primitive_array(Prim, const void*, size_t, bool) override {}
  void begin_struct_array(size_t, bool) override { ++arrays_; }
  void end_struct_array() override { --arrays_; }
  int depth_ = 0;
  int arrays_ = 0;
  int fields_ = 0;
};

TEST(Visitor, BalancedCallsAndTopLevelTypeName) {
  for (const TypeInfo& t : all_types()) {
    SCOPED_TRACE(std::string(t.name));
    std::vector<unsigned char> sample(t.sample_size + 16, 0);
    CheckingVisitor v;
    t.visit(sample.data(), v);
    EXPECT_EQ(v.depth_, 0);
    EXPECT_EQ(v.arrays_, 0);
    EXPECT_GT(v.fields_, 0);
  }
  EXPECT_EQ(prim_name(Prim::kUInt8), "uint8");
  EXPECT_EQ(prim_name(Prim::kBool), "boolean");
  EXPECT_EQ(prim_size(Prim::kDouble), 8u);
  EXPECT_EQ(prim_size(Prim::kString), sizeof(char*));
}

}  // namespace
}  // namespace sage::msgs
