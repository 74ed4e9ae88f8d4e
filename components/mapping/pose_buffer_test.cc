#include "components/mapping/pose_buffer.h"

#include "components/common/config.h"

#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>

namespace sage::mapping {
namespace {

using common::Duration;
using common::Pose;
using common::Time;
using Eigen::Quaterniond;
using Eigen::Vector3d;

Time t_s(double s) { return Time::from_seconds(s); }

Pose pose(const Vector3d& p, double yaw_rad) {
  Pose P;
  P.position = p;
  P.orientation = Quaterniond(Eigen::AngleAxisd(yaw_rad, Vector3d::UnitZ()));
  return P;
}

PoseBuffer make(PoseBufferConfig c = {}) {
  auto r = PoseBuffer::create(c);
  EXPECT_TRUE(r.ok()) << r.error().message;
  return std::move(r).value();
}

double yaw_of(const Eigen::Isometry3d& T) { return std::atan2(T.linear()(1, 0), T.linear()(0, 0)); }

TEST(PoseBufferConfig, Validation) {
  EXPECT_TRUE(common::validate(PoseBufferConfig{}).ok());
  PoseBufferConfig c;
  c.max_age_s = 0.0;
  EXPECT_FALSE(PoseBuffer::create(c).ok());
  c = {};
  c.max_extrapolation_s = -0.1;
  EXPECT_FALSE(PoseBuffer::create(c).ok());
  EXPECT_FALSE(common::load_config_from_string<PoseBufferConfig>("max_age: 1\n").ok());
}

TEST(PoseBuffer, ExactInterpolatedAndErrorKinds) {
  PoseBuffer b = make();
  PoseLookupError why = PoseLookupError::kNone;
  auto r = b.lookup(t_s(1.0), &why);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(why, PoseLookupError::kEmpty);
  EXPECT_NE(r.error().message.find("no odometry"), std::string::npos);

  ASSERT_TRUE(b.add(t_s(10.0), pose(Vector3d(0, 0, 1), 0.0)).ok());
  ASSERT_TRUE(b.add(t_s(10.1), pose(Vector3d(1, 2, 1), 1.0)).ok());
  ASSERT_TRUE(b.add(t_s(10.2), pose(Vector3d(1, 2, 3), 1.0)).ok());

  // Exact samples.
  auto e = b.lookup(t_s(10.1), &why);
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(why, PoseLookupError::kNone);
  EXPECT_TRUE(e->translation().isApprox(Vector3d(1, 2, 1), 1e-12));
  EXPECT_NEAR(yaw_of(*e), 1.0, 1e-12);
  ASSERT_TRUE(b.lookup(t_s(10.0)).ok());
  ASSERT_TRUE(b.lookup(t_s(10.2)).ok());
  EXPECT_TRUE(b.lookup(t_s(10.2))->translation().isApprox(Vector3d(1, 2, 3), 1e-12));

  // Linear position, slerp orientation: a quarter of the way from 10.0 to 10.1.
  auto q = b.lookup(t_s(10.025));
  ASSERT_TRUE(q.ok());
  EXPECT_TRUE(q->translation().isApprox(Vector3d(0.25, 0.5, 1.0), 1e-9));
  EXPECT_NEAR(yaw_of(*q), 0.25, 1e-9);
  EXPECT_NEAR(q->linear().determinant(), 1.0, 1e-12);
  auto h = b.lookup(t_s(10.15));
  ASSERT_TRUE(h.ok());
  EXPECT_TRUE(h->translation().isApprox(Vector3d(1, 2, 2), 1e-9));

  // Older than the buffer.
  auto old = b.lookup(t_s(9.999), &why);
  ASSERT_FALSE(old.ok());
  EXPECT_EQ(why, PoseLookupError::kTooOld);
  EXPECT_NE(old.error().message.find("older than the odometry buffer [10.000000000, "
                                     "10.200000000]"),
            std::string::npos)
      << old.error().message;
  // Newer than the buffer with no extrapolation allowed: retry later.
  auto fresh = b.lookup(t_s(10.2) + Duration::from_nanoseconds(1), &why);
  ASSERT_FALSE(fresh.ok());
  EXPECT_EQ(why, PoseLookupError::kTooNew);
  EXPECT_NE(fresh.error().message.find("wait for newer odometry"), std::string::npos);
  // ...which succeeds once the odometry has arrived.
  ASSERT_TRUE(b.add(t_s(10.3), pose(Vector3d(1, 2, 5), 1.0)).ok());
  auto later = b.lookup(t_s(10.25), &why);
  ASSERT_TRUE(later.ok());
  EXPECT_EQ(why, PoseLookupError::kNone);
  EXPECT_TRUE(later->translation().isApprox(Vector3d(1, 2, 4), 1e-9));
}

TEST(PoseBuffer, ShortestRotationAcrossTheQuaternionSign) {
  PoseBuffer b = make();
  Pose a = pose(Vector3d::Zero(), 3.0);
  Pose c = pose(Vector3d::Zero(), -3.0);             // 2pi - 6 = 0.283 rad away through +-pi
  c.orientation.coeffs() = -c.orientation.coeffs();  // same rotation, other sign
  ASSERT_TRUE(b.add(t_s(1.0), a).ok());
  ASSERT_TRUE(b.add(t_s(2.0), c).ok());
  auto m = b.lookup(t_s(1.5));
  ASSERT_TRUE(m.ok());
  EXPECT_NEAR(std::abs(yaw_of(*m)), common::kPi, 1e-9);
}

TEST(PoseBuffer, ExtrapolationWithinTheLimit) {
  PoseBufferConfig c;
  c.max_extrapolation_s = 0.05;
  PoseBuffer b = make(c);
  PoseLookupError why = PoseLookupError::kNone;
  ASSERT_TRUE(b.add(t_s(1.0), pose(Vector3d(0, 0, 0), 0.0)).ok());
  // One sample: held.
  auto one = b.lookup(t_s(1.02));
  ASSERT_TRUE(one.ok());
  EXPECT_TRUE(one->translation().isZero());
  ASSERT_TRUE(b.add(t_s(1.1), pose(Vector3d(1, 0, 0), 0.2)).ok());
  auto e = b.lookup(t_s(1.15), &why);
  ASSERT_TRUE(e.ok()) << e.error().message;
  EXPECT_TRUE(e->translation().isApprox(Vector3d(1.5, 0, 0), 1e-9));
  EXPECT_NEAR(yaw_of(*e), 0.3, 1e-9);
  EXPECT_FALSE(b.lookup(t_s(1.151), &why).ok());
  EXPECT_EQ(why, PoseLookupError::kTooNew);
}

TEST(PoseBuffer, RejectsBadSamplesAndKeepsTheBuffer) {
  PoseBuffer b = make();
  ASSERT_TRUE(b.add(t_s(5.0), pose(Vector3d(1, 1, 1), 0.0)).ok());
  Pose nan_p = pose(Vector3d(std::nan(""), 0, 0), 0.0);
  auto s1 = b.add(t_s(6.0), nan_p);
  ASSERT_FALSE(s1.ok());
  EXPECT_NE(s1.error().message.find("non-finite position"), std::string::npos);
  Pose inf_q = pose(Vector3d::Zero(), 0.0);
  inf_q.orientation.w() = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(b.add(t_s(6.0), inf_q).ok());
  Pose scaled = pose(Vector3d::Zero(), 0.0);
  scaled.orientation.coeffs() *= 1.01;
  auto s2 = b.add(t_s(6.0), scaled);
  ASSERT_FALSE(s2.ok());
  EXPECT_NE(s2.error().message.find("norm"), std::string::npos) << s2.error().message;
  auto s3 = b.add(t_s(5.0), pose(Vector3d::Zero(), 0.0));
  ASSERT_FALSE(s3.ok());
  EXPECT_NE(s3.error().message.find("out of order"), std::string::npos);
  EXPECT_FALSE(b.add(t_s(4.0), pose(Vector3d::Zero(), 0.0)).ok());
  EXPECT_EQ(b.size(), 1u);
  // A quaternion off by less than the tolerance is normalised.
  Pose almost = pose(Vector3d::Zero(), 0.5);
  almost.orientation.coeffs() *= 1.0005;
  ASSERT_TRUE(b.add(t_s(6.0), almost).ok());
  auto r = b.lookup(t_s(6.0));
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR((r->linear().transpose() * r->linear() - Eigen::Matrix3d::Identity()).norm(), 0.0,
              1e-12);
}

TEST(PoseBuffer, BoundedByDurationAndCount) {
  PoseBuffer b = make();
  for (int i = 0; i <= 300; ++i) {  // 30 Hz for 10 s
    ASSERT_TRUE(b.add(t_s(i / 30.0), pose(Vector3d(i, 0, 0), 0.0)).ok());
  }
  EXPECT_EQ(b.newest(), t_s(10.0));
  EXPECT_GE(b.oldest(), t_s(8.0));
  EXPECT_LE(b.oldest(), t_s(8.0 + 1.0 / 30.0));
  PoseLookupError why = PoseLookupError::kNone;
  EXPECT_FALSE(b.lookup(t_s(7.9), &why).ok());
  EXPECT_EQ(why, PoseLookupError::kTooOld);
  EXPECT_TRUE(b.lookup(t_s(8.5)).ok());

  PoseBufferConfig c;
  c.max_samples = 5;
  PoseBuffer small = make(c);
  for (int i = 0; i < 20; ++i)
    ASSERT_TRUE(small.add(t_s(i * 0.01), pose(Vector3d::Zero(), 0)).ok());
  EXPECT_EQ(small.size(), 5u);
  EXPECT_EQ(small.oldest(), t_s(0.15));
}

TEST(PoseBuffer, InterpolationMatchesBruteForceOnRandomTrajectories) {
  // Reference: for a random t, find the bracketing pair by linear search and interpolate
  // the position; the rotation must lie on the geodesic (angles add up).
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  PoseBuffer b = make();
  std::vector<std::pair<Time, Pose>> samples;
  int64_t ns = 1000000000;
  for (int i = 0; i < 50; ++i) {
    ns += 10000000 + static_cast<int64_t>((u(rng) + 1.0) * 10000000);
    Pose p;
    p.position = Vector3d(u(rng), u(rng), u(rng)) * 10.0;
    p.orientation = Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
    ASSERT_TRUE(b.add(Time::from_nanoseconds(ns), p).ok());
    samples.emplace_back(Time::from_nanoseconds(ns), p);
  }
  for (int k = 0; k < 500; ++k) {
    const Time t = samples.front().first +
                   (samples.back().first - samples.front().first).scaled(0.5 * (u(rng) + 1.0));
    size_t i = 0;
    while (samples[i + 1].first < t) ++i;
    const auto& [ta, pa] = samples[i];
    const auto& [tb, pb] = samples[i + 1];
    const double a = (t - ta).seconds() / (tb - ta).seconds();
    auto r = b.lookup(t);
    ASSERT_TRUE(r.ok());
    EXPECT_TRUE(r->translation().isApprox(pa.position + a * (pb.position - pa.position), 1e-9));
    const Quaterniond q(r->linear());
    const double total = pa.orientation.angularDistance(pb.orientation);
    EXPECT_NEAR(pa.orientation.angularDistance(q), a * total, 1e-6);
    EXPECT_NEAR(q.angularDistance(pb.orientation), (1.0 - a) * total, 1e-6);
  }
}

}  // namespace
}  // namespace sage::mapping
