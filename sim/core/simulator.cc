#include "sim/core/simulator.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "components/common/config.h"
#include "sim/scene/categories.h"

namespace sage::sim {

void declare_config(SimConfig& c, common::ConfigDeclarer& d) {
  d.name("SimConfig");
  d.field("camera_rig", c.camera_rig).one_of({"epee", "starling2"});
  d.field("odometry_rate_hz", c.odometry_rate_hz, "Hz").in_range(1.0, 1000.0);
  d.field("camera_every_n_ticks", c.camera_every_n_ticks, "ticks").in_range(1, 100);
  d.field("color_every_n_frames", c.color_every_n_frames, "frames").in_range(1, 100);
  d.field("color_offset_ticks", c.color_offset_ticks, "ticks").in_range(0, 99);
  d.check(c.color_offset_ticks < c.camera_every_n_ticks,
          "color_offset_ticks must be < camera_every_n_ticks");
  d.field("max_mission_s", c.max_mission_s, "s").greater_than(0.0);
  d.field("depth_noise_sigma_m_at_1m", c.depth_noise_sigma_m_at_1m, "m").at_least(0.0);
  d.field("depth_dropout_probability", c.depth_dropout_probability).in_range(0.0, 1.0);
  d.field("render_threads", c.render_threads, "threads").in_range(1, 64);
  d.field("coverage_pixel_stride", c.coverage_pixel_stride, "px").in_range(1, 64);
  d.field("start_height_m", c.start_height_m, "m").in_range(0.2, 10.0);
  d.nested("vehicle", c.vehicle);
  d.nested("coverage", c.coverage);
}

render::TriangleScene triangle_scene(const Scene& scene) {
  const auto& table = CategoryTable::default_table().categories();
  auto category_index = [&](const std::string& name) -> uint16_t {
    for (size_t i = 0; i < table.size(); ++i) {
      if (table[i].name == name) return static_cast<uint16_t>(i + 1);
    }
    return static_cast<uint16_t>(table.size() + 1);  // unknown: one shared colour
  };
  render::TriangleScene t;
  for (const auto& b : scene.structure) t.add_box(b.center, b.R_world_box, b.half_extents, 0, 0);
  for (const auto& o : scene.objects) {
    const uint16_t c = category_index(o.category);
    for (const auto& p : o.parts)
      t.add_box(p.center, p.R_world_box, p.half_extents, o.instance_id, c);
  }
  // Mesh scenes: triangles as they are, with their object's instance id and category.
  for (const auto& m : scene.meshes) {
    uint16_t c = render::kStructureCategory;
    if (m.instance_id != render::kStructureInstance) {
      const SceneObject* o = scene.find_object(m.instance_id);
      c = o != nullptr ? category_index(o->category) : static_cast<uint16_t>(table.size() + 1);
    }
    const int32_t base = static_cast<int32_t>(t.vertices.size());
    for (const auto& v : m.vertices) t.vertices.push_back(v.cast<float>());
    for (const auto& tri : m.triangles) {
      t.triangles.push_back(tri + Eigen::Vector3i::Constant(base));
      t.triangle_instance.push_back(m.instance_id);
      t.triangle_category.push_back(c);
    }
  }
  return t;
}

common::Result<StartPose> seeded_start(const Scene& scene, uint64_t seed, double height_m) {
  if (scene.start_candidates.empty()) {
    return common::Error{"scene '" + scene.name + "' has no collision-free start candidate"};
  }
  std::mt19937_64 rng(seed);
  // Candidates are sorted most open first; draw among the 20 most open.
  const size_t n = std::min<size_t>(20, scene.start_candidates.size());
  StartPose s = scene.start_candidates[std::uniform_int_distribution<size_t>(0, n - 1)(rng)];
  s.yaw = std::uniform_real_distribution<double>(-common::kPi, common::kPi)(rng);
  s.position.z() = height_m;
  return s;
}

Simulator::Simulator(Scene scene, const SimConfig& config, render::CameraRig rig,
                     eval::GroundTruthGrid grid)
    : scene_(std::move(scene)), config_(config), rig_(std::move(rig)), grid_(std::move(grid)) {}

Simulator::~Simulator() = default;

common::Result<std::unique_ptr<Simulator>> Simulator::create(Scene scene, const StartPose& start,
                                                             const SimConfig& config,
                                                             uint64_t noise_seed) {
  if (auto s = common::validate(config); !s.ok()) return s.error();
  render::CameraRig rig =
      config.camera_rig == "starling2" ? render::starling2_rig() : render::epee_rig();
  auto grid = eval::GroundTruthGrid::build(scene, start.position, config.coverage);
  if (!grid.ok()) return common::Error{"ground-truth grid: " + grid.error().message};
  std::unique_ptr<Simulator> sim(
      new Simulator(std::move(scene), config, std::move(rig), std::move(grid).value()));
  eval::ObservedVolumeConfig ov;
  ov.pixel_stride = config.coverage_pixel_stride;
  sim->observed_ = std::make_unique<eval::ObservedVolume>(sim->grid_, ov);
  render::RendererConfig rc;
  rc.threads = config.render_threads;
  rc.noise_sigma_m_at_1m = config.depth_noise_sigma_m_at_1m;
  rc.dropout_probability = config.depth_dropout_probability;
  if (auto problems = rc.validate(); !problems.empty()) {
    return common::Error{"renderer config: " + problems.front()};
  }
  sim->renderer_ = std::make_unique<render::Renderer>(triangle_scene(sim->scene_), rc);
  auto vehicle = VehicleModel::create(config.vehicle, sim->scene_);
  if (!vehicle.ok()) return common::Error{"vehicle: " + vehicle.error().message};
  sim->vehicle_ = std::make_unique<VehicleModel>(std::move(vehicle).value());
  sim->vehicle_->reset(epoch(), start.position, start.yaw);
  if (!sim->vehicle_->collisions().empty()) {
    return common::Error{"start pose collides with the scene"};
  }
  // The ground-truth coverage sees exactly what the depth camera sees.
  const auto& d = sim->rig_.depth;
  sim->depth_model_ = {d.width, d.height, d.fx, d.fy, d.cx, d.cy, d.min_range_m, d.max_range_m};
  sim->noise_seed_ = noise_seed;
  sim->start_time_ = epoch();
  return sim;
}

bool Simulator::timed_out() const {
  return (frame_.stamp - start_time_).seconds() >= config_.max_mission_s;
}

int32_t Simulator::collisions() const {
  return static_cast<int32_t>(vehicle_->collisions().size());
}

common::Status Simulator::command(const PolyTrajectory& trajectory) {
  return vehicle_->set_trajectory(trajectory);
}
common::Status Simulator::command(const Setpoint& setpoint) {
  return vehicle_->set_setpoint(setpoint);
}

const SimFrame& Simulator::step() {
  if (started_) {
    vehicle_->step(common::Duration::from_seconds(tick_s()));
    ++frame_.tick;
  }
  started_ = true;
  frame_.stamp =
      epoch() + common::Duration::from_seconds(static_cast<double>(frame_.tick) * tick_s());
  sense();
  return frame_;
}

void Simulator::sense() {
  const VehicleState& s = vehicle_->state();
  common::Odometry& o = frame_.odometry;
  o.stamp = frame_.stamp;
  o.frame_id = "world";
  o.child_frame_id = "body";
  o.T_world_body.position = s.position;
  o.T_world_body.orientation = s.orientation;
  o.linear_velocity_body = s.orientation.conjugate() * s.velocity;
  o.angular_velocity_body = s.angular_velocity_body_rad_s;
  trajectory_.push_back({frame_.stamp, s.position});

  const auto every = static_cast<uint64_t>(config_.camera_every_n_ticks);
  const auto offset = static_cast<uint64_t>(config_.color_offset_ticks);
  frame_.has_camera = frame_.tick % every == 0;
  frame_.has_color =
      frame_.tick >= offset && (frame_.tick - offset) % every == 0 &&
      ((frame_.tick - offset) / every) % static_cast<uint64_t>(config_.color_every_n_frames) == 0;
  if (!frame_.has_camera && !frame_.has_color) return;
  Eigen::Isometry3d T_world_body = Eigen::Isometry3d::Identity();
  T_world_body.linear() = s.orientation.toRotationMatrix();
  T_world_body.translation() = s.position;
  // A per-frame noise seed derived from the run seed and the tick: deterministic.
  const uint64_t seed = noise_seed_ * 1000003u + frame_.tick;
  if (frame_.has_color && frame_.has_camera) {
    frame_.images = renderer_->render_rig(rig_, T_world_body, seed);
  } else if (frame_.has_camera) {
    renderer_->render_depth(rig_.depth, T_world_body, seed, &frame_.images.depth);
  } else {  // an independent colour camera's own frame
    renderer_->render_color(rig_.color, T_world_body, &frame_.images.color);
    return;
  }
  const auto& depth = frame_.images.depth.depth_m;
  const auto* px = reinterpret_cast<const float*>(depth.data.data());
  // Tightly packed 32FC1 (step == width * 4), as the renderer produces.
  const auto status = observed_->add_depth_frame(
      T_world_body * rig_.depth.T_body_camera, depth_model_,
      std::span<const float>(px, static_cast<size_t>(depth.width) * depth.height));
  (void)status;  // the camera model is valid by construction
}

}  // namespace sage::sim
