// Synthetic box scenes for the renderer's tests and benchmarks (not a scene library: the real
// houses come from sim/scene).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "sim/render/triangle_scene.h"

namespace sage::sim::render {

struct BoxHouseOptions {
  int rooms_x = 4;           // rooms along world x
  int rooms_y = 3;           // rooms along world y
  double room_size_m = 4.0;  // square rooms
  double wall_height_m = 2.7;
  double wall_thickness_m = 0.1;
  double door_width_m = 0.9;  // one door in the middle of every interior wall segment
  double door_height_m = 2.1;
  int objects_per_room = 10;  // random boxes, kept >= 0.9 m away from room centres
  int num_categories = 20;    // object categories 1..num_categories
  uint64_t seed = 1;
};

struct BoxHouse {
  TriangleScene scene;
  // Camera-height path through the room centres (snake order) and the door centres.
  std::vector<Eigen::Vector3d> waypoints;
};

// Grid of rooms: floor and ceiling slabs, walls with door gaps and lintels (all structure,
// instance 0), objects with instance ids 1..N.
BoxHouse make_box_house(const BoxHouseOptions& options);

// n body poses along the house waypoints (constant speed), yaw following the path with a
// +-60 deg sweep, height 1.2 m.
std::vector<Eigen::Isometry3d> house_trajectory(const BoxHouse& house, int n);

// A closed 12 x 12 x 4 m room (structure) with `num_boxes` random oriented boxes inside
// (instance = 1 + box index, category = 1 + index % 7).
TriangleScene make_random_box_scene(uint64_t seed, int num_boxes);

// Random body poses inside the random box scene's room (any yaw, pitch / roll up to 0.4 rad).
std::vector<Eigen::Isometry3d> random_poses(uint64_t seed, int n);

}  // namespace sage::sim::render
