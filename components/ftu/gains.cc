#include "components/ftu/gains.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "components/common/config.h"

namespace sage::ftu {

void declare_config(GainConfig& c, common::ConfigDeclarer& d) {
  d.name("FtuGainConfig");
  d.field("azimuth_rays", c.azimuth_rays).in_range(4, 720);
  d.field("elevation_rays", c.elevation_rays).in_range(1, 360);
  d.field("vertical_fov_margin_deg", c.vertical_fov_margin_deg, "deg").in_range(0.0, 45.0);
  d.field("near_m", c.near_m, "m").in_range(0.0, 10.0);
  d.field("far_m", c.far_m, "m").in_range(0.1, 100.0);
  d.field("object_distance_m", c.object_distance_m, "m").in_range(0.0, 100.0);
  d.field("background_distance_m", c.background_distance_m, "m").in_range(0.0, 100.0);
  d.field("entropy_weight", c.entropy_weight).in_range(0.0, 1.0);
  d.field("object_weight", c.object_weight).in_range(0.0, 1.0);
  d.field("background_weight", c.background_weight).in_range(0.0, 1.0);
  d.field("linear_speed_mps", c.linear_speed_mps, "m/s").in_range(0.01, 20.0);
  d.field("yaw_rate_radps", c.yaw_rate_radps, "rad/s").in_range(0.01, 20.0);
  d.check(c.near_m < c.far_m, "near_m must be < far_m");
  d.check(c.entropy_weight + c.object_weight + c.background_weight > 0.0,
          "the gain weights must not all be 0");
}

double binary_entropy(double p) {
  if (!(p > 0.0 && p < 1.0)) return 0.0;
  return -(p * std::log2(p) + (1.0 - p) * std::log2(1.0 - p));
}

RayImage cast_ray_image(const mapping::VoxelMap& map, const ObservationDistances& distances,
                        const Eigen::Vector3d& position_m, double vertical_fov_rad,
                        const RayMask& mask, const GainConfig& c) {
  RayImage img;
  img.rows = c.elevation_rays;
  img.cols = c.azimuth_rays;
  const size_t n = static_cast<size_t>(img.rows) * img.cols;
  img.entropy.assign(n, 0.0);
  img.object.assign(n, 0.0);
  img.background.assign(n, 0.0);
  img.gain.assign(n, 0.0);
  img.azimuth_step_rad = 2.0 * std::numbers::pi / img.cols;
  const double vfov =
      std::max(0.0, vertical_fov_rad - 2.0 * c.vertical_fov_margin_deg * std::numbers::pi / 180.0);
  for (int r = 0; r < img.rows; ++r) {
    // Row centres from the top of the usable field of view down.
    img.elevations_rad.push_back(vfov / 2.0 - (r + 0.5) * vfov / img.rows);
  }
  const double step = map.resolution_m();
  const int steps = std::max(1, static_cast<int>(std::lround((c.far_m - c.near_m) / step)));
  const double wsum = c.entropy_weight + c.object_weight + c.background_weight;
  for (int r = 0; r < img.rows; ++r) {
    const double el = img.elevations_rad[r];
    for (int col = 0; col < img.cols; ++col) {
      const size_t i = static_cast<size_t>(r) * img.cols + col;
      if (!mask.empty() && mask[i]) continue;
      const double az = col * img.azimuth_step_rad;
      const Eigen::Vector3d dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                                std::sin(el));
      double entropy = 0.0;
      for (int s = 0; s < steps; ++s) {  // `steps` samples from near_m, one voxel apart
        const double d = c.near_m + s * step;
        const Eigen::Vector3i v = map.voxel_of(position_m + d * dir);
        if (!map.is_in_box(v)) break;
        const auto state = map.state(v);
        if (state == mapping::VoxelState::kOccupied) {
          if (auto dmin = distances.object_min_distance(v)) {
            if (*dmin > c.object_distance_m && d < *dmin) {
              img.object[i] = (*dmin - std::max(d, c.object_distance_m)) / c.far_m;
            }
          } else if (auto bmin = distances.background_min_distance(v)) {
            if (*bmin > c.background_distance_m && d < *bmin) {
              img.background[i] = (*bmin - std::max(d, c.background_distance_m)) / c.far_m;
            }
          }
          break;
        }
        if (state == mapping::VoxelState::kUnknown) entropy += 1.0;  // H(0.5) = 1 bit
      }
      img.entropy[i] = entropy / steps;
      img.gain[i] = (c.entropy_weight * img.entropy[i] + c.object_weight * img.object[i] +
                     c.background_weight * img.background[i]) /
                    wsum;
    }
  }
  return img;
}

YawChoice best_yaw(const RayImage& img, double horizontal_fov_rad) {
  YawChoice best;
  if (img.cols == 0 || img.rows == 0) return best;
  const int w = std::clamp(
      static_cast<int>(std::lround(horizontal_fov_rad / (2.0 * std::numbers::pi) * img.cols)), 1,
      img.cols);
  std::vector<double> column(img.cols, 0.0);
  for (int col = 0; col < img.cols; ++col)
    for (int r = 0; r < img.rows; ++r) column[col] += img.at(img.gain, r, col);
  bool first = true;
  for (int s = 0; s < img.cols; ++s) {
    double sum = 0.0;
    for (int k = 0; k < w; ++k) sum += column[(s + k) % img.cols];
    const double mean = sum / (static_cast<double>(w) * img.rows);
    if (first || mean > best.gain) {
      best.gain = mean;
      best.first_column = s;
      first = false;
    }
  }
  double yaw = (best.first_column + (w - 1) / 2.0) * img.azimuth_step_rad;
  yaw = std::fmod(yaw, 2.0 * std::numbers::pi);
  best.yaw_rad = yaw < 0 ? yaw + 2.0 * std::numbers::pi : yaw;
  return best;
}

double travel_time_s(double path_length_m, double yaw_change_rad, const GainConfig& c) {
  const double dyaw = std::abs(std::remainder(yaw_change_rad, 2.0 * std::numbers::pi));
  return std::max(path_length_m / c.linear_speed_mps, dyaw / c.yaw_rate_radps);
}

double utility(double gain, double path_length_m, double yaw_change_rad, const GainConfig& c) {
  return gain / std::max(1e-3, travel_time_s(path_length_m, yaw_change_rad, c));
}

}  // namespace sage::ftu
