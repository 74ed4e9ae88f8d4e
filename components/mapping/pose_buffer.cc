#include "components/mapping/pose_buffer.h"

#include "components/common/config.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace sage::mapping {

using common::Error;
using common::Result;
using common::Status;
using common::Time;

void declare_config(PoseBufferConfig& c, common::ConfigDeclarer& d) {
  d.name("PoseBufferConfig");
  d.field("max_age_s", c.max_age_s, "s").greater_than(0.0).at_most(3600.0);
  d.field("max_extrapolation_s", c.max_extrapolation_s, "s").in_range(0.0, 1.0);
  d.field("max_samples", c.max_samples).in_range(2, 1000000);
}

std::string_view to_string(PoseLookupError e) {
  switch (e) {
    case PoseLookupError::kNone:
      return "none";
    case PoseLookupError::kEmpty:
      return "empty";
    case PoseLookupError::kTooOld:
      return "too old";
    case PoseLookupError::kTooNew:
      return "too new";
  }
  return "?";
}

Result<PoseBuffer> PoseBuffer::create(const PoseBufferConfig& config) {
  if (Status s = common::validate(config); !s.ok()) {
    return Error{"PoseBufferConfig: " + s.error().message};
  }
  return PoseBuffer(config);
}

Status PoseBuffer::add(Time stamp, const common::Pose& T_world_body) {
  const Eigen::Vector3d& p = T_world_body.position;
  const Eigen::Quaterniond& q = T_world_body.orientation;
  if (!common::is_finite(p)) {
    return Error{"pose buffer: odometry at t=" + common::to_string(stamp) +
                 " has a non-finite position"};
  }
  Result<common::Quat> qc = common::checked_quaternion(q.x(), q.y(), q.z(), q.w());
  if (!qc.ok()) {
    return Error{"pose buffer: odometry at t=" + common::to_string(stamp) + ": " +
                 qc.error().message};
  }
  if (!samples_.empty() && stamp <= samples_.back().stamp) {
    return Error{"pose buffer: odometry out of order: t=" + common::to_string(stamp) +
                 " is not after the newest sample t=" + common::to_string(samples_.back().stamp)};
  }
  samples_.push_back(Sample{stamp, p, qc.value()});
  const Time horizon = stamp - common::Duration::from_seconds(config_.max_age_s);
  while (samples_.size() > 1 && (samples_.front().stamp < horizon ||
                                 samples_.size() > static_cast<size_t>(config_.max_samples))) {
    samples_.pop_front();
  }
  return common::ok_status();
}

Result<Eigen::Isometry3d> PoseBuffer::lookup(Time t, PoseLookupError* why) const {
  auto fail = [&](PoseLookupError kind, std::string message) -> Result<Eigen::Isometry3d> {
    if (why) *why = kind;
    return Error{std::move(message)};
  };
  if (why) *why = PoseLookupError::kNone;
  if (samples_.empty()) {
    return fail(PoseLookupError::kEmpty,
                "no odometry yet for the pose at t=" + common::to_string(t));
  }
  const Time t0 = samples_.front().stamp;
  const Time t1 = samples_.back().stamp;
  const std::string span =
      " the odometry buffer [" + common::to_string(t0) + ", " + common::to_string(t1) + "]";
  if (t < t0) {
    return fail(PoseLookupError::kTooOld,
                "pose at t=" + common::to_string(t) + " is older than" + span);
  }
  const common::Duration max_extra = common::Duration::from_seconds(config_.max_extrapolation_s);
  if (t > t1 + max_extra) {
    return fail(PoseLookupError::kTooNew, "pose at t=" + common::to_string(t) + " is newer than" +
                                              span + " + max_extrapolation_s " +
                                              std::to_string(config_.max_extrapolation_s) +
                                              " s; wait for newer odometry");
  }
  auto make = [](const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = q.normalized().toRotationMatrix();
    T.translation() = p;
    return T;
  };
  if (t >= t1) {
    const Sample& b = samples_.back();
    if (t == t1 || samples_.size() == 1) return make(b.position, b.orientation);
    // Extrapolate with the motion of the last interval.
    const Sample& a = samples_[samples_.size() - 2];
    const double beta = (t - t1).seconds() / (t1 - a.stamp).seconds();
    Eigen::Quaterniond delta = b.orientation * a.orientation.inverse();
    if (delta.w() < 0.0) delta.coeffs() = -delta.coeffs();
    const Eigen::AngleAxisd aa(delta);
    const Eigen::Quaterniond step(Eigen::AngleAxisd(aa.angle() * beta, aa.axis()));
    return make(b.position + (b.position - a.position) * beta, step * b.orientation);
  }
  // First sample with stamp > t; its predecessor has stamp <= t.
  const auto it = std::upper_bound(samples_.begin(), samples_.end(), t,
                                   [](Time x, const Sample& s) { return x < s.stamp; });
  const Sample& b = *it;
  const Sample& a = *(it - 1);
  if (a.stamp == t) return make(a.position, a.orientation);
  const double alpha = (t - a.stamp).seconds() / (b.stamp - a.stamp).seconds();
  return make(a.position + (b.position - a.position) * alpha,
              a.orientation.slerp(alpha, b.orientation));
}

}  // namespace sage::mapping
