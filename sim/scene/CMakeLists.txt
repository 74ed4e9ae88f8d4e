# Simulator scene model: ProcTHOR loader, procedural/built-in houses, category table.
sage_library(NAME sage_sim_scene CORE
  SOURCES
    categories.cc
    furniture.cc
    geometry.cc
    mesh_loader.cc
    procedural.cc
    procthor.cc
    scene.cc
  DEPS sage_common Eigen3::Eigen nlohmann_json::nlohmann_json yaml-cpp spdlog::spdlog)
# Mesh scenes (mesh:<file>): Debian libassimp-dev, CMake config package assimp::assimp.
find_package(assimp REQUIRED CONFIG)
target_link_libraries(sage_sim_scene PRIVATE assimp::assimp)
# Data files (sim/data/categories.yaml); overridable at run time by env SAGE_SIM_DATA_DIR.
target_compile_definitions(sage_sim_scene PRIVATE
  SAGE_SIM_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../data")

sage_test(NAME sim_scene_test
  SOURCES
    categories_test.cc
    geometry_test.cc
    mesh_loader_test.cc
    procedural_test.cc
    procthor_test.cc
    scene_test.cc
  DEPS sage_sim_scene)
