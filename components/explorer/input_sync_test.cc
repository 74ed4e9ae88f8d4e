#include "components/explorer/input_sync.h"

#include <gtest/gtest.h>

namespace sage::explorer {
namespace {

using common::Time;

Time t(double s) { return Time::from_seconds(s); }

common::Odometry odom(double s) {
  common::Odometry o;
  o.stamp = t(s);
  o.T_world_body.position = Eigen::Vector3d(s, 0, 1);
  return o;
}

common::Image depth() { return common::Image::create(4, 3, common::Encoding::kDepth32FC1); }

PatchesPtr patches() { return std::make_shared<const clip::PatchEmbeddings>(); }

lockstep::Frame frame(uint64_t n, double s, bool camera) { return {n, t(s), camera, camera}; }

const SemanticGate kGeometric{false, false};
const SemanticGate kSemantic{true, false};

TEST(InputSync, ALockstepFrameWaitsForItsOdometryAndItsDepthWhateverTheArrivalOrder) {
  InputSync s;
  const auto f = frame(1, 0.1, true);
  EXPECT_FALSE(s.take_lockstep(f, kGeometric, t(0)));
  s.add_depth(t(0.1), depth());  // the image before its pose
  EXPECT_FALSE(s.take_lockstep(f, kGeometric, t(0)));
  s.add_odometry(t(0.1), odom(0.1));
  auto tick = s.take_lockstep(f, kGeometric, t(0));
  ASSERT_TRUE(tick);
  EXPECT_EQ(tick->stamp, t(0.1));
  ASSERT_TRUE(tick->odometry);
  EXPECT_DOUBLE_EQ(tick->odometry->T_world_body.position.x(), 0.1);
  ASSERT_TRUE(tick->depth);
  EXPECT_TRUE(*tick->depth);
  EXPECT_FALSE(tick->patches);
  EXPECT_EQ(s.queued_odometry(), 0u);
  EXPECT_EQ(s.queued_depth(), 0u);
}

TEST(InputSync, AFrameWithoutCameraNeedsOnlyItsOdometryAndAFailedMessageStillDelivers) {
  InputSync s;
  s.add_odometry(t(0.2), std::nullopt);  // failed conversion: the tick still goes on
  auto tick = s.take_lockstep(frame(2, 0.2, false), kGeometric, t(0));
  ASSERT_TRUE(tick);
  EXPECT_FALSE(tick->odometry);
  EXPECT_FALSE(tick->depth);
  s.add_odometry(t(0.3), odom(0.3));
  s.add_depth(t(0.3), std::nullopt);  // a depth frame that failed conversion
  tick = s.take_lockstep(frame(3, 0.3, true), kGeometric, t(0));
  ASSERT_TRUE(tick);
  ASSERT_TRUE(tick->depth);
  EXPECT_FALSE(*tick->depth);
}

TEST(InputSync, ATickTakesOutEverythingOlderThanItsFrame) {
  InputSync s;
  s.add_odometry(t(0.05), odom(0.05));  // a frame before we registered: never announced
  s.add_depth(t(0.05), depth());
  s.add_patches(t(0.05), patches());
  s.add_odometry(t(0.1), odom(0.1));
  s.add_odometry(t(0.2), odom(0.2));
  ASSERT_TRUE(s.take_lockstep(frame(1, 0.1, false), kGeometric, t(0)));
  EXPECT_EQ(s.queued_odometry(), 1u);  // 0.2 stays
  EXPECT_EQ(s.queued_depth(), 0u);
  EXPECT_EQ(s.queued_patches(), 0u);
}

TEST(InputSync, ASemanticTickWaitsForTheQueryEmbedding) {
  InputSync s;
  s.add_odometry(t(0.1), odom(0.1));
  EXPECT_FALSE(s.take_lockstep(frame(1, 0.1, false), {true, true}, t(0)));
  EXPECT_TRUE(s.take_lockstep(frame(1, 0.1, false), kSemantic, t(0)));
}

TEST(InputSync, WithALockstepClipServerATickWaitsForItsAckAndThePatchesItCounts) {
  InputSync s;
  EXPECT_TRUE(s.on_clip_lockstep());
  EXPECT_FALSE(s.on_clip_lockstep());
  const auto f = frame(1, 0.1, true);
  s.add_odometry(t(0.1), odom(0.1));
  s.add_depth(t(0.1), depth());
  s.on_clip_heartbeat(t(100));
  EXPECT_FALSE(s.take_lockstep(f, kSemantic, t(100)));  // no Ack yet
  s.on_clip_ack(t(0.1), 1);                             // one patch message, not here yet
  EXPECT_FALSE(s.take_lockstep(f, kSemantic, t(100.1)));
  const auto p = patches();
  s.add_patches(t(0.1), p);
  auto tick = s.take_lockstep(f, kSemantic, t(100.2));
  ASSERT_TRUE(tick);
  ASSERT_TRUE(tick->patches);
  EXPECT_EQ(*tick->patches, p);
  EXPECT_FALSE(tick->clip_timed_out);
  // An Ack that counts no output completes the frame without patches.
  s.add_odometry(t(0.2), odom(0.2));
  s.on_clip_ack(t(0.2), 0);
  tick = s.take_lockstep(frame(2, 0.2, false), kSemantic, t(100.3));
  ASSERT_TRUE(tick);
  EXPECT_FALSE(tick->patches);
  // A geometric mission never waits for the CLIP server.
  s.add_odometry(t(0.3), odom(0.3));
  EXPECT_TRUE(s.take_lockstep(frame(3, 0.3, false), kGeometric, t(100.4)));
}

TEST(InputSync, ASilentClipServerIsGivenUpOnAfterTheTimeoutAndAHeartbeatingOneIsWaitedFor) {
  InputSync s(common::Duration::from_seconds(5.0));
  s.on_clip_lockstep();
  s.add_odometry(t(0.1), odom(0.1));
  const auto f = frame(1, 0.1, false);
  EXPECT_FALSE(s.take_lockstep(f, kSemantic, t(10)));  // starts waiting at 10 s
  EXPECT_FALSE(s.take_lockstep(f, kSemantic, t(14)));
  s.on_clip_heartbeat(t(14));  // alive: wait on
  EXPECT_FALSE(s.take_lockstep(f, kSemantic, t(18.9)));
  auto tick = s.take_lockstep(f, kSemantic, t(19.1));  // silent for 5.1 s
  ASSERT_TRUE(tick);
  EXPECT_TRUE(tick->clip_timed_out);
  // The next frame waits afresh.
  s.add_odometry(t(0.2), odom(0.2));
  EXPECT_FALSE(s.take_lockstep(frame(2, 0.2, false), kSemantic, t(19.2)));
}

TEST(InputSync, RealTimeTakesThePosesThenTheDepthFramesUpToTheNewestPose) {
  InputSync s;
  EXPECT_FALSE(s.take_realtime().newest);  // nothing: no tick
  s.add_depth(t(0.10), depth());
  s.add_depth(t(0.30), depth());  // newer than every pose: waits
  s.add_odometry(t(0.20), odom(0.20));
  s.add_odometry(t(0.15), std::nullopt);  // failed conversion: not a pose, still received
  s.add_odometry(t(0.05), odom(0.05));
  auto in = s.take_realtime();
  ASSERT_EQ(in.odometry.size(), 2u);
  EXPECT_EQ(in.odometry[0].stamp, t(0.05));
  EXPECT_EQ(in.odometry[1].stamp, t(0.20));
  EXPECT_EQ(in.newest, t(0.20));
  ASSERT_EQ(in.ticks.size(), 1u);
  EXPECT_EQ(in.ticks[0].stamp, t(0.10));
  EXPECT_TRUE(in.ticks[0].depth);
  EXPECT_EQ(s.queued_depth(), 1u);
  // Poses without depth frames: one tick at the newest pose.
  s.add_odometry(t(0.25), odom(0.25));
  in = s.take_realtime();
  ASSERT_EQ(in.ticks.size(), 1u);
  EXPECT_EQ(in.ticks[0].stamp, t(0.25));
  EXPECT_FALSE(in.ticks[0].depth);
}

TEST(InputSync, RealTimePatchesAreTakenInStampOrderUpToTheLimit) {
  InputSync s;
  s.add_patches(t(0.3), patches());
  s.add_patches(t(0.1), nullptr);  // failed conversion: handed on, counted by the node
  s.add_patches(t(0.2), patches());
  auto out = s.take_patches_until(t(0.2));
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].first, t(0.1));
  EXPECT_EQ(out[0].second, nullptr);
  EXPECT_EQ(out[1].first, t(0.2));
  EXPECT_EQ(s.queued_patches(), 1u);
  s.clear_patches();
  EXPECT_EQ(s.queued_patches(), 0u);
}

}  // namespace
}  // namespace sage::explorer

namespace sage::explorer {
namespace {

TEST(InputSync, AnFtuTickWaitsForTheDetectorNotTheClipServer) {
  InputSync s;
  s.on_clip_lockstep();
  EXPECT_TRUE(s.on_detector_lockstep());
  EXPECT_FALSE(s.on_detector_lockstep());
  const SemanticGate ftu{true, false, true};
  s.add_odometry(common::Time::from_seconds(0.1), std::nullopt);
  const lockstep::Frame f{1, common::Time::from_seconds(0.1), false, false};
  s.on_detector_heartbeat(common::Time::from_seconds(100));
  s.on_clip_ack(common::Time::from_seconds(0.1), 0);  // the CLIP server's Ack does not count
  EXPECT_FALSE(s.take_lockstep(f, ftu, common::Time::from_seconds(100)));
  s.on_detector_ack(common::Time::from_seconds(0.1), 1);
  EXPECT_FALSE(s.take_lockstep(f, ftu, common::Time::from_seconds(100.1)));  // its output first
  auto d = std::make_shared<const detection::DetectionFrame>();
  s.add_detections(common::Time::from_seconds(0.1), d);
  EXPECT_EQ(s.queued_detections(), 1u);
  auto tick = s.take_lockstep(f, ftu, common::Time::from_seconds(100.2));
  ASSERT_TRUE(tick);
  ASSERT_TRUE(tick->detections);
  EXPECT_EQ(*tick->detections, d);
  EXPECT_FALSE(tick->patches);
  EXPECT_EQ(s.queued_detections(), 0u);
  // A silent detector is given up on after the timeout, as a CLIP server is.
  s.add_odometry(common::Time::from_seconds(0.2), std::nullopt);
  const lockstep::Frame g{2, common::Time::from_seconds(0.2), false, false};
  EXPECT_FALSE(s.take_lockstep(g, ftu, common::Time::from_seconds(200)));
  tick = s.take_lockstep(g, ftu, common::Time::from_seconds(205.1));
  ASSERT_TRUE(tick);
  EXPECT_TRUE(tick->clip_timed_out);
}

}  // namespace
}  // namespace sage::explorer
