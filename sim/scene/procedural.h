// Procedural houses (deterministic for a seed) and the named built-in scenes.
//
// Floor plan: a rectangle split recursively (slicing floor plan) into rectangular rooms of
// at least min_room_side; room types by size and style; doors (>= door_width wide, 2.1 m
// high) on a random spanning tree of the room adjacency graph (shared wall long enough for
// a door) plus a few extra loops, so every room is reachable; windows in exterior walls.
// Furniture is placed by rejection sampling with per-room rules (chairs around tables,
// beds/shelves/sofas against walls, pictures/mirrors on walls, plants and lamps in
// corners), never overlapping walls, other objects, or the keep-out zone in front of
// doors. Every object is compound (furniture.h).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "sim/scene/scene.h"

namespace sage::sim {

struct GenParams {
  std::string style = "house";     // "house" | "apartment" | "office"
  double width = 0.0;              // m, house extent along x (0 = from the seed)
  double depth = 0.0;              // m, along y (0 = from the seed)
  double ceiling = 0.0;            // m, 2.5-3.0 (0 = from the seed)
  int32_t rooms = 0;               // number of rooms (0 = from the seed)
  double wall_thickness = 0.1;     // m, centred on the room boundaries
  double door_width = 1.0;         // m, clear opening (>= 0.9)
  double door_height = 2.1;        // m
  double min_room_side = 2.6;      // m
  double furniture_density = 1.0;  // scales the number of optional items
  FinalizeOptions finalize;
};

// Deterministic: the same (seed, params) gives an identical Scene on every run/platform
// (std::mt19937_64 and integer-derived uniform draws; no std::*_distribution).
Result<Scene> generate_house(uint64_t seed, const GenParams& params = {});

// Names accepted by `builtin:<name>`.
std::vector<std::string> builtin_scene_names();
Result<Scene> builtin_scene(std::string_view name);

}  // namespace sage::sim
