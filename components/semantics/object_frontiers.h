// Object frontiers for SOP (paper §3.4): viewpoints facing query-like object instances of the
// semantic memory, added to the local path as extra viewpoints (planning::ExtraViewpoint, tag =
// instance id).
//
//   Result<ObjectFrontiers> of = ObjectFrontiers::create(config);
//   std::vector<planning::ExtraViewpoint> vps =
//       of->viewpoints(memory, map, decomposition, context.coverage_path, context.robot_m);
//
// Zones. The current zone is the FREE zone containing the robot (SpaceDecomposition::zone_of),
// else the first FREE zone of the coverage path. The next zone is the first FREE zone of the
// coverage path after the current one (after its position in the path; when the current zone
// is not on the path, the first FREE zone of the path other than it). Unknown zones and ids the
// decomposition no longer has are skipped.
// Selection per zone. Centre = the zone's active centre when use_active_centre and the zone is
// active, else its centre. Qualifying instances: centroid within r_obj_m of the centre and, for
// at least one query q, similarity (raw cosine to q, ObjectInstance::similarities) >=
// similarity_fraction x running max of q (no query whose running max is <= 0 qualifies
// anything). Greedy: by decreasing combined normalised similarity, then decreasing raw
// similarity (ObjectInstance::normalized_similarity, similarity: for one query the order of the
// raw similarity alone; ties: lower id), take an instance if
// its centroid is at least min_separation_m from every instance already taken, until
// max_objects_per_zone are taken (instances too close to a better one are skipped, not taken
// later).
// Rays. rays_per_object heights at the centres of equal slices of the instance's metric box
// height, z_k = zmin + (k + 0.5)(zmax - zmin)/n, clamped into the zone cell's z range (voxel
// centres) and snapped to a voxel layer. Each ray starts at the voxel of the zone centre's
// column in that layer and walks the voxels its xy segment crosses (2-D grid traversal at voxel
// resolution) toward the instance centroid projected on that layer, over the xy segment that
// stops min_object_distance_m short of it (length len). A voxel is passable iff it is in the box,
// FREE, has ESDF >= min_clearance_m (when > 0) and zone_of(its centre) is the same zone. The walk
// stops at the first voxel that is not passable; the endpoint is the last voxel before it whose
// centre projects onto the ray within len (so it is at least min_object_distance_m short of
// the target along the ray; the start itself when nothing further qualifies; no endpoint when
// the start is not passable). Every voxel the segment crosses up to the endpoint is passable. Of
// the endpoints, the one nearest (3-D) to the centroid wins (ties: lower ray); its voxel centre is
// the viewpoint, yaw facing the centroid (atan2 in xy). An instance without any endpoint yields
// nothing. Output order: current zone, then next zone; within a zone, the selection order. An
// instance selected for both zones yields one viewpoint per zone.
//
// Filters beyond the paper (config): instances below min_instance_voxels /
// min_instance_observations are not selected; a winning endpoint farther than
// max_box_distance_m from the instance's box, or without a line of sight to it
// (require_line_of_sight), yields nothing for that instance.
// Needs an up-to-date decomposition (and ESDF when min_clearance_m > 0) of the same map layout.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "components/common/config_fwd.h"
#include "components/common/result.h"
#include "components/mapping/voxel_map.h"
#include "components/planning/cost_policy.h"
#include "components/planning/space_decomposition.h"
#include "components/semantics/semantic_memory.h"

namespace sage::semantics {

struct ObjectFrontierConfig {
  double r_obj_m = 5.0;  // instances within this of the zone centre
  // The paper: at least half the running max (0.5, paper_faithful()). SAGE: 0.75, a higher
  // gate for object viewpoints than for the memory (docs/sage.md, "Changes").
  double similarity_fraction = 0.75;
  int max_objects_per_zone = 3;        // paper: up to three per subregion
  double min_separation_m = 1.0;       // between the centroids of the instances of one zone
  int rays_per_object = 3;             // paper: three horizontal rays
  double min_object_distance_m = 0.5;  // rays stop this far (xy) from the centroid
  // ESDF a ray voxel needs (0: FREE + zone suffice). Above the trajectory collision check's
  // safety radius (0.3 m): a viewpoint closer to an obstacle has no flyable trajectory.
  double min_clearance_m = 0.35;
  bool use_active_centre = true;  // rays from the zone's active centre when active
  // Beyond the paper (docs/sage.md, "Changes"; paper_faithful() turns them off):
  // A viewpoint is kept only when its endpoint is within this of the instance's box (so that
  // flying to it reaches the object); 0: any endpoint (the paper).
  double max_box_distance_m = 1.0;
  // ... and sees the instance: the segment from the viewpoint to the box point nearest it
  // crosses no OCCUPIED voxel outside the instance's box. false: not checked (the paper).
  bool require_line_of_sight = true;
  // Instances smaller than this or seen in fewer patch components get no viewpoint (tiny or
  // once-seen fragments). 0 / 1: every instance (the paper).
  int min_instance_voxels = 10;
  int min_instance_observations = 0;
  // When the rays' best endpoint is farther than ring_max_distance_m from the instance's box
  // (or there is none), a viewpoint on the ring around the box instead: voxel columns whose
  // centre is ring_min_distance_m .. ring_max_distance_m from the box's footprint, at the box's
  // mid height clamped into [ring_min_height_m, the zone cell's top], FREE with min_clearance_m
  // and in sight of the box; the one nearest the zone centre (ties: lower y, then x). The
  // paper's rays stop at the zone's edge, at the clearance or at the first obstacle, and in
  // the dev-set baseline 62 % of the viewpoints on targets ended more than 1 m from them, so
  // flying there did not reach the object. false: rays only (the paper).
  bool ring_viewpoints = true;
  double ring_min_distance_m = 0.4;
  double ring_max_distance_m = 0.9;
  double ring_min_height_m = 0.6;  // above the map's floor (the flight band starts at 0.5)
};

void declare_config(ObjectFrontierConfig& c, common::ConfigDeclarer& d);
// `c` with every rule beyond the paper off (the paper's gate, rays only, no filters).
ObjectFrontierConfig paper_faithful(ObjectFrontierConfig c);

// Why an instance got no object viewpoint in a cycle (the goal trace reports the strong ones;
// docs/sage.md). The values order how far it got; an instance considered for two zones keeps
// the furthest. kOffered: it got one.
enum class Withheld : uint8_t {
  kOffered = 0,
  kOutOfRange = 1,     // centroid farther than r_obj_m from the current and the next zone
  kBelowGate = 2,      // similarity below similarity_fraction x the running max
  kTooSmall = 3,       // min_instance_voxels / min_instance_observations
  kCrowded = 4,        // within min_separation_m of a better one, or not among the best 3
  kNoViewpoint = 5,    // no ray endpoint (and no ring viewpoint)
  kTooFar = 6,         // the viewpoint is farther than max_box_distance_m from the box
  kNoLineOfSight = 7,  // the viewpoint does not see the box
  kVisited = 8,        // visited or dropped (the pipeline's rule, after compute())
  kDeferred = 9,       // its approach ended in unknown space a few cycles ago (the pipeline)
};
std::string_view to_string(Withheld w);

struct ObjectViewpoint {
  planning::ExtraViewpoint viewpoint;  // tag = instance id
  planning::ZoneId zone = 0;
  uint64_t instance_id = 0;
  int ray = 0;                        // winning ray (0 = lowest)
  double distance_to_object_m = 0.0;  // endpoint to centroid (3-D)
  float similarity = 0.0f;            // instance similarity (raw)
};

// The endpoint of one ray (see the header), nullopt when its start is not passable.
struct RayEnd {
  Eigen::Vector3i voxel = Eigen::Vector3i::Zero();
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // voxel centre
  int steps = 0;  // voxels past the start that qualified as endpoint
};

class ObjectFrontiers {
 public:
  static common::Result<ObjectFrontiers> create(const ObjectFrontierConfig& config);

  // From the memory's instances and running max.
  std::vector<planning::ExtraViewpoint> viewpoints(const SemanticMemory& memory,
                                                   const mapping::VoxelMap& map,
                                                   const planning::SpaceDecomposition& dec,
                                                   std::span<const planning::ZoneId> coverage_path,
                                                   const Eigen::Vector3d& robot_m) const;
  // The same with details, from any instances (sorted or not) and the running max of every
  // query (index = ObjectInstance::similarities index; 0 = none yet). With `withheld`, also why
  // each instance got nothing (one entry per instance, same order).
  std::vector<ObjectViewpoint> compute(std::span<const ObjectInstance> instances,
                                       std::span<const float> running_maxes,
                                       const mapping::VoxelMap& map,
                                       const planning::SpaceDecomposition& dec,
                                       std::span<const planning::ZoneId> coverage_path,
                                       const Eigen::Vector3d& robot_m,
                                       std::vector<Withheld>* withheld = nullptr) const;
  // One query.
  std::vector<ObjectViewpoint> compute(std::span<const ObjectInstance> instances, float running_max,
                                       const mapping::VoxelMap& map,
                                       const planning::SpaceDecomposition& dec,
                                       std::span<const planning::ZoneId> coverage_path,
                                       const Eigen::Vector3d& robot_m,
                                       std::vector<Withheld>* withheld = nullptr) const {
    return compute(instances, std::span<const float>(&running_max, 1), map, dec, coverage_path,
                   robot_m, withheld);
  }

  // ---- the steps (for tests)
  // [current, next] as available (0, 1 or 2 distinct FREE zones).
  std::vector<planning::ZoneId> zones(const planning::SpaceDecomposition& dec,
                                      std::span<const planning::ZoneId> coverage_path,
                                      const Eigen::Vector3d& robot_m) const;
  // Indices into `instances` chosen for a zone centred at centre_m, in selection order.
  std::vector<size_t> select(std::span<const ObjectInstance> instances,
                             std::span<const float> running_maxes,
                             const Eigen::Vector3d& centre_m) const;
  std::vector<size_t> select(std::span<const ObjectInstance> instances, float running_max,
                             const Eigen::Vector3d& centre_m) const {
    return select(instances, std::span<const float>(&running_max, 1), centre_m);
  }
  // Whether the instance passes the similarity gate for at least one query.
  bool above_gate(const ObjectInstance& instance, std::span<const float> running_maxes) const;
  // One ray of zone `zone` from the column of start_m at height z_m toward target_m (xy).
  std::optional<RayEnd> cast_ray(const mapping::VoxelMap& map,
                                 const planning::SpaceDecomposition& dec, planning::ZoneId zone,
                                 const Eigen::Vector3d& start_m, double z_m,
                                 const Eigen::Vector3d& target_m) const;
  // The ray heights for an instance in a zone (clamped, unsnapped).
  std::vector<double> ray_heights(const mapping::VoxelMap& map,
                                  const planning::SpaceDecomposition& dec, planning::ZoneId zone,
                                  const ObjectInstance& instance) const;
  Eigen::Vector3d zone_centre(const planning::Zone& zone) const;

  const ObjectFrontierConfig& config() const { return config_; }

 private:
  explicit ObjectFrontiers(const ObjectFrontierConfig& config) : config_(config) {}
  bool passable(const mapping::VoxelMap& map, const planning::SpaceDecomposition& dec,
                planning::ZoneId zone, const Eigen::Vector3i& v) const;

 public:
  // Whether the segment from `from_m` to the point of the instance's box nearest it crosses
  // no OCCUPIED voxel outside that box (voxel traversal at map resolution).
  static bool sees(const mapping::VoxelMap& map, const Eigen::Vector3d& from_m,
                   const ObjectInstance& instance);
  // The ring viewpoint of ring_viewpoints for `instance` (nullopt when none qualifies).
  std::optional<Eigen::Vector3d> ring_viewpoint(const mapping::VoxelMap& map,
                                                const planning::SpaceDecomposition& dec,
                                                planning::ZoneId zone,
                                                const ObjectInstance& instance) const;

 private:
  ObjectFrontierConfig config_;
};

}  // namespace sage::semantics
