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

# The report class lives in components/common; link sage_common when it exists, otherwise
# compile its one source file here (same code, no duplication in the tree).
if(TARGET sage_common)
  set(SAGE_SIM_RENDER_BENCH_REPORT_DEPS sage_common)
  set(SAGE_SIM_RENDER_BENCH_REPORT_SRCS)
else()
  set(SAGE_SIM_RENDER_BENCH_REPORT_DEPS nlohmann_json::nlohmann_json)
  set(SAGE_SIM_RENDER_BENCH_REPORT_SRCS ${SAGE_ROOT_DIR}/components/common/bench_report.cc)
endif()

sage_executable(NAME sage-bench-render
  SOURCES bench_render_main.cc ${SAGE_SIM_RENDER_BENCH_REPORT_SRCS}
  DEPS sage_sim_render sage_sim_render_testing ${SAGE_SIM_RENDER_BENCH_REPORT_DEPS})

sage_executable(NAME sim_render_microbench
  SOURCES render_bench.cc
  DEPS sage_sim_render sage_sim_render_testing benchmark::benchmark)
