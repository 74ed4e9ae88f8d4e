// FTU's information gains (docs/ftu.md; ftu-reference.md "One planning iteration", steps
// 5-9), core, no DDS. At a candidate position a 36 x 10 ray image is cast over 360 degrees
// of azimuth and the camera's vertical field of view minus 2 x 10 degrees. Per ray, stepping
// one voxel at a time from near_m to far_m and stopping at the first OCCUPIED voxel:
//   E(r) = sum of the binary entropies H of the voxels passed / number of steps
//          ((far - near) / voxel); our map is tri-state: UNKNOWN = 1 bit, known = 0
//   O(r) = (d_min - max(d_exp, d*)) / far  if the ray hits an object voxel whose closest
//          observation distance so far d_min > d* and the hit distance d_exp < d_min,
//          else 0; d* = object_distance_m (1 m)
//   B(r) = the same on occupied background voxels, d* = background_distance_m (3 m)
//   G(r) = w_E E + w_O O + w_B B (weights normalised to sum 1)
// all zeroed where the pose-history mask is set. The yaw: a window of
// round(hfov / 2 pi * 36) columns slides around the image; window gain = mean of G over
// its rays; yaw = the window's centre azimuth at the maximum. Utility = gain / T,
// T = max(path length / v, |yaw change| / omega).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "components/common/config_fwd.h"
#include "components/mapping/voxel_map.h"

namespace sage::ftu {

struct GainConfig {
  int azimuth_rays = 36;                  // columns over 360 deg
  int elevation_rays = 10;                // rows over the vertical field of view used
  double vertical_fov_margin_deg = 10.0;  // deg taken off the camera's vfov at each edge
  double near_m = 0.1;
  double far_m = 10.0;
  double object_distance_m = 1.0;      // d* of object voxels
  double background_distance_m = 3.0;  // d* of background voxels
  double entropy_weight = 0.34;
  double object_weight = 0.33;
  double background_weight = 0.33;
  double linear_speed_mps = 1.5;  // v of the time model (FTU's simulation limits)
  double yaw_rate_radps = 0.75;   // omega
};
void declare_config(GainConfig& c, common::ConfigDeclarer& d);

// What the rays need beyond the occupancy map: which occupied voxels belong to an object of
// the class of interest and how close each voxel has been observed.
class ObservationDistances {
 public:
  virtual ~ObservationDistances() = default;
  // d_min of an object voxel (the closest distance it was observed from), nullopt when the
  // voxel is not part of an object of the class of interest.
  virtual std::optional<double> object_min_distance(const Eigen::Vector3i& voxel) const = 0;
  // d_min of a background (non-object) voxel, nullopt when never observed.
  virtual std::optional<double> background_min_distance(const Eigen::Vector3i& voxel) const = 0;
};

// Rays whose earlier depth was invalid from the same pose-history cell (FTU step 3 / 5):
// row-major elevation x azimuth, true = masked. Empty = nothing masked.
using RayMask = std::vector<bool>;

struct RayImage {
  int rows = 0, cols = 0;                                 // elevation x azimuth
  std::vector<double> entropy, object, background, gain;  // row-major, rows * cols
  double azimuth_step_rad = 0.0;       // column c looks at azimuth c * step (world yaw)
  std::vector<double> elevations_rad;  // per row, top (positive) to bottom
  double at(const std::vector<double>& v, int row, int col) const { return v[row * cols + col]; }
};

// The ray image at `position_m` (world ENU) for a camera of vertical field of view
// `vertical_fov_rad`.
RayImage cast_ray_image(const mapping::VoxelMap& map, const ObservationDistances& distances,
                        const Eigen::Vector3d& position_m, double vertical_fov_rad,
                        const RayMask& mask, const GainConfig& config);

struct YawChoice {
  double yaw_rad = 0.0;  // world yaw of the window's centre, in [0, 2 pi)
  double gain = 0.0;     // mean G over the window
  int first_column = 0;
};
// The sliding window of round(hfov / 2 pi * cols) columns (at least 1) with the largest mean
// gain; the first such window on ties.
YawChoice best_yaw(const RayImage& image, double horizontal_fov_rad);

// FTU's time model T = max(path / v, |dyaw| / omega) (dyaw wrapped to [-pi, pi]) and utility
// gain / T (T floored at 1e-3 s: the current pose as a candidate).
double travel_time_s(double path_length_m, double yaw_change_rad, const GainConfig& config);
double utility(double gain, double path_length_m, double yaw_change_rad, const GainConfig& config);

// Binary entropy in bits.
double binary_entropy(double p);

}  // namespace sage::ftu
