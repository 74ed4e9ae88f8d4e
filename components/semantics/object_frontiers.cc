#include "components/semantics/object_frontiers.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "components/common/config.h"

namespace sage::semantics {

using common::Error;
using common::Result;
using common::Status;
using Eigen::Vector3d;
using Eigen::Vector3i;
using mapping::VoxelMap;
using mapping::VoxelState;
using planning::SpaceDecomposition;
using planning::Zone;
using planning::ZoneId;
using planning::ZoneKind;

ObjectFrontierConfig paper_faithful(ObjectFrontierConfig c) {
  c.similarity_fraction = 0.5;  // the paper: half the running max
  c.max_box_distance_m = 0.0;
  c.require_line_of_sight = false;
  c.min_instance_voxels = 0;
  c.min_instance_observations = 0;
  c.ring_viewpoints = false;
  return c;
}

void declare_config(ObjectFrontierConfig& c, common::ConfigDeclarer& d) {
  d.name("ObjectFrontierConfig");
  d.field("r_obj_m", c.r_obj_m, "m").greater_than(0.0);
  d.field("similarity_fraction", c.similarity_fraction, "1").in_range(0.0, 1.0);
  d.field("max_objects_per_zone", c.max_objects_per_zone, "instances").in_range(1, 100);
  d.field("min_separation_m", c.min_separation_m, "m").at_least(0.0);
  d.field("rays_per_object", c.rays_per_object, "rays").in_range(1, 16);
  d.field("min_object_distance_m", c.min_object_distance_m, "m").at_least(0.0);
  d.field("min_clearance_m", c.min_clearance_m, "m").at_least(0.0);
  d.field("use_active_centre", c.use_active_centre);
  d.field("max_box_distance_m", c.max_box_distance_m, "m").at_least(0.0);
  d.field("require_line_of_sight", c.require_line_of_sight);
  d.field("min_instance_voxels", c.min_instance_voxels, "voxels").at_least(0);
  d.field("min_instance_observations", c.min_instance_observations, "components").at_least(0);
  d.field("ring_viewpoints", c.ring_viewpoints);
  d.field("ring_min_distance_m", c.ring_min_distance_m, "m").at_least(0.0);
  d.field("ring_max_distance_m", c.ring_max_distance_m, "m").greater_than(0.0);
  d.field("ring_min_height_m", c.ring_min_height_m, "m").at_least(0.0);
  d.check(c.ring_min_distance_m < c.ring_max_distance_m,
          "ring_min_distance_m must be < ring_max_distance_m");
}

Result<ObjectFrontiers> ObjectFrontiers::create(const ObjectFrontierConfig& config) {
  if (Status s = common::validate(config); !s.ok()) {
    return Error{"ObjectFrontierConfig: " + s.error().message};
  }
  return ObjectFrontiers(config);
}

Vector3d ObjectFrontiers::zone_centre(const Zone& zone) const {
  return config_.use_active_centre && zone.active ? zone.active_centre_m : zone.centre_m;
}

std::vector<ZoneId> ObjectFrontiers::zones(const SpaceDecomposition& dec,
                                           std::span<const ZoneId> coverage_path,
                                           const Vector3d& robot_m) const {
  auto is_free = [&](ZoneId id) {
    const Zone* z = dec.zone(id);
    return z != nullptr && z->kind == ZoneKind::kFree;
  };
  std::vector<ZoneId> out;
  std::optional<ZoneId> current;
  if (const std::optional<ZoneId> rz = dec.zone_of(robot_m); rz && is_free(*rz)) current = rz;
  if (!current) {
    for (ZoneId id : coverage_path) {
      if (is_free(id)) {
        current = id;
        break;
      }
    }
  }
  if (!current) return out;
  out.push_back(*current);
  const auto pos = std::find(coverage_path.begin(), coverage_path.end(), *current);
  const auto from = pos == coverage_path.end() ? coverage_path.begin() : pos + 1;
  for (auto it = from; it != coverage_path.end(); ++it) {
    if (*it != *current && is_free(*it)) {
      out.push_back(*it);
      break;
    }
  }
  return out;
}

bool ObjectFrontiers::above_gate(const ObjectInstance& inst,
                                 std::span<const float> running_maxes) const {
  for (size_t q = 0; q < running_maxes.size() && q < inst.similarities.size(); ++q) {
    if (!(running_maxes[q] > 0.0f)) continue;
    if (static_cast<double>(inst.similarities[q]) >=
        config_.similarity_fraction * static_cast<double>(running_maxes[q])) {
      return true;
    }
  }
  return false;
}

std::vector<size_t> ObjectFrontiers::select(std::span<const ObjectInstance> instances,
                                            std::span<const float> running_maxes,
                                            const Vector3d& centre_m) const {
  std::vector<size_t> out;
  std::vector<size_t> cand;
  for (size_t i = 0; i < instances.size(); ++i) {
    const ObjectInstance& inst = instances[i];
    if (!((inst.centroid_m - centre_m).norm() <= config_.r_obj_m)) continue;
    if (!above_gate(inst, running_maxes)) continue;
    if (inst.voxel_count() < static_cast<size_t>(config_.min_instance_voxels)) continue;
    if (inst.observations < static_cast<uint32_t>(config_.min_instance_observations)) continue;
    cand.push_back(i);
  }
  std::sort(cand.begin(), cand.end(), [&](size_t a, size_t b) {
    if (instances[a].normalized_similarity != instances[b].normalized_similarity) {
      return instances[a].normalized_similarity > instances[b].normalized_similarity;
    }
    if (instances[a].similarity != instances[b].similarity) {
      return instances[a].similarity > instances[b].similarity;
    }
    return instances[a].id < instances[b].id;
  });
  for (size_t i : cand) {
    if (out.size() >= static_cast<size_t>(config_.max_objects_per_zone)) break;
    bool separated = true;
    for (size_t j : out) {
      separated = separated && (instances[i].centroid_m - instances[j].centroid_m).norm() >=
                                   config_.min_separation_m;
    }
    if (separated) out.push_back(i);
  }
  return out;
}

std::vector<double> ObjectFrontiers::ray_heights(const VoxelMap& map, const SpaceDecomposition& dec,
                                                 ZoneId zone, const ObjectInstance& inst) const {
  const double res = map.resolution_m();
  // The zone's cell z range (voxel centres); the whole map height for an unknown zone id.
  int kmin = 0;
  int kmax = map.dims().z() - 1;
  if (dec.zone(zone) != nullptr) {
    const planning::Cell& cell = dec.cell(planning::cell_of_zone(zone));
    kmin = cell.box.min.z();
    kmax = cell.box.max.z();
  }
  const double zlo = map.origin_m().z() + (kmin + 0.5) * res;
  const double zhi = map.origin_m().z() + (kmax + 0.5) * res;
  double bottom = inst.centroid_m.z();
  double top = inst.centroid_m.z();
  if (!inst.box_m.is_empty()) {
    bottom = inst.box_m.min.z();
    top = inst.box_m.max.z();
  }
  const int n = config_.rays_per_object;
  std::vector<double> out;
  out.reserve(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double z = bottom + (k + 0.5) * (top - bottom) / n;
    out.push_back(std::clamp(z, zlo, zhi));
  }
  return out;
}

bool ObjectFrontiers::passable(const VoxelMap& map, const SpaceDecomposition& dec, ZoneId zone,
                               const Vector3i& v) const {
  if (!map.is_in_box(v) || map.state(v) != VoxelState::kFree) return false;
  if (config_.min_clearance_m > 0.0 &&
      !(static_cast<double>(map.esdf_at(v)) >= config_.min_clearance_m)) {
    return false;
  }
  const std::optional<ZoneId> z = dec.zone_of(map.center_of(v));
  return z && *z == zone;
}

std::optional<RayEnd> ObjectFrontiers::cast_ray(const VoxelMap& map, const SpaceDecomposition& dec,
                                                ZoneId zone, const Vector3d& start_m, double z_m,
                                                const Vector3d& target_m) const {
  if (!start_m.allFinite() || !target_m.allFinite() || !std::isfinite(z_m)) return std::nullopt;
  Vector3i v = map.voxel_of(Vector3d(start_m.x(), start_m.y(), z_m));
  if (!passable(map, dec, zone, v)) return std::nullopt;
  RayEnd end;
  end.voxel = v;
  const double res = map.resolution_m();
  const Vector3d s = map.center_of(v);
  const double dx = target_m.x() - s.x();
  const double dy = target_m.y() - s.y();
  const double dist = std::hypot(dx, dy);
  const double len = dist - config_.min_object_distance_m;  // m of travel in xy
  if (dist > 0.0 && len > 0.0) {
    // 2-D grid traversal (voxel units) from the start voxel's centre along (ux, uy).
    const double ux = dx / dist;
    const double uy = dy / dist;
    const double t_end = len / res;
    const double inf = std::numeric_limits<double>::infinity();
    const int step_x = ux > 0.0 ? 1 : (ux < 0.0 ? -1 : 0);
    const int step_y = uy > 0.0 ? 1 : (uy < 0.0 ? -1 : 0);
    // The start is a voxel centre: 0.5 voxel to either face.
    double t_max_x = step_x != 0 ? 0.5 / std::abs(ux) : inf;
    double t_max_y = step_y != 0 ? 0.5 / std::abs(uy) : inf;
    const double t_delta_x = step_x != 0 ? 1.0 / std::abs(ux) : inf;
    const double t_delta_y = step_y != 0 ? 1.0 / std::abs(uy) : inf;
    Vector3i w = v;
    while (true) {
      const double t = std::min(t_max_x, t_max_y);
      if (t > t_end) break;
      if (t_max_x < t_max_y) {
        w.x() += step_x;
        t_max_x += t_delta_x;
      } else {
        w.y() += step_y;
        t_max_y += t_delta_y;
      }
      if (!passable(map, dec, zone, w)) break;
      // The endpoint is a voxel whose centre lies (projected on the ray) within the travel.
      const Vector3d c = map.center_of(w);
      if ((c.x() - s.x()) * ux + (c.y() - s.y()) * uy <= len) {
        end.voxel = w;
        ++end.steps;
      }
    }
  }
  end.position_m = map.center_of(end.voxel);
  return end;
}

std::string_view to_string(Withheld w) {
  switch (w) {
    case Withheld::kOffered:
      return "offered";
    case Withheld::kOutOfRange:
      return "out of range";
    case Withheld::kBelowGate:
      return "below the gate";
    case Withheld::kTooSmall:
      return "too small";
    case Withheld::kCrowded:
      return "crowded out";
    case Withheld::kNoViewpoint:
      return "no viewpoint";
    case Withheld::kTooFar:
      return "viewpoint too far";
    case Withheld::kNoLineOfSight:
      return "no line of sight";
    case Withheld::kVisited:
      return "visited";
    case Withheld::kDeferred:
      return "deferred";
  }
  return "?";
}

std::vector<ObjectViewpoint> ObjectFrontiers::compute(
    std::span<const ObjectInstance> instances, std::span<const float> running_maxes,
    const VoxelMap& map, const SpaceDecomposition& dec, std::span<const ZoneId> coverage_path,
    const Vector3d& robot_m, std::vector<Withheld>* withheld) const {
  std::vector<ObjectViewpoint> out;
  // Progress of each instance (the furthest stage over the zones), kOffered last.
  auto rank = [](Withheld w) { return w == Withheld::kOffered ? 100 : static_cast<int>(w); };
  if (withheld != nullptr) withheld->assign(instances.size(), Withheld::kOutOfRange);
  auto note = [&](size_t idx, Withheld w) {
    if (withheld != nullptr && rank(w) > rank((*withheld)[idx])) (*withheld)[idx] = w;
  };
  for (ZoneId zid : zones(dec, coverage_path, robot_m)) {
    const Zone* zone = dec.zone(zid);
    const Vector3d centre = zone_centre(*zone);
    const std::vector<size_t> chosen = select(instances, running_maxes, centre);
    if (withheld != nullptr) {
      for (size_t i = 0; i < instances.size(); ++i) {
        const ObjectInstance& inst = instances[i];
        if (!((inst.centroid_m - centre).norm() <= config_.r_obj_m)) continue;
        if (!above_gate(inst, running_maxes)) {
          note(i, Withheld::kBelowGate);
        } else if (inst.voxel_count() < static_cast<size_t>(config_.min_instance_voxels) ||
                   inst.observations < static_cast<uint32_t>(config_.min_instance_observations)) {
          note(i, Withheld::kTooSmall);
        } else if (std::find(chosen.begin(), chosen.end(), i) == chosen.end()) {
          note(i, Withheld::kCrowded);
        }
      }
    }
    for (size_t idx : chosen) {
      const ObjectInstance& inst = instances[idx];
      const std::vector<double> heights = ray_heights(map, dec, zid, inst);
      std::optional<RayEnd> best;
      double best_d = std::numeric_limits<double>::infinity();
      int best_ray = 0;
      for (size_t k = 0; k < heights.size(); ++k) {
        const std::optional<RayEnd> e =
            cast_ray(map, dec, zid, centre, heights[k], inst.centroid_m);
        if (!e) continue;
        const double d = (e->position_m - inst.centroid_m).norm();
        if (d < best_d) {
          best_d = d;
          best = e;
          best_ray = static_cast<int>(k);
        }
      }
      auto box_distance = [&](const Vector3d& p) {
        const Vector3d q = p.cwiseMax(inst.box_m.min).cwiseMin(inst.box_m.max);
        return (p - q).norm();
      };
      if (config_.ring_viewpoints && !inst.box_m.is_empty() &&
          (!best || box_distance(best->position_m) > config_.ring_max_distance_m)) {
        if (auto ring = ring_viewpoint(map, dec, zid, inst)) {
          RayEnd r;
          r.voxel = map.voxel_of(*ring);
          r.position_m = *ring;
          best = r;
          best_d = (r.position_m - inst.centroid_m).norm();
          best_ray = -1;  // the ring, not a ray
        }
      }
      if (!best) {
        note(idx, Withheld::kNoViewpoint);
        continue;
      }
      if (config_.max_box_distance_m > 0.0 && !inst.box_m.is_empty()) {
        if (box_distance(best->position_m) > config_.max_box_distance_m) {
          note(idx, Withheld::kTooFar);
          continue;
        }
      }
      if (config_.require_line_of_sight && !sees(map, best->position_m, inst)) {
        note(idx, Withheld::kNoLineOfSight);
        continue;
      }
      note(idx, Withheld::kOffered);
      ObjectViewpoint ov;
      ov.viewpoint.position_m = best->position_m;
      ov.viewpoint.yaw_rad = std::atan2(inst.centroid_m.y() - best->position_m.y(),
                                        inst.centroid_m.x() - best->position_m.x());
      ov.viewpoint.tag = inst.id;
      ov.zone = zid;
      ov.instance_id = inst.id;
      ov.ray = best_ray;
      ov.distance_to_object_m = best_d;
      ov.similarity = inst.similarity;
      out.push_back(ov);
    }
  }
  return out;
}

std::optional<Vector3d> ObjectFrontiers::ring_viewpoint(const VoxelMap& map,
                                                        const SpaceDecomposition& dec, ZoneId zone,
                                                        const ObjectInstance& inst) const {
  const double res = map.resolution_m();
  const Zone* z = dec.zone(zone);
  const Vector3d centre = z != nullptr ? zone_centre(*z) : inst.centroid_m;
  // Height: the box's middle, clamped into [floor + ring_min_height_m, the cell's top voxel].
  double top = map.origin_m().z() + map.dims().z() * res - 0.5 * res;
  if (z != nullptr) {
    top = map.origin_m().z() + (dec.cell(planning::cell_of_zone(zone)).box.max.z() + 0.5) * res;
  }
  const double lo = map.origin_m().z() + config_.ring_min_height_m;
  const double height =
      std::clamp(0.5 * (inst.box_m.min.z() + inst.box_m.max.z()), lo, std::max(lo, top));
  const double R = config_.ring_max_distance_m, r0 = config_.ring_min_distance_m;
  const Vector3i vmin =
      map.voxel_of(Vector3d(inst.box_m.min.x() - R, inst.box_m.min.y() - R, height));
  const Vector3i vmax =
      map.voxel_of(Vector3d(inst.box_m.max.x() + R, inst.box_m.max.y() + R, height));
  std::optional<Vector3d> best;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (int j = vmin.y(); j <= vmax.y(); ++j) {
    for (int i = vmin.x(); i <= vmax.x(); ++i) {
      const Vector3i v(i, j, vmin.z());
      if (!map.is_in_box(v) || map.state(v) != VoxelState::kFree) continue;
      const Vector3d c = map.center_of(v);
      // Horizontal distance to the box's footprint.
      const double dx = std::max({inst.box_m.min.x() - c.x(), 0.0, c.x() - inst.box_m.max.x()});
      const double dy = std::max({inst.box_m.min.y() - c.y(), 0.0, c.y() - inst.box_m.max.y()});
      const double d = std::hypot(dx, dy);
      if (d < r0 || d > R) continue;
      if (config_.min_clearance_m > 0.0 &&
          !(static_cast<double>(map.esdf_at(v)) >= config_.min_clearance_m)) {
        continue;
      }
      const double d2 = (c - centre).head<2>().squaredNorm();
      if (d2 >= best_d2) continue;  // scan by y, then x: ties keep the lower y, then x
      if (!sees(map, c, inst)) continue;
      best_d2 = d2;
      best = c;
    }
  }
  return best;
}

bool ObjectFrontiers::sees(const VoxelMap& map, const Vector3d& from_m,
                           const ObjectInstance& inst) {
  if (inst.box_m.is_empty() || !from_m.allFinite()) return false;
  const Vector3d to = from_m.cwiseMax(inst.box_m.min).cwiseMin(inst.box_m.max);
  const double len = (to - from_m).norm();
  if (len <= 0.0) return true;
  // Samples every half voxel; a voxel inside the instance's box (its own surfaces) ends it.
  const double step = 0.5 * map.resolution_m();
  const int n = static_cast<int>(std::ceil(len / step));
  for (int i = 1; i <= n; ++i) {
    const Vector3d p = from_m + (to - from_m) * (static_cast<double>(i) / n);
    const Vector3i v = map.voxel_of(p);
    if (!map.is_in_box(v)) return false;
    if ((v.array() >= inst.box_voxels.min.array()).all() &&
        (v.array() <= inst.box_voxels.max.array()).all()) {
      return true;
    }
    if (map.state(v) == VoxelState::kOccupied) return false;
  }
  return true;
}

std::vector<planning::ExtraViewpoint> ObjectFrontiers::viewpoints(
    const SemanticMemory& memory, const VoxelMap& map, const SpaceDecomposition& dec,
    std::span<const ZoneId> coverage_path, const Vector3d& robot_m) const {
  std::vector<planning::ExtraViewpoint> out;
  std::vector<float> running_maxes;
  for (size_t q = 0; q < memory.queries().size(); ++q)
    running_maxes.push_back(memory.running_max(q));
  for (const ObjectViewpoint& ov :
       compute(memory.instances(), running_maxes, map, dec, coverage_path, robot_m)) {
    out.push_back(ov.viewpoint);
  }
  return out;
}

}  // namespace sage::semantics
