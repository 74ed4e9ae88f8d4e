// Cost policies of the exploration manager (docs/exploration.md): how the geometric travel
// times of FALCON's coverage path (ATSP over zone centres) and local path (SOP over frontier
// viewpoints) become the solver's edge costs. FALCON's policy is the identity; SAGE (paper
// eq. tsp_scale_factor / m_SOP) multiplies by a per-destination factor and adds object
// viewpoints; the Semantics ablation replaces the costs by 1 - similarity. The manager builds
// the geometric matrices, then asks the policy for every entry, so a policy never needs the
// map or the solvers.
#pragma once

#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "components/planning/frontiers.h"
#include "components/planning/space_decomposition.h"

namespace sage::planning {

// A node of the coverage path (ATSP): the robot (index 0) or an active zone.
struct CoverageNode {
  enum class Kind : uint8_t { kRobot, kFreeZone, kUnknownZone };
  Kind kind = Kind::kRobot;
  ZoneId zone = 0;                                       // unset for the robot
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // active centre / robot position
};

// A node of the local path (SOP): the robot (first), a frontier viewpoint, an extra viewpoint
// from the policy (e.g. SAGE's object frontiers), or a coverage-path node (last ones; a free
// end node when there is none).
struct LocalNode {
  // kEnd: a free end (cost 0 to it) when the coverage path has no node after the robot.
  enum class Kind : uint8_t { kRobot, kFrontier, kExtra, kCoverage, kEnd };
  Kind kind = Kind::kRobot;
  FrontierId frontier = kNoFrontier;  // kFrontier
  int extra_index = -1;               // kExtra: index into the policy's extra viewpoints
  ZoneId zone = 0;                    // kCoverage: the zone; kFrontier: the owning free zone
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
};

// A viewpoint a policy adds to the local path (kExtra), flown to like a frontier viewpoint.
struct ExtraViewpoint {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
  uint64_t tag = 0;  // the policy's own identifier (e.g. an object instance id)
};

// What a policy may look at when a replanning cycle begins.
struct PolicyContext {
  const mapping::VoxelMap* map = nullptr;
  const FrontierMap* frontiers = nullptr;
  const SpaceDecomposition* decomposition = nullptr;
  Eigen::Vector3d robot_m = Eigen::Vector3d::Zero();
  std::vector<ZoneId> coverage_path;  // set before extra_viewpoints(): the ATSP order (zones)
};

class CostPolicy {
 public:
  virtual ~CostPolicy() = default;
  virtual std::string_view name() const = 0;
  // Once per cycle, before any cost is asked for.
  virtual void begin_cycle(const PolicyContext& context) { (void)context; }
  // ATSP entry from -> to given its geometric cost (s). Must be finite and >= 0.
  virtual double coverage_cost(const CoverageNode& from, const CoverageNode& to,
                               double geometric_s) const = 0;
  // SOP arc from -> to given its geometric cost (s). Must be finite and >= 0.
  virtual double local_cost(const LocalNode& from, const LocalNode& to,
                            double geometric_s) const = 0;
  // Viewpoints added to the local path of this cycle (after the coverage path is known).
  virtual std::vector<ExtraViewpoint> extra_viewpoints(const PolicyContext& context) {
    (void)context;
    return {};
  }
  // Whether the SOP must visit this local node before every node for which this is false (a
  // precedence constraint of the sequential ordering problem; asked after the costs). Only
  // extra viewpoints may be marked; FALCON marks none.
  virtual bool visit_first(const LocalNode& node) const {
    (void)node;
    return false;
  }
};

// FALCON: the geometric costs unchanged, no extra viewpoints.
class GeometricCostPolicy final : public CostPolicy {
 public:
  std::string_view name() const override { return "falcon"; }
  double coverage_cost(const CoverageNode&, const CoverageNode&, double g) const override {
    return g;
  }
  double local_cost(const LocalNode&, const LocalNode&, double g) const override { return g; }
};

}  // namespace sage::planning
