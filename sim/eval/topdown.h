// Top-down picture of one mission, as in the paper's Figure "trajectory comparison"
// (fig:traj_compare_map1_chair): walls dark, other objects light grey, relevant objects
// highlighted with their proximity rings (points at each threshold's xy distance from the
// object's footprint), the trajectory coloured by time (viridis, start = dark purple,
// end = yellow), a start marker, one first-reach marker per threshold, and a time legend bar
// (viridis ramp, mission start at the left) below the map.
//
// Layers, bottom to top: background (white; task box very light grey), floor-plan
// structure (kWall, kDoor and kWindow boxes projected to xy; kDoorFrame headers, floors and
// ceilings are not drawn, so doorways show as gaps), object parts, relevant object footprints,
// rings (largest threshold first), trajectory, start marker, first-reach markers, and the
// outlines of the object instances the explorer found (SAGE's semantic memory) with
// normalised similarity >= found_min_normalized, as in the paper's Figure "qual".
// Footprint of a box = convex hull of its 8 corners projected to xy. North (+y) is up.
#pragma once

#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "components/common/config_fwd.h"
#include "components/common/result.h"
#include "sim/eval/found.h"
#include "sim/eval/metrics.h"
#include "sim/eval/raster.h"
#include "sim/scene/scene.h"

namespace sage::sim::eval {

struct TopDownConfig {
  double meters_per_pixel = 0.025;
  int max_side_px = 4096;  // the scale is coarsened to keep both sides within this
  double margin_m = 0.5;   // around the task box and the trajectory
  double trajectory_width_m = 0.06;
  double ring_width_m = 0.03;
  std::vector<double> ring_thresholds_m = {1.0, 1.5};
  int legend_height_px = 16;  // 0 = no legend bar
  double found_min_normalized = 0.5;  // found instances drawn from this normalised similarity
  double found_width_m = 0.05;        // outline width of a found instance's box
};
void declare_config(TopDownConfig& c, common::ConfigDeclarer& d);

// World xy -> pixel mapping of a picture (pixel coordinates, x right, y down).
struct TopDownView {
  Eigen::Vector2d min_m = Eigen::Vector2d::Zero();  // world xy of the picture's lower left
  double meters_per_pixel = 0.025;
  int map_width_px = 0, map_height_px = 0;  // the map area (the legend is below it)
  Eigen::Vector2d to_px(const Eigen::Vector2d& p_world) const;
};

struct TopDownPicture {
  RgbImage image;
  TopDownView view;
};

// Palette (exposed for tests and legends).
namespace topdown_colors {
inline constexpr Rgb kBackground{255, 255, 255};
inline constexpr Rgb kTaskBox{246, 246, 246};
inline constexpr Rgb kWall{45, 45, 45};
inline constexpr Rgb kWindow{120, 165, 210};
inline constexpr Rgb kDoor{140, 100, 60};
inline constexpr Rgb kObject{205, 205, 205};
inline constexpr Rgb kRelevant{230, 60, 40};
inline constexpr Rgb kStartOuter{0, 0, 0};
inline constexpr Rgb kStartInner{0, 200, 80};
inline constexpr Rgb kFound{30, 90, 230};  // outline of a found instance's box
// Rings and first-reach markers, by threshold index (cycled).
inline constexpr Rgb kRing[3] = {{230, 60, 40}, {245, 150, 60}, {200, 120, 200}};
}  // namespace topdown_colors

// `reach` (optional, e.g. MissionMetrics::thresholds) supplies the first-reach markers;
// `found` (optional) the explorer's instances. Errors: invalid config.
common::Result<TopDownPicture> render_top_down(const Scene& scene,
                                               std::span<const TargetObject> targets,
                                               std::span<const TrajectorySample> trajectory,
                                               std::span<const ThresholdMetrics> reach,
                                               const TopDownConfig& config = {},
                                               std::span<const FoundObject> found = {});

// render_top_down + write_png.
common::Status write_top_down_png(const std::string& path, const Scene& scene,
                                  std::span<const TargetObject> targets,
                                  std::span<const TrajectorySample> trajectory,
                                  std::span<const ThresholdMetrics> reach,
                                  const TopDownConfig& config = {},
                                  std::span<const FoundObject> found = {});

}  // namespace sage::sim::eval
