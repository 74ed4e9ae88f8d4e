// Ceres residual blocks of the B-spline optimisers (position and yaw), with analytic
// Jacobians. Exposed for the optimisers and their gradient tests; not a public API.
//
// Ceres minimises 1/2 sum r^2; every term here is r = sqrt(weight) * term, so the cost is
// 1/2 sum weight * term^2 and the weights are the FALCON weights:
//   SmoothnessCost        term = P_{i+3} - 3 P_{i+2} + 3 P_{i+1} - P_i           (m)
//   ClearanceCost         term = max(0, d0 - d(P_i)), d from ClearanceField      (m)
//   VelocityLimitCost     term = max(0, |V_i|^2 - v_max^2), V_i = (P_{i+1} - P_i) / dt
//   AccelerationLimitCost term = max(0, |A_i|^2 - a_max^2)
//   PointTargetCost       term = x - target (the end position / end yaw)
//   TimeCost              term = sqrt(n dt) (so the cost is weight * n dt / 2, linear in
//                         the duration)
//   SplinePointCost       term = sum_j b_j Q_j - target (a spline value at a fixed time)
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>
#include <ceres/sized_cost_function.h>

#include "components/mapping/voxel_map.h"

namespace sage::trajectory::internal {

// Distance field seen by the optimiser: the ESDF inside the map's grid; outside the grid
// -(distance to the grid) with the gradient pointing back inside (a strong obstacle whose
// penalty grows with the distance); with unknown_is_obstacle, an UNKNOWN voxel reads as
// distance 0 with zero gradient (maximal hinge value: steps into unknown space are
// rejected, but there is no direction to push a point out of it). A non-finite point
// reads as distance 0, zero gradient.
class ClearanceField {
 public:
  ClearanceField(const mapping::VoxelMap& map, bool unknown_is_obstacle);
  mapping::DistanceAndGradient query(const Eigen::Vector3d& p) const;

 private:
  const mapping::VoxelMap* map_;
  bool unknown_is_obstacle_;
  Eigen::Vector3d grid_min_, grid_max_;
};

template <int Dim>
class SmoothnessCost final : public ceres::SizedCostFunction<Dim, Dim, Dim, Dim, Dim> {
 public:
  explicit SmoothnessCost(double weight);
  bool Evaluate(double const* const* p, double* r, double** J) const override;

 private:
  double sw_;
};

class ClearanceCost final : public ceres::SizedCostFunction<1, 3> {
 public:
  ClearanceCost(const ClearanceField* field, double clearance_m, double weight);
  bool Evaluate(double const* const* p, double* r, double** J) const override;

 private:
  const ClearanceField* field_;
  double d0_;
  double sw_;
};

// Parameters: P_i, P_{i+1}, dt.
template <int Dim>
class VelocityLimitCost final : public ceres::SizedCostFunction<1, Dim, Dim, 1> {
 public:
  VelocityLimitCost(double max_velocity, double weight);
  bool Evaluate(double const* const* p, double* r, double** J) const override;

 private:
  double vmax2_;
  double sw_;
};

// Parameters: P_i, P_{i+1}, P_{i+2}, dt.
template <int Dim>
class AccelerationLimitCost final : public ceres::SizedCostFunction<1, Dim, Dim, Dim, 1> {
 public:
  AccelerationLimitCost(double max_acceleration, double weight);
  bool Evaluate(double const* const* p, double* r, double** J) const override;

 private:
  double amax2_;
  double sw_;
};

// sqrt(w) * (x - target) on one point block.
template <int Dim>
class PointTargetCost final : public ceres::SizedCostFunction<Dim, Dim> {
 public:
  using Vec = Eigen::Matrix<double, Dim, 1>;
  PointTargetCost(const Vec& target, double weight);
  bool Evaluate(double const* const* p, double* r, double** J) const override;

 private:
  Vec target_;
  double sw_;
};

class TimeCost final : public ceres::SizedCostFunction<1, 1> {
 public:
  TimeCost(int num_intervals, double weight);
  bool Evaluate(double const* const* p, double* r, double** J) const override;

 private:
  double wn_;
};

// 1-D: sqrt(w) * (b . [Q_i..Q_{i+3}] - target), basis weights b fixed.
class SplinePointCost final : public ceres::SizedCostFunction<1, 1, 1, 1, 1> {
 public:
  SplinePointCost(const std::array<double, 4>& basis, double target, double weight);
  bool Evaluate(double const* const* p, double* r, double** J) const override;

 private:
  std::array<double, 4> b_;
  double target_;
  double sw_;
};

// Position basis weights of the 4 control points of the interval containing u in [0, 1].
std::array<double, 4> cubic_bspline_basis(double u);

// Exact boundary constraints by elimination. The first three control points are fixed by
// the start state and dt, the last three by the end point E (a free variable: the end
// position, since (Q0 + 4 Q1 + Q2) / 6 = E) and the end velocity / acceleration:
//   Q_k = base + c_k(dt),  c = [-v dt + a dt^2/3, -a dt^2/6, v dt + a dt^2/3]
// (boundary_control_points). Control point i of an N-point spline is then kHead (i < 3),
// kTail (i >= N - 3) or kFree (its own parameter block).
template <int Dim>
struct BoundaryModel {
  using Vec = Eigen::Matrix<double, Dim, 1>;
  Vec start_p, start_v, start_a;  // head
  Vec end_v, end_a;               // tail (base = E)
  int num_points = 0;

  enum class Kind { kFree, kHead, kTail };
  Kind kind(int i) const {
    return i < 3 ? Kind::kHead : (i >= num_points - 3 ? Kind::kTail : Kind::kFree);
  }
  // Offset c_k(dt) and its derivative for slot k = 0..2 of the head or tail.
  static void offset(const Vec& v, const Vec& a, int k, double dt, Vec& c, Vec& dc_ddt);
};

// Wraps an inner cost over control points (Dim-sized blocks, in `points` order) and
// optionally dt (its last block) into a cost over the free variables: the kFree point
// blocks (pointers into `free_points`, Dim x N), E and dt, chaining the Jacobians through
// the boundary model. parameter_blocks() gives the pointers to pass to AddResidualBlock.
template <int Dim>
class MappedCost final : public ceres::CostFunction {
 public:
  MappedCost(ceres::CostFunction* inner, std::vector<int> points, bool inner_uses_dt,
             const BoundaryModel<Dim>* model, double* free_points, double* end_point, double* dt);
  ~MappedCost() override;
  MappedCost(const MappedCost&) = delete;
  MappedCost& operator=(const MappedCost&) = delete;
  bool Evaluate(double const* const* p, double* r, double** J) const override;
  const std::vector<double*>& parameter_blocks() const { return blocks_; }

 private:
  ceres::CostFunction* inner_;
  std::vector<int> points_;
  bool inner_uses_dt_;
  const BoundaryModel<Dim>* model_;
  std::vector<int> outer_of_point_;  // outer block of each kFree point, -1 otherwise
  int end_block_ = -1;
  int dt_block_ = -1;
  std::vector<double*> blocks_;
};

extern template class SmoothnessCost<1>;
extern template class SmoothnessCost<3>;
extern template class VelocityLimitCost<1>;
extern template class VelocityLimitCost<3>;
extern template class AccelerationLimitCost<1>;
extern template class AccelerationLimitCost<3>;
extern template class PointTargetCost<1>;
extern template class PointTargetCost<3>;
extern template struct BoundaryModel<1>;
extern template struct BoundaryModel<3>;
extern template class MappedCost<1>;
extern template class MappedCost<3>;

}  // namespace sage::trajectory::internal
