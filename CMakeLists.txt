# SAGE — language-conditioned drone exploration. One superbuild for every component.
cmake_minimum_required(VERSION 3.25)
project(sage VERSION 0.1.0 DESCRIPTION "Semantic-Aware Guided Exploration" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(SAGE_WERROR "Treat warnings in project code as errors" ON)
option(SAGE_SANITIZE "Build with AddressSanitizer + LeakSanitizer + UBSan" OFF)
option(SAGE_BUILD_SIM "Build the simulator (needs Embree)" ON)
# The drone's binaries only (sage-voxl-bridge, sage-explorer, sage-mission, sage-topic): no
# LibTorch, no tests or benchmarks. What the aarch64 cross-build uses (./sage build --target
# aarch64, cmake/toolchains/aarch64-linux-gnu.cmake).
option(SAGE_DRONE_ONLY "Configure for the drone binaries only (cross-build)" OFF)

set(SAGE_ROOT_DIR "${PROJECT_SOURCE_DIR}")
list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(SageHelpers)

find_package(CycloneDDS REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(octomap REQUIRED)
find_package(Ceres REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter)
if(SAGE_DRONE_ONLY)
  # Targets that need these still configure (and are never built): empty stand-ins.
  foreach(t GTest::gtest GTest::gtest_main benchmark::benchmark)
    add_library(${t} INTERFACE IMPORTED)
  endforeach()
  set(SAGE_BUILD_SIM OFF)
else()
  find_package(GTest REQUIRED)
  find_package(benchmark REQUIRED)
  # LibTorch (Debian libtorch-dev) for the CLIP server. Found here, not in components/clip:
  # its imported targets are directory-scoped and every linking directory must see them.
  find_package(Torch REQUIRED)
endif()

enable_testing()
include(GoogleTest)

# Data nobody on the team wrote lives beside the repository (never copied in).
set(SAGE_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Reference data (TSPLIB, ProcTHOR, CLIP vocab); tests skip when absent")

# Python with python3-torch: generates the CLIP tests' seeded random models into
# build/clip-models (never committed) and runs the CLIP benchmark's PyTorch baseline.
set(SAGE_TORCH_PYTHON /usr/bin/python3 CACHE FILEPATH
    "Python with python3-torch and numpy (CLIP test models, PyTorch baseline)")
set(SAGE_CLIP_DEFS
  SAGE_TORCH_PYTHON="${SAGE_TORCH_PYTHON}"
  SAGE_CLIP_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools/clip"
  SAGE_CLIP_MODEL_DIR="${PROJECT_BINARY_DIR}/clip-models")

add_subdirectory(idl)
add_subdirectory(components)
add_subdirectory(platform/voxl)       # VOXL 2 adapter ([7/7]) core: MPA pipes and packets, bridge logic, fake VOXL
add_subdirectory(platform/voxl_node)  # sage-voxl-bridge: its DDS adapter
if(SAGE_BUILD_SIM)
  add_subdirectory(sim)
endif()
add_subdirectory(bench)  # benches of the core on the simulator's workloads
add_subdirectory(tests)
add_subdirectory(deploy/security)  # DDS Security credentials + the secure-pair test

include(SageInstall)  # install rules + CPack DEB per host role; after every target exists
add_test(NAME deploy_packages
  COMMAND bash ${PROJECT_SOURCE_DIR}/deploy/test_deploy.sh ${PROJECT_BINARY_DIR})
set_tests_properties(deploy_packages PROPERTIES LABELS "deploy" TIMEOUT 300)
