// ProcTHOR house loader (AI2-THOR house schema 1.0.0).
//
// Conventions: ProcTHOR is Unity (y up, left-handed, metres; an object's `position` is its
// bounding-box centre; `rotation` is a Unity euler angle in degrees). World is ENU:
//   x_enu = x_thor, y_enu = z_thor, z_enu = y_thor       (a reflection; fixes handedness)
// so a Unity yaw of +a (about y) is an ENU yaw of -a (about z). See geometry.h.
//
// Walls: ProcTHOR gives each side of a wall as a zero-thickness quad ("wall|<room>|..." and
// "wall|exterior|..."); coincident sides are merged into one box of `wall_thickness`
// centred on the line (ProcTHOR places furniture ~5 mm from the line, hence a thin default).
// Door/window `holePolygon` is in wall0-local coordinates: x along wall0 from its first
// polygon point, y up. Doors to the outside are closed with a kDoor leaf (option).
#pragma once

#include <map>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "sim/scene/categories.h"
#include "sim/scene/scene.h"

namespace sage::sim {

class AssetDatabase {
 public:
  struct Asset {
    std::string object_type;                              // e.g. "Chair"
    Eigen::Vector3d size_thor = Eigen::Vector3d::Zero();  // boundingBox x, y, z (Unity, m)
  };
  static Result<AssetDatabase> load(const std::string& path);
  static Result<AssetDatabase> parse(std::string_view json_text, const std::string& origin);
  const Asset* find(std::string_view asset_id) const;
  size_t size() const { return assets_.size(); }

 private:
  std::map<std::string, Asset, std::less<>> assets_;
};

struct ProcthorOptions {
  double wall_thickness = 0.01;               // m, total, centred on the wall line
  double slab_thickness = 0.1;                // m, floor and ceiling boxes
  bool close_exterior_doors = true;           // fill doors to the outside with a kDoor leaf
  bool compound_parts = true;                 // tables/shelves/plants/lamps as compound parts
  double default_ceiling = 2.7;               // m, if no wall gives a height
  const CategoryTable* categories = nullptr;  // nullptr = CategoryTable::default_table()
  FinalizeOptions finalize;
};

// `origin` names the source in error messages (file name). `db` may be null: object sizes
// then come from the category size table. Does not set Scene::name.
Result<Scene> load_procthor_json(std::string_view json_text, const std::string& origin,
                                 const AssetDatabase* db, const ProcthorOptions& options = {});
Result<Scene> load_procthor_file(const std::string& house_path, const std::string& assets_path,
                                 const ProcthorOptions& options = {});

}  // namespace sage::sim
