// Pinhole camera models and rigs of the simulator.
//
// Conventions
//   - Camera optical frame: x right, y down, z forward. Body frame: FLU (x forward, y left,
//     z up). World: ENU, z up. T_body_camera maps camera-frame points into the body frame.
//   - Pixel (u, v) is the pixel whose CENTRE sits at image coordinates (u, v) (OpenCV / ROS
//     CameraInfo convention): the ray through pixel (u, v) has camera-frame direction
//     ((u - cx) / fx, (v - cy) / fy, 1). The presets put the principal point at the image
//     centre, cx = (width - 1) / 2, cy = (height - 1) / 2, so the field of view is
//     symmetric: hfov = 2 atan(width / (2 fx)).
//   - min_range_m / max_range_m bound the DEPTH (optical-frame z), not the ray length.
//     Surfaces outside [min_range_m, max_range_m] give no return (a real sensor does not see
//     through a too-close surface either: the ray stops there and reports nothing).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace sage::sim::render {

struct PinholeCamera {
  int width = 0;             // px
  int height = 0;            // px
  double fx = 0;             // px
  double fy = 0;             // px
  double cx = 0;             // px
  double cy = 0;             // px
  double min_range_m = 0.1;  // depth (z) below this: no return
  double max_range_m = 5.0;  // depth (z) above this: no return (<= 65.535 m for 16UC1 mm)
  Eigen::Isometry3d T_body_camera = Eigen::Isometry3d::Identity();

  // Empty when valid, otherwise one message per problem.
  std::vector<std::string> validate() const;

  Eigen::Matrix3d K() const;          // intrinsic matrix
  double horizontal_fov_rad() const;  // from the image edges (pixel borders)
  double vertical_fov_rad() const;
  // Camera-frame direction of the ray through pixel (u, v), with z = 1.
  Eigen::Vector3d ray_direction(double u, double v) const;
};

// A depth camera and a colour camera on one body. The instance-id image is rendered with
// the colour camera (pixel-aligned with the RGB image).
struct CameraRig {
  PinholeCamera depth;
  PinholeCamera color;
  std::vector<std::string> validate() const;
};

// Rotation from the camera optical frame to body FLU for a camera looking along body +x:
// optical z -> body x, optical x -> body -y, optical y -> body -z.
Eigen::Matrix3d R_body_optical_forward();

// EPEE's camera (FALCON §10): 640x480, fx = fy = 320 (90 x 73.7 deg), cx = 319.5,
// cy = 239.5, depth 0.1-5 m, at the body origin looking along body +x.
PinholeCamera epee_camera();
// EPEE as a rig: depth and colour are the same camera; the colour copy is given a longer
// max range (30 m) so that RGB / instance images are not cut at the depth sensor's 5 m.
CameraRig epee_rig();

// A Starling-2-like rig (simulation values chosen to resemble the ModalAI Starling 2; they
// are not calibration data):
//   depth: ToF, 240x180, fx = fy = 110 (95 x 79 deg), range 0.1-6 m, at body (0.10, 0, 0)
//   color: hi-res RGB, 1024x768, fx = fy = 620 (79 x 63 deg), range 0.1-30 m,
//          at body (0.10, -0.03, 0.01), i.e. 3 cm to the right of and 1 cm above the ToF.
CameraRig starling2_rig();

}  // namespace sage::sim::render
