# libFuzzer targets (clang only; scripts/fuzz.sh configures a build with -DGRASPD_FUZZ=ON and the
# sanitizers). The same sources are replayed over their corpus by fuzz_replay_test in the
# normal build (tests/CMakeLists.txt).
set(GRASPD_FUZZ_TARGETS command_parser http_request urdf hand_json mesh mesh_geometry)
foreach(target ${GRASPD_FUZZ_TARGETS})
  add_executable(fuzz_${target} ${CMAKE_CURRENT_SOURCE_DIR}/${target}_fuzz.cpp ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_support.cpp)
  target_include_directories(fuzz_${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(fuzz_${target} PRIVATE GRASPD_LIBFUZZER
    GRASPD_FUZZ_SCENE="${PROJECT_SOURCE_DIR}/tests/server/data/scene.json" GRASPD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  if(target STREQUAL "command_parser" OR target STREQUAL "http_request")
    target_link_libraries(fuzz_${target} PRIVATE graspd_server)
  else()
    target_link_libraries(fuzz_${target} PRIVATE graspd_model PkgConfig::URDFDOM)
  endif()
endforeach()
