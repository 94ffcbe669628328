cmake_minimum_required(VERSION 3.22)
project(graspd VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GRASPD_BUILD_TESTS "Build the tests" ON)
option(GRASPD_BUILD_BENCH "Build the benchmarks" ON)
option(GRASPD_WERROR "Treat warnings as errors" OFF)
option(GRASPD_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; scripts/fuzz.sh)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(GRASPD_WERROR)
  add_compile_options(-Werror)
endif()

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET assimp)
find_library(QHULL_R qhull_r REQUIRED)
find_path(QHULL_INCLUDE libqhull_r/libqhull_r.h REQUIRED)
# HACD (convex decomposition of non-convex meshes), from Debian's libbullet-extras-dev.
find_library(HACD_LIB HACD REQUIRED)
find_path(HACD_INCLUDE HACD/hacdHACD.h PATH_SUFFIXES bullet REQUIRED)

# Where the assets live, for the binaries run from the build tree.
set(GRASPD_ASSET_DIR "${CMAKE_CURRENT_SOURCE_DIR}/assets")

# Driver plugins (shared libraries) land here; graspd looks here by default (--plugin-dir adds more).
set(GRASPD_PLUGIN_OUTPUT_DIR "${CMAKE_BINARY_DIR}/plugins")

add_subdirectory(engine)
add_subdirectory(server)
add_subdirectory(plugins)

if(GRASPD_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(GRASPD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(GRASPD_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
