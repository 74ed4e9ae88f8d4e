#include "components/transport/convert.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "components/transport/sequence.h"

namespace sage::transport {
namespace {

sensor_msgs_msg_dds__Image_ image_msg(uint32_t w, uint32_t h, uint32_t step, const char* enc,
                                      std::vector<uint8_t>& data) {
  sensor_msgs_msg_dds__Image_ m;
  std::memset(&m, 0, sizeof(m));
  static char frame[] = "depth_optical";
  m.header.frame_id = frame;
  m.header.stamp.sec = 3;
  m.header.stamp.nanosec = 500;
  m.width = w;
  m.height = h;
  m.step = step;
  m.encoding = const_cast<char*>(enc);
  borrow(m.data, data.data(), data.size());
  return m;
}

TEST(ImageConversion, AcceptsAWellFormedDepthImage) {
  std::vector<uint8_t> data(640 * 480 * 2, 7);
  auto c = from_msg(image_msg(640, 480, 1280, "16UC1", data));
  ASSERT_TRUE(c.ok()) << c.rejection.detail;
  EXPECT_EQ(c.value->encoding, common::Encoding::kDepth16UC1);
  EXPECT_EQ(c.value->stamp, common::Time::from_sec_nanosec(3, 500));
  EXPECT_EQ(c.value->data, data);
}

TEST(ImageConversion, RejectsDataLengthMismatch) {
  std::vector<uint8_t> data(640 * 480 * 2 - 1);
  auto c = from_msg(image_msg(640, 480, 1280, "16UC1", data));
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.rejection.reason, "data length");
  EXPECT_NE(c.rejection.detail.find("614399"), std::string::npos) << c.rejection.detail;
}

TEST(ImageConversion, RejectsUnknownEncoding) {
  std::vector<uint8_t> data(4 * 4);
  auto c = from_msg(image_msg(4, 4, 4, "yuv_weird", data));
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.rejection.reason, "unknown encoding");
  EXPECT_NE(c.rejection.detail.find("yuv_weird"), std::string::npos);
}

TEST(ImageConversion, RejectsShortStepZeroSizeAndBigEndian) {
  std::vector<uint8_t> data(4 * 4 * 2);
  EXPECT_FALSE(from_msg(image_msg(4, 4, 4, "16UC1", data)).ok());  // step < width*2
  std::vector<uint8_t> empty;
  EXPECT_FALSE(from_msg(image_msg(0, 480, 0, "16UC1", empty)).ok());
  auto m = image_msg(4, 4, 8, "16UC1", data);
  m.is_bigendian = 1;
  auto c = from_msg(m);
  ASSERT_FALSE(c.ok());
  EXPECT_EQ(c.rejection.reason, "big-endian");
  auto rgb = image_msg(4, 4, 12, "rgb8", data);  // 32 bytes for a 48-byte image
  EXPECT_FALSE(from_msg(rgb).ok());
}

TEST(ImageConversion, BorrowedMessageRoundTrips) {
  auto img = common::Image::create(8, 2, common::Encoding::kDepth32FC1,
                                   common::Time::from_nanoseconds(123456789012), "cam");
  img.set<float>(3, 1, 2.5F);
  auto m = borrow_msg(img);
  EXPECT_EQ(m.data._buffer, img.data.data());  // no copy
  EXPECT_FALSE(m.data._release);
  auto back = from_msg(m);
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back.value->at<float>(3, 1), 2.5F);
  EXPECT_EQ(back.value->stamp, img.stamp);
}

nav_msgs_msg_dds__Odometry_ odom_msg(double qx, double qy, double qz, double qw) {
  nav_msgs_msg_dds__Odometry_ m;
  std::memset(&m, 0, sizeof(m));
  static char world[] = "world", body[] = "body";
  m.header.frame_id = world;
  m.child_frame_id = body;
  m.pose.pose.position = {1, 2, 3};
  m.pose.pose.orientation = {qx, qy, qz, qw};
  return m;
}

TEST(OdometryConversion, AcceptsUnitAndNearlyUnitQuaternions) {
  auto c = from_msg(odom_msg(0, 0, 0, 1));
  ASSERT_TRUE(c.ok()) << c.rejection.detail;
  EXPECT_DOUBLE_EQ(c.value->T_world_body.position.y(), 2.0);
  auto near = from_msg(odom_msg(0, 0, 0, 1.0005));
  ASSERT_TRUE(near.ok());
  EXPECT_NEAR(near.value->T_world_body.orientation.norm(), 1.0, 1e-12);
}

TEST(OdometryConversion, RejectsNaNAndNonNormalisedQuaternions) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto a = from_msg(odom_msg(nan, 0, 0, 1));
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.rejection.reason, "bad quaternion");
  auto b = from_msg(odom_msg(0, 0, 0, 2));
  ASSERT_FALSE(b.ok());
  EXPECT_EQ(b.rejection.reason, "bad quaternion");
  auto m = odom_msg(0, 0, 0, 1);
  m.pose.pose.position.x = std::numeric_limits<double>::infinity();
  EXPECT_EQ(from_msg(m).rejection.reason, "non-finite position");
  auto n = odom_msg(0, 0, 0, 1);
  n.twist.twist.angular.z = nan;
  EXPECT_EQ(from_msg(n).rejection.reason, "non-finite twist");
}

TEST(OdometryConversion, RoundTrip) {
  common::Odometry o;
  o.stamp = common::Time::from_seconds(12.25);
  o.T_world_body.position = common::Vec3(1, -2, 1.5);
  o.T_world_body.orientation = common::quaternion_from_yaw(0.7);
  o.linear_velocity_body = common::Vec3(0.5, 0, 0);
  auto back = from_msg(borrow_msg(o));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back.value->stamp, o.stamp);
  EXPECT_TRUE(back.value->T_world_body.position.isApprox(o.T_world_body.position));
  EXPECT_NEAR(common::yaw_from_quaternion(back.value->T_world_body.orientation), 0.7, 1e-12);
}

TEST(PatchValidation, RejectsEmptyGridsAndBadLengths) {
  sage_msgs_msg_dds__PatchEmbeddings_ m;
  std::memset(&m, 0, sizeof(m));
  m.crop_width = 480;
  m.crop_height = 480;
  auto r = validate(m);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->reason, "empty grid");
  std::vector<float> patches(7 * 7 * 512, 0.1F), global(512, 0.1F);
  m.grid_rows = 7;
  m.grid_cols = 7;
  m.dim = 512;
  borrow(m.patches, patches.data(), patches.size() - 1);
  EXPECT_EQ(validate(m)->reason, "patch length");
  borrow(m.patches, patches.data(), patches.size());
  borrow(m.global_embedding, global.data(), 100);
  EXPECT_EQ(validate(m)->reason, "global length");
  borrow(m.global_embedding, global.data(), global.size());
  EXPECT_FALSE(validate(m).has_value());
  patches[77] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(validate(m)->reason, "non-finite embedding");
}

}  // namespace
}  // namespace sage::transport

namespace sage::transport {
namespace {
TEST(ConvertTrajectory, MessageBorrowsEverySegment) {
  trajectory::PolyTrajectory t;
  t.t0 = common::Time::from_seconds(2.5);
  t.id = 7;
  for (int i = 0; i < 3; ++i) {
    trajectory::PolySegment s;
    s.duration_s = 0.5 + i;
    s.cx = {1.0 * i, 2.0};
    s.cy = {3.0};
    s.cz = {4.0, 5.0, 6.0};
    s.cyaw = {0.1 * i};
    t.segments.push_back(s);
  }
  const std::string frame = "world";
  PolyTrajectoryMsg msg(t, frame);
  const auto& m = msg.get();
  EXPECT_EQ(from_msg(m.header.stamp), t.t0);
  EXPECT_EQ(std::string(view_string(m.header.frame_id)), "world");
  EXPECT_EQ(m.trajectory_id, 7u);
  ASSERT_EQ(m.segments._length, 3u);
  for (uint32_t i = 0; i < 3; ++i) {
    const auto& s = m.segments._buffer[i];
    EXPECT_EQ(s.duration_s, 0.5 + i);
    ASSERT_EQ(s.coef_x._length, 2u);
    EXPECT_EQ(s.coef_x._buffer[0], 1.0 * i);
    EXPECT_EQ(s.coef_z._length, 3u);
    EXPECT_EQ(s.coef_z._buffer[2], 6.0);
    EXPECT_EQ(s.coef_yaw._buffer[0], 0.1 * i);
  }
}
}  // namespace
}  // namespace sage::transport

namespace sage::transport {
namespace {
TEST(ConvertPatches, RoundTripAndNormalisationCheck) {
  clip::PatchEmbeddings p;
  p.model_id = "test-model";
  p.feature_type = "oracle";
  p.rows = 2;
  p.cols = 3;
  p.dim = 4;
  p.image_width = 640;
  p.image_height = 480;
  p.crop = clip::grid_crop(640, 480, clip::CropMode::kCenter);
  p.global = {0.5f, 0.5f, 0.5f, 0.5f};
  for (uint32_t i = 0; i < 6; ++i) {
    std::vector<float> v{1.0f + static_cast<float>(i), 2.0f, 0.0f, -1.0f};
    clip::l2_normalize(v);
    p.patches.insert(p.patches.end(), v.begin(), v.end());
  }
  const std::string frame = "color_optical";
  auto m = borrow_msg(p, common::Time::from_seconds(3.5), frame);
  auto back = from_msg(m);
  ASSERT_TRUE(back.ok()) << back.rejection.detail;
  EXPECT_EQ(back.value->stamp, common::Time::from_seconds(3.5));
  EXPECT_EQ(back.value->frame_id, frame);
  const auto& q = back.value->patches;
  EXPECT_EQ(q.model_id, p.model_id);
  EXPECT_EQ(q.feature_type, p.feature_type);
  EXPECT_EQ(q.patches, p.patches);
  EXPECT_EQ(q.global, p.global);
  EXPECT_FLOAT_EQ(q.crop.x, 80.0f);
  EXPECT_EQ(q.image_width, 640u);
  // An unnormalised patch or a missing global embedding is rejected.
  std::vector<float> bad = p.patches;
  bad[5] = 3.0f;
  borrow(m.patches, bad.data(), bad.size());
  EXPECT_EQ(from_msg(m).rejection.reason, "not normalised");
  borrow(m.patches, const_cast<float*>(p.patches.data()), p.patches.size());
  borrow(m.global_embedding, static_cast<float*>(nullptr), 0);
  EXPECT_EQ(from_msg(m).rejection.reason, "global length");
}

TEST(ConvertGoalDecision, RoundTripAndRejections) {
  mission::GoalDecision d;
  d.stamp = common::Time::from_seconds(12.25);
  d.replan = 7;
  d.trigger = "period";
  d.end = mission::CycleEnd::kGoal;
  d.kind = mission::GoalKind::kObject;
  d.instance_id = 42;
  d.start_m = {1, 2, 1.2};
  d.goal_m = {3, 2.5, 1.1};
  d.goal_yaw_rad = 0.5;
  d.path_length_m = 2.3;
  d.geometric_cost_s = 3.1;
  d.cost = 3.1;
  d.first_choice = true;
  d.instance_similarity = 0.27f;
  d.instance_similarity_normalized = 0.9f;
  d.instance_box_min_m = {3.5, 2, 0};
  d.instance_box_max_m = {4, 2.6, 0.9};
  d.has_zone = true;
  d.zone_id = 1025;
  d.zone_similarity = 0.6;
  d.sop_frontiers = 5;
  d.sop_objects = 2;
  d.candidates.push_back({42, {3, 2.5, 1.1}, 0.27f, 0.9f, {3.5, 2, 0}, {4, 2.6, 0.9}});
  d.candidates.push_back({43, {1, 1, 1}, 0.2f, 0.7f, {0, 0, 0}, {0.5, 0.5, 0.5}});
  mission::ObjectCandidate w{44, {2, 2, 1}, 0.25f, 0.8f, {1.8, 1.8, 0.5}, {2.2, 2.2, 1.5}};
  w.withheld = 7;
  d.withheld.push_back(w);
  const std::string frame = "world";
  GoalDecisionMsg msg(d, frame);
  auto back = from_msg(msg.get());
  ASSERT_TRUE(back.ok()) << back.rejection.detail;
  const mission::GoalDecision& b = *back.value;
  EXPECT_EQ(b.stamp, d.stamp);
  EXPECT_EQ(b.replan, 7u);
  EXPECT_EQ(b.trigger, "period");
  EXPECT_EQ(b.kind, mission::GoalKind::kObject);
  EXPECT_EQ(b.instance_id, 42u);
  EXPECT_EQ(b.goal_m, d.goal_m);
  EXPECT_TRUE(b.first_choice);
  EXPECT_FLOAT_EQ(b.instance_similarity_normalized, 0.9f);
  EXPECT_EQ(b.zone_id, 1025u);
  ASSERT_EQ(b.candidates.size(), 2u);
  EXPECT_EQ(b.candidates[1].instance_id, 43u);
  EXPECT_EQ(b.candidates[1].box_max_m, Eigen::Vector3d(0.5, 0.5, 0.5));
  ASSERT_EQ(b.withheld.size(), 1u);
  EXPECT_EQ(b.withheld[0].withheld, 7);
  EXPECT_EQ(mission::withheld_name(b.withheld[0].withheld), "no line of sight");

  sage_msgs_msg_dds__GoalDecision_ m = msg.get();
  m.goal_kind = 9;
  EXPECT_EQ(from_msg(m).rejection.reason, "unknown goal kind");
  m = msg.get();
  m.end = 17;
  EXPECT_EQ(from_msg(m).rejection.reason, "unknown end");
  m = msg.get();
  m.cost = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(from_msg(m).rejection.reason, "invalid decision");
  m = msg.get();
  m.end = sage_msgs_msg_dds__GoalDecision_Constants_END_FINISHED;  // a goal without a goal
  EXPECT_EQ(from_msg(m).rejection.reason, "invalid decision");
  m = msg.get();
  m.instance_box_min.x = 9.0;  // min > max
  EXPECT_NE(from_msg(m).rejection.detail.find("instance box"), std::string::npos);
  // A withheld instance must carry a reason.
  std::vector<sage_msgs_msg_dds__ObjectCandidate_> bad(msg.get().withheld._buffer,
                                                       msg.get().withheld._buffer + 1);
  bad[0].withheld = 0;
  m = msg.get();
  borrow(m.withheld, bad.data(), bad.size());
  EXPECT_EQ(from_msg(m).rejection.reason, "invalid decision");
}

TEST(ConvertMissionCommand, RoundTripOfTheMissionModel) {
  mission::MissionRequest r;
  r.command = mission::Command::kStart;
  r.mission_id = "m1";
  r.planner = mission::Planner::kSagePaper;
  r.queries = {{"fire extinguisher", 2.0}, {"person", 1.0}};
  r.box = mission::TaskBox{Eigen::Vector3d(-1, -2, 0), Eigen::Vector3d(4, 5, 3)};
  const MissionCommandMsg msg(r, common::Time::from_seconds(7));
  EXPECT_EQ(msg.get().command, sage_msgs_msg_dds__MissionCommand_Constants_START);
  EXPECT_EQ(view_string(msg.get().planner), "sage-paper");
  auto back = from_msg(msg.get());
  ASSERT_TRUE(back.ok()) << back.rejection.detail;
  EXPECT_EQ(back.value->command, mission::Command::kStart);
  EXPECT_EQ(back.value->mission_id, "m1");
  EXPECT_EQ(back.value->planner, mission::Planner::kSagePaper);
  EXPECT_EQ(back.value->queries, r.queries);
  ASSERT_TRUE(back.value->box);
  EXPECT_EQ(back.value->box->min_m, Eigen::Vector3d(-1, -2, 0));
  EXPECT_EQ(back.value->box->max_m, Eigen::Vector3d(4, 5, 3));
  EXPECT_TRUE(back.value->keep_out.empty());
  // Keep-out boxes round trip in order.
  r.keep_out = {mission::TaskBox{Eigen::Vector3d(1, 1, 0), Eigen::Vector3d(2, 3, 3)},
                mission::TaskBox{Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(0, 1, 1)}};
  const MissionCommandMsg zones(r, common::Time());
  auto kb = from_msg(zones.get());
  ASSERT_TRUE(kb.ok()) << kb.rejection.detail;
  ASSERT_EQ(kb.value->keep_out.size(), 2u);
  EXPECT_EQ(kb.value->keep_out[0].max_m, Eigen::Vector3d(2, 3, 3));
  EXPECT_EQ(kb.value->keep_out[1].min_m, Eigen::Vector3d(-1, 0, 0));
  r.time_budget_s = 90.0;
  const MissionCommandMsg budget(r, common::Time());
  EXPECT_DOUBLE_EQ(from_msg(budget.get()).value->time_budget_s, 90.0);
  r.time_budget_s = 0.0;
  r.mode = mission::Mode::kSearch;
  r.search_count = 3;
  const MissionCommandMsg search(r, common::Time());
  auto sb = from_msg(search.get());
  ASSERT_TRUE(sb.ok()) << sb.rejection.detail;
  EXPECT_EQ(sb.value->mode, mission::Mode::kSearch);
  EXPECT_EQ(sb.value->search_count, 3u);
  r.mode = mission::Mode::kMap;
  r.search_count = 1;
  r.keep_out.clear();
  // No box: all zeros on the wire, unset after.
  r.box.reset();
  const MissionCommandMsg nobox(r, common::Time());
  EXPECT_FALSE(from_msg(nobox.get()).value->box);
  // STOP carries no planner; SET_QUERY, ADD_QUERY and REMOVE_QUERY their queries.
  r = {};
  r.command = mission::Command::kStop;
  const MissionCommandMsg stop(r, common::Time());
  EXPECT_EQ(from_msg(stop.get()).value->command, mission::Command::kStop);
  for (auto c :
       {mission::Command::kSetQuery, mission::Command::kAddQuery, mission::Command::kRemoveQuery}) {
    r.command = c;
    r.queries = {{"door", 3.0}};
    const MissionCommandMsg q(r, common::Time());
    auto qb = from_msg(q.get());
    ASSERT_TRUE(qb.ok()) << qb.rejection.detail;
    EXPECT_EQ(qb.value->command, c);
    EXPECT_EQ(qb.value->queries, r.queries);
  }
}

TEST(ConvertMissionCommand, RejectsWhatTheMissionModelRefuses) {
  auto m = zeroed<sage_msgs_msg_dds__MissionCommand_>();
  std::string planner = "sage", id = "x", bad = "astar";
  m.command = sage_msgs_msg_dds__MissionCommand_Constants_START;
  m.planner = borrow(planner);
  m.mission_id = borrow(id);
  auto r = from_msg(m);  // sage without a query
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.rejection.reason, "START refused");
  EXPECT_NE(r.rejection.detail.find("needs a query"), std::string::npos);
  planner = "falcon";  // falcon flies without one
  m.planner = borrow(planner);
  EXPECT_TRUE(from_msg(m).ok());
  m.planner = borrow(bad);
  EXPECT_EQ(from_msg(m).rejection.reason, "unknown planner");
  m.planner = borrow(planner);
  m.task_box_min = {0, 0, 0};
  m.task_box_max = {1, 0, 1};  // empty in y
  EXPECT_EQ(from_msg(m).rejection.reason, "START refused");
  m.task_box_max = {1, 1, std::numeric_limits<double>::quiet_NaN()};
  EXPECT_FALSE(from_msg(m).ok());
  m.task_box_max = {1, 1, 1};
  ASSERT_TRUE(from_msg(m).ok());
  std::vector<sage_msgs_msg_dds__Box_> zones(1, {{0, 0, 0}, {1, 1, -1}});  // empty in z
  borrow(m.keep_out, zones.data(), zones.size());
  auto kr = from_msg(m);
  EXPECT_EQ(kr.rejection.reason, "START refused");
  EXPECT_NE(kr.rejection.detail.find("keep-out box 1"), std::string::npos);
  zones.assign(17, {{0, 0, 0}, {1, 1, 1}});
  borrow(m.keep_out, zones.data(), zones.size());
  EXPECT_NE(from_msg(m).rejection.detail.find("at most 16 keep-out boxes"), std::string::npos);
  borrow(m.keep_out, zones.data(), 0);
  m.time_budget_s = -5.0;
  EXPECT_NE(from_msg(m).rejection.detail.find("time budget"), std::string::npos);
  m.time_budget_s = 0.0;
  m.mode = 7;
  EXPECT_NE(from_msg(m).rejection.detail.find("unknown mission mode 7"), std::string::npos);
  m.mode = sage_msgs_msg_dds__MissionCommand_Constants_MODE_SEARCH;  // falcon cannot search
  EXPECT_NE(from_msg(m).rejection.detail.find("search mode needs"), std::string::npos);
  m.mode = 0;
  m.command = 9;
  EXPECT_EQ(from_msg(m).rejection.reason, "unknown command");
  m.command = sage_msgs_msg_dds__MissionCommand_Constants_SET_QUERY;  // no query
  EXPECT_EQ(from_msg(m).rejection.reason, "SET_QUERY refused");
  // Queries: a bad weight, a text twice, too many (refused before they are copied).
  std::string chair = "chair";
  std::vector<sage_msgs_msg_dds__Query_> qs{{borrow(chair), 0.0}};
  borrow(m.queries, qs.data(), qs.size());
  m.command = sage_msgs_msg_dds__MissionCommand_Constants_ADD_QUERY;
  EXPECT_EQ(from_msg(m).rejection.reason, "ADD_QUERY refused");
  EXPECT_NE(from_msg(m).rejection.detail.find("weight"), std::string::npos);
  qs = {{borrow(chair), 1.0}, {borrow(chair), 2.0}};
  borrow(m.queries, qs.data(), qs.size());
  EXPECT_NE(from_msg(m).rejection.detail.find("given twice"), std::string::npos);
  qs.assign(9, {borrow(chair), 1.0});
  borrow(m.queries, qs.data(), qs.size());
  EXPECT_NE(from_msg(m).rejection.detail.find("at most 8 queries"), std::string::npos);
  qs.resize(1);
  borrow(m.queries, qs.data(), qs.size());
  m.command = sage_msgs_msg_dds__MissionCommand_Constants_REMOVE_QUERY;
  EXPECT_TRUE(from_msg(m).ok());
}

TEST(ConvertQuery, TextQueryRoundTripAndRejections) {
  const TextQuery q{3, common::Time::from_seconds(2), "chair"};
  auto back = from_msg(borrow_msg(q));
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back.value->query_id, 3u);
  EXPECT_EQ(back.value->stamp, common::Time::from_seconds(2));
  EXPECT_EQ(back.value->text, "chair");
  EXPECT_EQ(from_msg(borrow_msg(TextQuery{0, {}, "chair"})).rejection.reason, "query id");
  EXPECT_EQ(from_msg(borrow_msg(TextQuery{4, {}, ""})).rejection.reason, "invalid query");
  EXPECT_EQ(from_msg(borrow_msg(TextQuery{4, {}, "a\x01"})).rejection.reason, "invalid query");
}

TEST(ConvertQuery, EmbeddingsMustBeFiniteAndOfUnitLength) {
  QueryAnswer a{5, common::Time::from_seconds(1), {"clip-vit-b32", "chair", {0.6f, 0.8f}}};
  auto back = from_msg(borrow_msg(a));
  ASSERT_TRUE(back.ok()) << back.rejection.detail;
  EXPECT_EQ(back.value->query_id, 5u);
  EXPECT_EQ(back.value->embedding.model_id, "clip-vit-b32");
  EXPECT_EQ(back.value->embedding.text, "chair");
  EXPECT_EQ(back.value->embedding.embedding, (std::vector<float>{0.6f, 0.8f}));
  a.embedding.embedding = {0.6f, 0.9f};
  auto r = from_msg(borrow_msg(a));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.rejection.detail.find("not unit length"), std::string::npos);
  a.embedding.embedding = {std::numeric_limits<float>::quiet_NaN(), 1.0f};
  EXPECT_NE(from_msg(borrow_msg(a)).rejection.detail.find("non-finite"), std::string::npos);
  a.embedding.embedding.clear();
  EXPECT_NE(from_msg(borrow_msg(a)).rejection.detail.find("empty"), std::string::npos);
}

TEST(ConvertLockstep, RegistrationAndAckCarryTheProtocolFields) {
  const std::string node = "sage-explorer";
  const auto hb = registration_msg(node, 4, common::Time::from_seconds(1));
  EXPECT_EQ(view_string(hb.node), node);
  EXPECT_EQ(hb.sequence, 4u);
  EXPECT_TRUE(hb.lockstep);
  EXPECT_FALSE(hb.has_camera);
  const lockstep::Ack ack{12, common::Time::from_seconds(0.4), 7, 1};
  const auto m = borrow_msg(ack, node);
  EXPECT_EQ(view_string(m.node), node);
  EXPECT_EQ(m.frame, 12u);
  EXPECT_EQ(from_msg(m.header.stamp), common::Time::from_seconds(0.4));
  EXPECT_EQ(m.last_command_id, 7u);
  EXPECT_EQ(m.outputs, 1u);
}

}  // namespace
}  // namespace sage::transport

namespace sage::transport {
namespace {

detection::DetectionFrame two_detections() {
  detection::DetectionFrame f;
  f.stamp = common::Time::from_nanoseconds(123456789);
  f.frame_id = "camera_color_optical";
  f.detector_id = "oracle-detector-v1";
  f.image_width = 64;
  f.image_height = 48;
  detection::Detection a;
  a.label = "chair";
  a.confidence = 0.9f;
  a.box = {2, 3, 4, 5};
  a.mask_rle = detection::encode_mask(std::vector<uint8_t>(20, 1));
  detection::Detection b = a;
  b.label = "bed";
  b.box = {10, 10, 3, 2};
  b.mask_rle = {2, 3, 1};
  f.detections = {a, b};
  return f;
}

TEST(ConvertDetections, RoundTripThroughTheMessage) {
  const auto f = two_detections();
  const DetectionsMsg msg(f);
  auto back = from_msg(msg.get());
  ASSERT_TRUE(back.ok()) << back.rejection.detail;
  EXPECT_EQ(back.value->stamp, f.stamp);
  EXPECT_EQ(back.value->frame_id, f.frame_id);
  EXPECT_EQ(back.value->detector_id, f.detector_id);
  ASSERT_EQ(back.value->detections.size(), 2u);
  EXPECT_EQ(back.value->detections[1].label, "bed");
  EXPECT_EQ(back.value->detections[1].box.x, 10u);
  EXPECT_EQ(back.value->detections[1].mask_rle, (std::vector<uint32_t>{2, 3, 1}));
  EXPECT_EQ(back.value->detections[0].confidence, 0.9f);
}

TEST(ConvertDetections, MalformedDetectionsAreRejectedWithTheReason) {
  auto f = two_detections();
  f.detections[1].mask_rle = {2, 3};  // 5 != 6
  auto r = from_msg(DetectionsMsg(f).get());
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.rejection.reason, "bad detection");
  EXPECT_NE(r.rejection.detail.find("mask runs"), std::string::npos);
  f = two_detections();
  f.detections[0].box.x = 62;  // 62 + 4 > 64
  EXPECT_FALSE(from_msg(DetectionsMsg(f).get()).ok());
  f = two_detections();
  f.detections[0].confidence = 1.5f;
  EXPECT_FALSE(from_msg(DetectionsMsg(f).get()).ok());
  f = two_detections();
  f.image_height = 0;
  EXPECT_FALSE(from_msg(DetectionsMsg(f).get()).ok());
  // A message with no detections is fine (nothing seen).
  f = two_detections();
  f.detections.clear();
  EXPECT_TRUE(from_msg(DetectionsMsg(f).get()).ok());
}

}  // namespace
}  // namespace sage::transport
