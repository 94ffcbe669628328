# The engine: no network code. One static library per part (folder); a part links only the
# parts below it, so each part and its tests build on their own.
function(graspd_engine_part name)
  cmake_parse_arguments(P "" "" "DEPS;PRIVATE_LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  if(NOT sources)
    message(STATUS "engine part '${name}' has no sources yet: skipped")
    return()
  endif()
  add_library(graspd_${name} STATIC ${sources})
  target_include_directories(graspd_${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(graspd_${name} PUBLIC Eigen3::Eigen ${P_DEPS} PRIVATE ${P_PRIVATE_LIBS})
endfunction()

# graspd-mesh-import reads mesh files with assimp in a child process (engine/geometry/mesh_import.hpp):
# assimp loops forever on some malformed files, and a crash there must not take the server along.
add_library(graspd_mesh_reader STATIC geometry/importer/mesh_reader.cpp)
target_include_directories(graspd_mesh_reader PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(graspd_mesh_reader PUBLIC Eigen3::Eigen PRIVATE PkgConfig::ASSIMP)
add_executable(graspd-mesh-import geometry/importer/main.cpp)
target_link_libraries(graspd-mesh-import PRIVATE graspd_mesh_reader)
# Atomic file writes (below every part that writes files other processes read).
graspd_engine_part(io)
graspd_engine_part(geometry DEPS graspd_mesh_reader graspd_io PRIVATE_LIBS ${QHULL_R} ${HACD_LIB})
add_dependencies(graspd_geometry graspd-mesh-import)
target_compile_definitions(graspd_geometry PRIVATE GRASPD_BUILD_MESH_IMPORTER="$<TARGET_FILE:graspd-mesh-import>"
  GRASPD_INSTALL_MESH_IMPORTER="${CMAKE_INSTALL_PREFIX}/lib/graspd/graspd-mesh-import")
target_include_directories(graspd_geometry PRIVATE ${QHULL_INCLUDE} ${HACD_INCLUDE})
graspd_engine_part(model DEPS graspd_geometry nlohmann_json::nlohmann_json PRIVATE_LIBS PkgConfig::URDFDOM)
target_compile_definitions(graspd_model PRIVATE GRASPD_DEFAULT_ASSET_DIR="${GRASPD_ASSET_DIR}")
graspd_engine_part(kinematics DEPS graspd_model)
graspd_engine_part(world DEPS graspd_kinematics PRIVATE_LIBS PkgConfig::ODE)
graspd_engine_part(grasp DEPS graspd_kinematics PRIVATE_LIBS ${QHULL_R})
target_include_directories(graspd_grasp PRIVATE ${QHULL_INCLUDE})
graspd_engine_part(control DEPS graspd_kinematics)
graspd_engine_part(sensors DEPS graspd_grasp)
# Drivers: the interface, the simulation driver and the plugin loader (Boost.DLL, header-only
# with std::filesystem; dlopen comes from libdl).
graspd_engine_part(driver DEPS graspd_world graspd_sensors graspd_control nlohmann_json::nlohmann_json
                   PRIVATE_LIBS ${CMAKE_DL_LIBS})
target_compile_definitions(graspd_driver PRIVATE BOOST_DLL_USE_STD_FS
  GRASPD_BUILD_PLUGIN_DIR="${GRASPD_PLUGIN_OUTPUT_DIR}"
  GRASPD_INSTALL_PLUGIN_DIR="${CMAKE_INSTALL_PREFIX}/lib/graspd/plugins")
graspd_engine_part(safety DEPS graspd_driver)
# The grasp controller of a physical session: phases, closing schedule, in-hand palm, grip force.
graspd_engine_part(controller DEPS graspd_grasp graspd_sensors)
graspd_engine_part(loop DEPS graspd_grasp graspd_control graspd_controller graspd_sensors graspd_world graspd_safety)
graspd_engine_part(scenario DEPS graspd_loop)
# Studies (grid expansion, shards, the results table): parameters only, and yaml-cpp for the files.
find_package(yaml-cpp REQUIRED)
graspd_engine_part(study DEPS graspd_model nlohmann_json::nlohmann_json PRIVATE_LIBS yaml-cpp)
# The loop's runner owns a thread. A reset to another scenario remakes the setup through the
# factory the setup carries (SessionSetup::remake), so the loop does not link the scenario part.
find_package(Threads REQUIRED)
target_link_libraries(graspd_loop PUBLIC Threads::Threads nlohmann_json::nlohmann_json)
# Recordings: the MCAP writer and reader (zstd-compressed chunks, Debian's libzstd) and a
# session's channels in it.
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
graspd_engine_part(recording DEPS graspd_loop nlohmann_json::nlohmann_json PRIVATE_LIBS PkgConfig::ZSTD)

# Everything, for the binaries.
add_library(graspd_engine INTERFACE)
target_link_libraries(graspd_engine INTERFACE graspd_scenario graspd_recording)
