// Compound furniture templates: an object's solid geometry as a few boxes inside its
// bounding box, so that occlusion and free space are realistic (a table is a top and four
// legs, not a solid block).
//
// Template frame = the bounding box frame: x across the front (width), y front-to-back
// (front is +y, the back at -y: a chair's backrest, a bed's headboard, a shelf's back are
// at -y), z up. Parts are non-overlapping and lie inside the bounding box.
#pragma once

#include <string_view>
#include <vector>

#include "sim/scene/scene.h"

namespace sage::sim {

enum class FurnitureTemplate {
  kSolid,     // one box
  kTable,     // top + 4 legs
  kDesk,      // top + drawer pedestal + 2 legs
  kChair,     // seat + backrest + 4 legs
  kArmChair,  // base + backrest + 2 arms
  kSofa,      // same layout as kArmChair, lower arms
  kBed,       // mattress/frame + headboard
  kShelf,     // 2 sides + boards (open back)
  kBookcase,  // 2 sides + back panel + boards
  kToilet,    // bowl + tank
  kPlant,     // pot + foliage
  kLamp,      // base + pole + shade
  kTv,        // screen + foot
  kSink,      // vanity cabinet + basin rim
};

// Template used for a canonical category (kSolid for unknown ones).
FurnitureTemplate template_for_category(std::string_view category);
// True if the template is symmetric under a 180 deg turn about z (safe to use when the
// asset's front direction is unknown, e.g. for ProcTHOR assets).
bool is_front_symmetric(FurnitureTemplate t);
// Parts of an object with bounding box `bounds` (parts expressed in world coordinates).
std::vector<OrientedBox> make_parts(FurnitureTemplate t, const OrientedBox& bounds);

}  // namespace sage::sim
