#include "components/trajectory/bspline_cost_terms.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace sage::trajectory::internal {

using Eigen::Vector3d;

ClearanceField::ClearanceField(const mapping::VoxelMap& map, bool unknown_is_obstacle)
    : map_(&map), unknown_is_obstacle_(unknown_is_obstacle) {
  grid_min_ = map.origin_m();
  grid_max_ = map.origin_m() + map.dims().cast<double>() * map.resolution_m();
}

mapping::DistanceAndGradient ClearanceField::query(const Vector3d& p) const {
  mapping::DistanceAndGradient out;
  if (!p.allFinite()) return out;
  if (!map_->is_in_box(p)) {
    const Vector3d c = p.cwiseMax(grid_min_).cwiseMin(grid_max_);
    const Vector3d d = c - p;
    const double n = d.norm();
    out.distance_m = -n;
    if (n > 0.0) out.gradient = d / n;
    return out;
  }
  if (unknown_is_obstacle_ && map_->state_at(p) == mapping::VoxelState::kUnknown) return out;
  return *map_->distance_and_gradient(p);
}

// ---------------------------------------------------------------- smoothness

template <int Dim>
SmoothnessCost<Dim>::SmoothnessCost(double weight) : sw_(std::sqrt(weight)) {}

template <int Dim>
bool SmoothnessCost<Dim>::Evaluate(double const* const* p, double* r, double** J) const {
  constexpr double kCoef[4] = {-1.0, 3.0, -3.0, 1.0};
  for (int d = 0; d < Dim; ++d) {
    r[d] =
        sw_ * (kCoef[0] * p[0][d] + kCoef[1] * p[1][d] + kCoef[2] * p[2][d] + kCoef[3] * p[3][d]);
  }
  if (J) {
    for (int b = 0; b < 4; ++b) {
      if (!J[b]) continue;
      for (int i = 0; i < Dim; ++i) {
        for (int j = 0; j < Dim; ++j) J[b][i * Dim + j] = i == j ? sw_ * kCoef[b] : 0.0;
      }
    }
  }
  return true;
}

// ---------------------------------------------------------------- clearance

ClearanceCost::ClearanceCost(const ClearanceField* field, double clearance_m, double weight)
    : field_(field), d0_(clearance_m), sw_(std::sqrt(weight)) {}

bool ClearanceCost::Evaluate(double const* const* p, double* r, double** J) const {
  const Vector3d q(p[0][0], p[0][1], p[0][2]);
  const mapping::DistanceAndGradient dg = field_->query(q);
  const bool active = dg.distance_m < d0_;
  r[0] = active ? sw_ * (d0_ - dg.distance_m) : 0.0;
  if (J && J[0]) {
    for (int j = 0; j < 3; ++j) J[0][j] = active ? -sw_ * dg.gradient[j] : 0.0;
  }
  return true;
}

// ---------------------------------------------------------------- limits

template <int Dim>
VelocityLimitCost<Dim>::VelocityLimitCost(double max_velocity, double weight)
    : vmax2_(max_velocity * max_velocity), sw_(std::sqrt(weight)) {}

template <int Dim>
bool VelocityLimitCost<Dim>::Evaluate(double const* const* p, double* r, double** J) const {
  const double dt = p[2][0];
  double V[Dim];
  double v2 = 0.0;
  for (int d = 0; d < Dim; ++d) {
    V[d] = (p[1][d] - p[0][d]) / dt;
    v2 += V[d] * V[d];
  }
  const bool active = v2 > vmax2_;
  r[0] = active ? sw_ * (v2 - vmax2_) : 0.0;
  if (J) {
    for (int d = 0; d < Dim; ++d) {
      const double g = active ? sw_ * 2.0 * V[d] / dt : 0.0;
      if (J[0]) J[0][d] = -g;
      if (J[1]) J[1][d] = g;
    }
    if (J[2]) J[2][0] = active ? -sw_ * 2.0 * v2 / dt : 0.0;
  }
  return true;
}

template <int Dim>
AccelerationLimitCost<Dim>::AccelerationLimitCost(double max_acceleration, double weight)
    : amax2_(max_acceleration * max_acceleration), sw_(std::sqrt(weight)) {}

template <int Dim>
bool AccelerationLimitCost<Dim>::Evaluate(double const* const* p, double* r, double** J) const {
  const double dt = p[3][0];
  const double inv2 = 1.0 / (dt * dt);
  double A[Dim];
  double a2 = 0.0;
  for (int d = 0; d < Dim; ++d) {
    A[d] = (p[2][d] - 2.0 * p[1][d] + p[0][d]) * inv2;
    a2 += A[d] * A[d];
  }
  const bool active = a2 > amax2_;
  r[0] = active ? sw_ * (a2 - amax2_) : 0.0;
  if (J) {
    for (int d = 0; d < Dim; ++d) {
      const double g = active ? sw_ * 2.0 * A[d] * inv2 : 0.0;
      if (J[0]) J[0][d] = g;
      if (J[1]) J[1][d] = -2.0 * g;
      if (J[2]) J[2][d] = g;
    }
    if (J[3]) J[3][0] = active ? -sw_ * 4.0 * a2 / dt : 0.0;
  }
  return true;
}

// ---------------------------------------------------------------- point target

template <int Dim>
PointTargetCost<Dim>::PointTargetCost(const Vec& target, double weight)
    : target_(target), sw_(std::sqrt(weight)) {}

template <int Dim>
bool PointTargetCost<Dim>::Evaluate(double const* const* p, double* r, double** J) const {
  for (int d = 0; d < Dim; ++d) r[d] = sw_ * (p[0][d] - target_[d]);
  if (J && J[0]) {
    for (int i = 0; i < Dim; ++i) {
      for (int j = 0; j < Dim; ++j) J[0][i * Dim + j] = i == j ? sw_ : 0.0;
    }
  }
  return true;
}

// ---------------------------------------------------------------- boundary elimination

template <int Dim>
void BoundaryModel<Dim>::offset(const Vec& v, const Vec& a, int k, double dt, Vec& c, Vec& dc) {
  switch (k) {
    case 0:
      c = -v * dt + a * (dt * dt / 3.0);
      dc = -v + a * (2.0 * dt / 3.0);
      break;
    case 1:
      c = -a * (dt * dt / 6.0);
      dc = -a * (dt / 3.0);
      break;
    default:
      c = v * dt + a * (dt * dt / 3.0);
      dc = v + a * (2.0 * dt / 3.0);
      break;
  }
}

template <int Dim>
MappedCost<Dim>::MappedCost(ceres::CostFunction* inner, std::vector<int> points, bool inner_uses_dt,
                            const BoundaryModel<Dim>* model, double* free_points, double* end_point,
                            double* dt)
    : inner_(inner), points_(std::move(points)), inner_uses_dt_(inner_uses_dt), model_(model) {
  using Kind = typename BoundaryModel<Dim>::Kind;
  set_num_residuals(inner->num_residuals());
  std::vector<int32_t>* sizes = mutable_parameter_block_sizes();
  bool any_boundary = false;
  bool any_tail = false;
  for (int i : points_) {
    const Kind k = model_->kind(i);
    if (k == Kind::kFree) {
      outer_of_point_.push_back(static_cast<int>(blocks_.size()));
      blocks_.push_back(free_points + Dim * i);
      sizes->push_back(Dim);
    } else {
      outer_of_point_.push_back(-1);
      any_boundary = true;
      any_tail = any_tail || k == Kind::kTail;
    }
  }
  if (any_tail) {
    end_block_ = static_cast<int>(blocks_.size());
    blocks_.push_back(end_point);
    sizes->push_back(Dim);
  }
  if (any_boundary || inner_uses_dt_) {
    dt_block_ = static_cast<int>(blocks_.size());
    blocks_.push_back(dt);
    sizes->push_back(1);
  }
}

template <int Dim>
MappedCost<Dim>::~MappedCost() {
  delete inner_;
}

template <int Dim>
bool MappedCost<Dim>::Evaluate(double const* const* p, double* r, double** J) const {
  using Kind = typename BoundaryModel<Dim>::Kind;
  using Vec = typename BoundaryModel<Dim>::Vec;
  const int np = static_cast<int>(points_.size());
  const int nr = num_residuals();
  const double dt = dt_block_ >= 0 ? p[dt_block_][0] : 0.0;
  // Inner parameter values (points, then dt) and the chain factors of mapped points.
  std::vector<Vec> values(static_cast<size_t>(np));
  std::vector<Vec> dvalue_ddt(static_cast<size_t>(np), Vec::Zero());
  std::vector<const double*> inner_params(static_cast<size_t>(np) + (inner_uses_dt_ ? 1 : 0));
  for (int j = 0; j < np; ++j) {
    const int i = points_[static_cast<size_t>(j)];
    const Kind k = model_->kind(i);
    Vec& v = values[static_cast<size_t>(j)];
    if (k == Kind::kFree) {
      inner_params[static_cast<size_t>(j)] = p[outer_of_point_[static_cast<size_t>(j)]];
      continue;
    }
    Vec c, dc;
    if (k == Kind::kHead) {
      BoundaryModel<Dim>::offset(model_->start_v, model_->start_a, i, dt, c, dc);
      v = model_->start_p + c;
    } else {
      BoundaryModel<Dim>::offset(model_->end_v, model_->end_a, i - (model_->num_points - 3), dt, c,
                                 dc);
      v = Eigen::Map<const Vec>(p[end_block_]) + c;
    }
    dvalue_ddt[static_cast<size_t>(j)] = dc;
    inner_params[static_cast<size_t>(j)] = v.data();
  }
  if (inner_uses_dt_) inner_params.back() = &dt;

  if (!J) return inner_->Evaluate(inner_params.data(), r, nullptr);
  const size_t n_inner = inner_params.size();
  std::vector<std::vector<double>> Ji(n_inner);
  std::vector<double*> Jptr(n_inner);
  for (size_t b = 0; b < n_inner; ++b) {
    Ji[b].assign(static_cast<size_t>(nr) * (b < static_cast<size_t>(np) ? Dim : 1), 0.0);
    Jptr[b] = Ji[b].data();
  }
  if (!inner_->Evaluate(inner_params.data(), r, Jptr.data())) return false;
  const int n_outer = static_cast<int>(blocks_.size());
  for (int b = 0; b < n_outer; ++b) {
    if (J[b]) std::fill(J[b], J[b] + nr * parameter_block_sizes()[static_cast<size_t>(b)], 0.0);
  }
  for (int j = 0; j < np; ++j) {
    const double* Jj = Ji[static_cast<size_t>(j)].data();
    const int i = points_[static_cast<size_t>(j)];
    const Kind k = model_->kind(i);
    const int target = k == Kind::kFree ? outer_of_point_[static_cast<size_t>(j)]
                                        : (k == Kind::kTail ? end_block_ : -1);
    if (target >= 0 && J[target]) {
      for (int e = 0; e < nr * Dim; ++e) J[target][e] += Jj[e];
    }
    if (k != Kind::kFree && J[dt_block_]) {
      const Vec& dc = dvalue_ddt[static_cast<size_t>(j)];
      for (int row = 0; row < nr; ++row) {
        for (int d = 0; d < Dim; ++d) J[dt_block_][row] += Jj[row * Dim + d] * dc[d];
      }
    }
  }
  if (inner_uses_dt_ && J[dt_block_]) {
    for (int row = 0; row < nr; ++row) J[dt_block_][row] += Ji.back()[static_cast<size_t>(row)];
  }
  return true;
}

// ---------------------------------------------------------------- time

TimeCost::TimeCost(int num_intervals, double weight) : wn_(weight * num_intervals) {}

bool TimeCost::Evaluate(double const* const* p, double* r, double** J) const {
  const double dt = p[0][0];
  if (!(dt > 0.0)) return false;
  r[0] = std::sqrt(wn_ * dt);
  if (J && J[0]) J[0][0] = 0.5 * std::sqrt(wn_ / dt);
  return true;
}

// ---------------------------------------------------------------- spline point

SplinePointCost::SplinePointCost(const std::array<double, 4>& basis, double target, double weight)
    : b_(basis), target_(target), sw_(std::sqrt(weight)) {}

bool SplinePointCost::Evaluate(double const* const* p, double* r, double** J) const {
  double v = 0.0;
  for (int j = 0; j < 4; ++j) v += b_[static_cast<size_t>(j)] * p[j][0];
  r[0] = sw_ * (v - target_);
  if (J) {
    for (int j = 0; j < 4; ++j) {
      if (J[j]) J[j][0] = sw_ * b_[static_cast<size_t>(j)];
    }
  }
  return true;
}

std::array<double, 4> cubic_bspline_basis(double u) {
  const double u2 = u * u;
  const double u3 = u2 * u;
  return {(1.0 - 3.0 * u + 3.0 * u2 - u3) / 6.0, (4.0 - 6.0 * u2 + 3.0 * u3) / 6.0,
          (1.0 + 3.0 * u + 3.0 * u2 - 3.0 * u3) / 6.0, u3 / 6.0};
}

template class SmoothnessCost<1>;
template class SmoothnessCost<3>;
template class VelocityLimitCost<1>;
template class VelocityLimitCost<3>;
template class AccelerationLimitCost<1>;
template class AccelerationLimitCost<3>;
template class PointTargetCost<1>;
template class PointTargetCost<3>;
template struct BoundaryModel<1>;
template struct BoundaryModel<3>;
template class MappedCost<1>;
template class MappedCost<3>;

}  // namespace sage::trajectory::internal
