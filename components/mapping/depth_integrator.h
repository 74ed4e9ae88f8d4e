// The checked entrance for depth frames: matches a depth image with its camera intrinsics
// and the vehicle pose at its stamp, then integrates it into a VoxelMap.
//
//   Result<DepthIntegrator> in = DepthIntegrator::create(config);
//   FrameRejection why;
//   Result<VoxelBox> box = in->integrate(map, depth, depth.stamp, K, info.stamp, poses, &why);
//   if (!box.ok()) {
//     if (why == FrameRejection::kPoseTooNew) requeue(depth);   // odometry not there yet
//     else rejects.reject(to_string(why), box.error().message);
//   }
//
// Rejections, checked in this order, leave the map unchanged:
//   kStampMismatch  |depth stamp - camera-info stamp| > stamp_tolerance_s
//   kNoPose         the pose buffer is empty
//   kPoseTooOld     the depth stamp is older than the pose buffer
//   kPoseTooNew     the depth stamp is newer than the pose buffer allows (retry later)
//   kInvalidFrame   VoxelMap::integrate_depth rejected the image / intrinsics / pose
// T_world_camera = T_world_body(depth stamp) * T_body_camera (camera = depth optical frame).
#pragma once

#include <cstdint>
#include <string_view>

#include <Eigen/Geometry>

#include "components/common/config_fwd.h"
#include "components/common/frames.h"
#include "components/common/image.h"
#include "components/common/result.h"
#include "components/common/time.h"
#include "components/mapping/pose_buffer.h"
#include "components/mapping/voxel_map.h"

namespace sage::mapping {

struct DepthIntegratorConfig {
  double stamp_tolerance_s = 0.001;  // max |depth stamp - camera-info stamp|
  // Depth optical frame in the body frame (FLU): a forward-looking camera at this position,
  // pitched down by camera_pitch_down_deg (see common::T_body_optical). EPEE: all zero.
  Eigen::Vector3d camera_position_body_m = Eigen::Vector3d::Zero();
  double camera_pitch_down_deg = 0.0;
};

void declare_config(DepthIntegratorConfig& c, common::ConfigDeclarer& d);

enum class FrameRejection : uint8_t {
  kNone = 0,
  kStampMismatch,
  kNoPose,
  kPoseTooOld,
  kPoseTooNew,
  kInvalidFrame,
};

// Stable short names for reject counters: "stamp mismatch", "pose too old", ...
std::string_view to_string(FrameRejection r);

class DepthIntegrator {
 public:
  static common::Result<DepthIntegrator> create(const DepthIntegratorConfig& config);
  // With explicit extrinsics instead of the forward-looking mount of the config (must be
  // finite and rigid).
  static common::Result<DepthIntegrator> create(const DepthIntegratorConfig& config,
                                                const Eigen::Isometry3d& T_body_camera);

  // See the header comment. `why` (optional) is set to the rejection kind, kNone on success.
  common::Result<VoxelBox> integrate(VoxelMap& map, const common::Image& depth,
                                     common::Time depth_stamp, const common::PinholeIntrinsics& K,
                                     common::Time K_stamp, const PoseBuffer& poses,
                                     FrameRejection* why = nullptr) const;

  // T_world_camera at `t` (the pose the frame would be integrated with).
  common::Result<Eigen::Isometry3d> camera_pose(const PoseBuffer& poses, common::Time t,
                                                PoseLookupError* why = nullptr) const;

  const Eigen::Isometry3d& T_body_camera() const { return T_body_camera_; }
  const DepthIntegratorConfig& config() const { return config_; }

 private:
  DepthIntegrator(const DepthIntegratorConfig& config, const Eigen::Isometry3d& T_body_camera)
      : config_(config), T_body_camera_(T_body_camera) {}

  DepthIntegratorConfig config_;
  Eigen::Isometry3d T_body_camera_;
};

}  // namespace sage::mapping
