// sage-bench-render: renderer throughput on a 12-room synthetic box house.
//   sage-bench-render [--frames N] [--brute-frames K] [--out FILE.json] [--png-dir DIR]
// Renders N frames at 640x480 along a trajectory with 1 and 2 threads (depth, and colour +
// instance), and the brute-force reference on K frames (it is slow), then prints a table and
// optionally writes a BenchReport JSON.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "components/common/bench_report.h"
#include "sim/render/png_writer.h"
#include "sim/render/testing/reference_caster.h"
#include "sim/render/renderer.h"
#include "sim/render/synthetic_scenes.h"

namespace {

using sage::common::BenchReport;
using sage::common::BenchResult;
using sage::common::Better;
namespace render = sage::sim::render;
using Clock = std::chrono::steady_clock;

struct Args {
  int frames = 300;
  int brute_frames = 3;
  std::string out;
  std::string png_dir;
};

[[noreturn]] void usage(const char* argv0) {
  std::cerr << "usage: " << argv0
            << " [--frames N] [--brute-frames K] [--out FILE.json] [--png-dir DIR]\n";
  std::exit(2);
}

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) usage(argv[0]);
    const std::string value = argv[++i];
    try {
      if (flag == "--frames") {
        a.frames = std::stoi(value);
      } else if (flag == "--brute-frames") {
        a.brute_frames = std::stoi(value);
      } else if (flag == "--out") {
        a.out = value;
      } else if (flag == "--png-dir") {
        a.png_dir = value;
      } else {
        usage(argv[0]);
      }
    } catch (const std::exception&) {
      usage(argv[0]);
    }
  }
  if (a.frames < 1 || a.brute_frames < 0) usage(argv[0]);
  return a;
}

// Frames per second of fn(pose) over all poses (after one warm-up frame).
template <typename Fn>
double fps(const std::vector<Eigen::Isometry3d>& poses, int frames, const Fn& fn) {
  fn(poses.front());
  const auto t0 = Clock::now();
  for (int i = 0; i < frames; ++i) fn(poses[static_cast<std::size_t>(i) % poses.size()]);
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  return frames / s;
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = parse(argc, argv);
  const render::BoxHouse house = render::make_box_house(render::BoxHouseOptions{});
  const auto poses = render::house_trajectory(house, args.frames);
  const render::CameraRig rig = render::epee_rig();
  std::cout << "scene: 12-room box house, " << house.scene.num_triangles() << " triangles; "
            << args.frames << " frames 640x480 along the trajectory\n";

  BenchReport report("render");
  double depth_fps[3] = {0, 0, 0};
  double color_fps[3] = {0, 0, 0};
  for (const int threads : {1, 2}) {
    render::RendererConfig config;
    config.threads = threads;
    const auto t0 = Clock::now();
    const render::Renderer r(house.scene, config);
    const double build_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    render::DepthImages depth;
    render::ColorImages color;
    depth_fps[threads] = fps(poses, args.frames, [&](const Eigen::Isometry3d& T) {
      r.render_depth(rig.depth, T, 0, &depth);
    });
    color_fps[threads] = fps(poses, args.frames, [&](const Eigen::Isometry3d& T) {
      r.render_color(rig.color, T, &color);
    });
    if (threads == 2) {
      report.add({"scene_build_ms", build_ms, "ms", Better::kLower, std::nullopt, std::nullopt,
                  std::to_string(house.scene.num_triangles()) + " triangles, BVH high quality"});
    }
    if (!args.png_dir.empty() && threads == 2) {
      const auto& T = poses[poses.size() / 3];
      r.render_color(rig.color, T, &color);
      r.render_depth(rig.depth, T, 0, &depth);
      std::string err;
      if (!render::write_png_rgb(args.png_dir + "/render_rgb.png", color.rgb, &err) ||
          !render::write_png(args.png_dir + "/render_depth_mm.png", depth.depth_mm, &err) ||
          !render::write_png_rgb(args.png_dir + "/render_instance.png",
                                 render::colorize_instances(color.instance), &err)) {
        std::cerr << "png: " << err << "\n";
      }
    }
  }

  double brute_fps[3] = {0, 0, 0};
  if (args.brute_frames > 0) {
    for (const int threads : {1, 2}) {
      render::RendererConfig config;
      config.threads = threads;
      const render::ReferenceCaster ref(house.scene, config);
      // No warm-up for the slow path: each frame takes seconds.
      const auto t0 = Clock::now();
      for (int i = 0; i < args.brute_frames; ++i) {
        const auto& T = poses[(static_cast<std::size_t>(i) * poses.size()) /
                              static_cast<std::size_t>(args.brute_frames)];
        const auto d = ref.render_depth(rig.depth, T, 0);
        if (d.depth_mm.data.empty()) return 1;
      }
      brute_fps[threads] =
          args.brute_frames / std::chrono::duration<double>(Clock::now() - t0).count();
    }
  }
  const std::string brute_note =
      "brute force measured on " + std::to_string(args.brute_frames) + " frames";
  auto baseline = [&](int threads) -> std::optional<double> {
    if (brute_fps[threads] > 0) return brute_fps[threads];
    return std::nullopt;
  };
  const std::optional<std::string> bname =
      args.brute_frames > 0 ? std::optional<std::string>("brute_force") : std::nullopt;
  report.add({"depth_640x480_1thread", depth_fps[1], "frames/s", Better::kHigher, bname,
              baseline(1), "Embree rtcIntersect16; " + brute_note + ", 1 thread"});
  report.add({"depth_640x480_2threads", depth_fps[2], "frames/s", Better::kHigher, bname,
              baseline(2), "Embree rtcIntersect16; " + brute_note + ", 2 threads"});
  report.add({"rgb_instance_640x480_1thread", color_fps[1], "frames/s", Better::kHigher, bname,
              baseline(1), "rgb8 + 32SC1 per frame; baseline = brute-force depth"});
  report.add({"rgb_instance_640x480_2threads", color_fps[2], "frames/s", Better::kHigher, bname,
              baseline(2), "rgb8 + 32SC1 per frame; baseline = brute-force depth"});
  if (args.brute_frames > 0) {
    report.add({"brute_force_depth_640x480_2threads", brute_fps[2], "frames/s", Better::kHigher,
                std::nullopt, std::nullopt, "Moller-Trumbore over all triangles per pixel"});
  }
  report.print_table(std::cout);
  if (!args.out.empty()) {
    report.write_json(args.out);
    std::cout << "wrote " << args.out << "\n";
  }
  return 0;
}
