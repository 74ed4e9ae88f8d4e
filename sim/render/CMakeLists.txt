# Simulator renderer: Embree 3 ray casting of TriangleScenes into depth / RGB / instance images.
# Core library (no DDS). Needs: find_package(embree 3) and find_package(PNG) at the top level
# (found here if the top level did not).
if(NOT TARGET embree)
  find_package(embree 3 REQUIRED GLOBAL)
endif()
if(NOT TARGET PNG::PNG)
  find_package(PNG REQUIRED GLOBAL)
endif()

sage_library(NAME sage_sim_render CORE
  SOURCES
    camera.cc
    image.cc
    png_writer.cc
    render_config.cc
    render_kernels.cc
    renderer.cc
    triangle_scene.cc
  DEPS embree Eigen3::Eigen Threads::Threads PNG::PNG)

# Test oracles and fixtures (testing/): the brute-force reference caster; synthetic box scenes
# (the 12-room benchmark house, random box fields) for tests and benches.
sage_library(NAME sage_sim_render_testing CORE
  SOURCES synthetic_scenes.cc testing/reference_caster.cc
  DEPS sage_sim_render)

sage_test(NAME sim_render_test
  SOURCES
    camera_test.cc
    image_test.cc
    renderer_test.cc
    triangle_scene_test.cc
  DEPS sage_sim_render sage_sim_render_testing)

# ./sage bench render: bench/bench_render_main.cc.
sage_executable(NAME sim_render_microbench
  SOURCES render_bench.cc
  DEPS sage_sim_render sage_sim_render_testing benchmark::benchmark)
