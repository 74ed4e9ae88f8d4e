#include "sim/core/depth_tour.h"

#include <string>
#include <utility>

#include "sim/core/images.h"
#include "sim/core/scripted_tour.h"
#include "sim/core/simulator.h"
#include "sim/render/camera.h"
#include "sim/render/renderer.h"
#include "sim/scene/scene.h"

namespace sage::sim {

common::Result<DepthTour> render_depth_tour(const std::string& scene_spec,
                                            const DepthTourOptions& options) {
  if (options.frames < 1) return common::Error{"depth tour: frames must be >= 1"};
  auto scene = load_scene(scene_spec);
  if (!scene.ok()) return scene.error();
  auto start = seeded_start(scene.value(), options.seed, options.flight_height_m);
  if (!start.ok()) return start.error();
  TourConfig tour_cfg;
  tour_cfg.flight_height_m = options.flight_height_m;
  auto waypoints = plan_tour(scene.value(), start->position, options.seed, tour_cfg);
  if (!waypoints.ok()) return waypoints.error();
  const common::Time t0 = Simulator::epoch();
  const std::vector<PolyTrajectory> trajs =
      tour_trajectories(waypoints.value(), start->yaw, t0, 1, tour_cfg);
  if (trajs.empty()) return common::Error{"depth tour: the tour of " + scene_spec + " is empty"};

  DepthTour out;
  out.duration_s = (trajs.back().end_time() - t0).seconds();
  out.description = scene_spec + ", scripted tour (" +
                    std::to_string(static_cast<int>(out.duration_s + 0.5)) + " s), " +
                    std::to_string(options.frames) + " frames";
  const render::PinholeCamera cam = render::epee_camera();
  out.K = intrinsics(cam);
  out.task_box_min_m = scene->task_box.min;
  out.task_box_max_m = scene->task_box.max;
  render::RendererConfig rc;
  rc.threads = options.render_threads;
  const render::Renderer renderer(triangle_scene(scene.value()), rc);
  const int n = options.frames;
  for (int i = 0; i < n; ++i) {
    const common::Time t = t0 + common::Duration::from_seconds(out.duration_s * (i + 0.5) / n);
    const PolyTrajectory* traj = &trajs.back();
    for (const auto& tr : trajs) {
      if (t <= tr.end_time()) {
        traj = &tr;
        break;
      }
    }
    const Setpoint sp = traj->sample(t);
    DepthTourFrame f;
    f.stamp = t;
    f.T_world_body.linear() =
        Eigen::AngleAxisd(sp.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    f.T_world_body.translation() = sp.position;
    const render::DepthImages d = renderer.render_depth(cam, f.T_world_body, 0);
    f.depth = to_common_image(d.depth_m, common::Encoding::kDepth32FC1);
    f.T_world_camera = f.T_world_body * cam.T_body_camera;
    out.frames.push_back(std::move(f));
    if (options.progress) options.progress(i + 1, n);
  }
  return out;
}

}  // namespace sage::sim
