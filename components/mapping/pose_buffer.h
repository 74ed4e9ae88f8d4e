// A short history of stamped vehicle poses (T_world_body from odometry) for looking up the
// pose at a sensor stamp.
//
//   Result<PoseBuffer> buf = PoseBuffer::create({});
//   buf->add(odom.stamp, odom.T_world_body);            // strictly increasing stamps
//   PoseLookupError why;
//   Result<Eigen::Isometry3d> T = buf->lookup(image.stamp, &why);
//   if (!T.ok() && why == PoseLookupError::kTooNew) retry_later();
//
// Samples are kept for max_age_s behind the newest one (and at most max_samples).
// lookup(t):
//   - t equal to a sample's stamp returns that sample exactly;
//   - t between two samples interpolates: position linearly, orientation by slerp;
//   - t after the newest sample by at most max_extrapolation_s extrapolates with the
//     velocity and rotation rate of the last two samples (holds the pose if only one);
//   - errors, with distinct kinds: no samples (kEmpty), t before the oldest sample
//     (kTooOld: the pose is gone for good), t after newest + max_extrapolation_s (kTooNew:
//     retry when newer odometry has arrived).
// add() rejects, leaving the buffer unchanged: non-finite values, a quaternion whose norm
// is off 1 by more than 1e-3 (smaller deviations are normalised), and a stamp not after
// the newest sample's.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <string_view>

#include <Eigen/Geometry>

#include "components/common/config_fwd.h"
#include "components/common/geometry.h"
#include "components/common/result.h"
#include "components/common/time.h"

namespace sage::mapping {

struct PoseBufferConfig {
  double max_age_s = 2.0;            // samples older than newest - this are dropped
  double max_extrapolation_s = 0.0;  // lookups up to this past the newest sample succeed
  int max_samples = 10000;           // hard cap (a 5 kHz source over 2 s)
};

void declare_config(PoseBufferConfig& c, common::ConfigDeclarer& d);

enum class PoseLookupError : uint8_t { kNone = 0, kEmpty, kTooOld, kTooNew };

std::string_view to_string(PoseLookupError e);

class PoseBuffer {
 public:
  static common::Result<PoseBuffer> create(const PoseBufferConfig& config);

  // Appends a sample; see the header comment for what is rejected.
  common::Status add(common::Time stamp, const common::Pose& T_world_body);

  // T_world_body at `t`. On error, *why (if given) is the error kind; kNone on success.
  common::Result<Eigen::Isometry3d> lookup(common::Time t, PoseLookupError* why = nullptr) const;

  bool empty() const { return samples_.empty(); }
  size_t size() const { return samples_.size(); }
  // Asserts !empty().
  common::Time oldest() const { return samples_.front().stamp; }
  common::Time newest() const { return samples_.back().stamp; }
  void clear() { samples_.clear(); }
  const PoseBufferConfig& config() const { return config_; }

 private:
  struct Sample {
    common::Time stamp;
    Eigen::Vector3d position;
    Eigen::Quaterniond orientation;  // unit
  };
  explicit PoseBuffer(const PoseBufferConfig& config) : config_(config) {}

  PoseBufferConfig config_;
  std::deque<Sample> samples_;
};

}  // namespace sage::mapping
