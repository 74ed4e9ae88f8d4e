#include "components/mapping/depth_integrator.h"

#include "components/common/config.h"

#include <cmath>
#include <string>

namespace sage::mapping {

using common::Error;
using common::Result;
using common::Status;

void declare_config(DepthIntegratorConfig& c, common::ConfigDeclarer& d) {
  d.name("DepthIntegratorConfig");
  d.field("stamp_tolerance_s", c.stamp_tolerance_s, "s").in_range(0.0, 1.0);
  d.field("camera_position_body_m", c.camera_position_body_m, "m").in_range(-10.0, 10.0);
  d.field("camera_pitch_down_deg", c.camera_pitch_down_deg, "deg").in_range(-90.0, 90.0);
}

std::string_view to_string(FrameRejection r) {
  switch (r) {
    case FrameRejection::kNone:
      return "none";
    case FrameRejection::kStampMismatch:
      return "stamp mismatch";
    case FrameRejection::kNoPose:
      return "no pose";
    case FrameRejection::kPoseTooOld:
      return "pose too old";
    case FrameRejection::kPoseTooNew:
      return "pose too new";
    case FrameRejection::kInvalidFrame:
      return "invalid frame";
  }
  return "?";
}

Result<DepthIntegrator> DepthIntegrator::create(const DepthIntegratorConfig& config) {
  if (Status s = common::validate(config); !s.ok()) {
    return Error{"DepthIntegratorConfig: " + s.error().message};
  }
  return DepthIntegrator(
      config, common::T_body_optical(config.camera_position_body_m,
                                     config.camera_pitch_down_deg * common::kPi / 180.0));
}

Result<DepthIntegrator> DepthIntegrator::create(const DepthIntegratorConfig& config,
                                                const Eigen::Isometry3d& T_body_camera) {
  if (Status s = common::validate(config); !s.ok()) {
    return Error{"DepthIntegratorConfig: " + s.error().message};
  }
  if (!T_body_camera.matrix().allFinite()) {
    return Error{"DepthIntegrator: T_body_camera is not finite"};
  }
  const Eigen::Matrix3d R = T_body_camera.linear();
  const double ortho = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (ortho > 1e-6 || R.determinant() < 0.0) {
    return Error{"DepthIntegrator: T_body_camera rotation is not a proper rotation"};
  }
  return DepthIntegrator(config, T_body_camera);
}

Result<Eigen::Isometry3d> DepthIntegrator::camera_pose(const PoseBuffer& poses, common::Time t,
                                                       PoseLookupError* why) const {
  Result<Eigen::Isometry3d> T_world_body = poses.lookup(t, why);
  if (!T_world_body.ok()) return T_world_body.error();
  return Eigen::Isometry3d(T_world_body.value() * T_body_camera_);
}

Result<VoxelBox> DepthIntegrator::integrate(VoxelMap& map, const common::Image& depth,
                                            common::Time depth_stamp,
                                            const common::PinholeIntrinsics& K,
                                            common::Time K_stamp, const PoseBuffer& poses,
                                            FrameRejection* why) const {
  auto fail = [&](FrameRejection kind, std::string message) -> Result<VoxelBox> {
    if (why) *why = kind;
    return Error{"depth frame t=" + common::to_string(depth_stamp) + " rejected (" +
                 std::string(to_string(kind)) + "): " + message};
  };
  if (why) *why = FrameRejection::kNone;
  const double dt = std::abs((depth_stamp - K_stamp).seconds());
  if (!(dt <= config_.stamp_tolerance_s)) {
    return fail(FrameRejection::kStampMismatch,
                "camera info stamp t=" + common::to_string(K_stamp) + " differs by " +
                    std::to_string(dt) + " s > stamp_tolerance_s " +
                    std::to_string(config_.stamp_tolerance_s) + " s");
  }
  PoseLookupError lookup_error = PoseLookupError::kNone;
  Result<Eigen::Isometry3d> T = camera_pose(poses, depth_stamp, &lookup_error);
  if (!T.ok()) {
    FrameRejection kind = FrameRejection::kNoPose;
    if (lookup_error == PoseLookupError::kTooOld) kind = FrameRejection::kPoseTooOld;
    if (lookup_error == PoseLookupError::kTooNew) kind = FrameRejection::kPoseTooNew;
    return fail(kind, T.error().message);
  }
  Result<VoxelBox> box = map.integrate_depth(depth, K, T.value());
  if (!box.ok()) return fail(FrameRejection::kInvalidFrame, box.error().message);
  return box;
}

}  // namespace sage::mapping
