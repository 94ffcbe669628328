# One test binary per engine part, mirroring engine/<part>/ as tests/engine/<part>/; each links
# only its own part (and what that part depends on).
include(GoogleTest)
file(GLOB GRASPD_TEST_PARTS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/engine/*)
foreach(part_dir ${GRASPD_TEST_PARTS})
  if(IS_DIRECTORY ${part_dir})
    get_filename_component(part ${part_dir} NAME)
    file(GLOB part_sources CONFIGURE_DEPENDS ${part_dir}/*_test.cpp)
    if(part_sources)
      if(TARGET graspd_${part})
        set(part_lib graspd_${part})
      else()
        set(part_lib graspd_engine)
      endif()
      add_executable(engine_${part}_test ${part_sources})
      target_link_libraries(engine_${part}_test PRIVATE ${part_lib} GTest::gtest_main)
      target_include_directories(engine_${part}_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
      target_compile_definitions(engine_${part}_test PRIVATE
        GRASPD_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
        GRASPD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
      gtest_discover_tests(engine_${part}_test DISCOVERY_TIMEOUT 60)
    endif()
  endif()
endforeach()
# The loop's tests build their sessions with the scenario part (the part above the loop).
# The recording tests record scenario runs (make_setup, run_to_end).
if(TARGET engine_recording_test)
  target_link_libraries(engine_recording_test PRIVATE graspd_scenario)
endif()
if(TARGET engine_loop_test)
  target_link_libraries(engine_loop_test PRIVATE graspd_scenario)
endif()
include(${CMAKE_CURRENT_SOURCE_DIR}/server.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/recording.cmake)

# Test driver plugins (tests/engine/driver/plugins): a good one and two broken ones, in a folder
# of their own that the driver tests configure as their plugin folder.
set(GRASPD_TEST_PLUGIN_DIR ${CMAKE_BINARY_DIR}/test-plugins)
foreach(plugin echo wrong_version missing_symbol)
  add_library(graspd_driver_test_${plugin} MODULE ${CMAKE_CURRENT_SOURCE_DIR}/engine/driver/plugins/${plugin}_plugin.cpp)
  target_include_directories(graspd_driver_test_${plugin} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(graspd_driver_test_${plugin} PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json)
  set_target_properties(graspd_driver_test_${plugin} PROPERTIES PREFIX "lib" OUTPUT_NAME graspd_driver_test_${plugin}
    LIBRARY_OUTPUT_DIRECTORY ${GRASPD_TEST_PLUGIN_DIR})
endforeach()
if(TARGET engine_driver_test)
  add_dependencies(engine_driver_test graspd_driver_test_echo graspd_driver_test_wrong_version graspd_driver_test_missing_symbol)
  target_compile_definitions(engine_driver_test PRIVATE GRASPD_TEST_PLUGIN_DIR="${GRASPD_TEST_PLUGIN_DIR}")
endif()

# The udp driver against a real graspd-fake-robot process on loopback (tests/driver).
add_executable(udp_driver_test ${CMAKE_CURRENT_SOURCE_DIR}/driver/udp_driver_test.cpp)
target_link_libraries(udp_driver_test PRIVATE graspd_engine GTest::gtest_main)
target_compile_definitions(udp_driver_test PRIVATE GRASPD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  GRASPD_PLUGIN_DIR="${GRASPD_PLUGIN_OUTPUT_DIR}" GRASPD_FAKE_ROBOT="$<TARGET_FILE:graspd-fake-robot>")
add_dependencies(udp_driver_test graspd_driver_udp graspd-fake-robot)
gtest_discover_tests(udp_driver_test DISCOVERY_TIMEOUT 60 PROPERTIES RUN_SERIAL TRUE)
include(${CMAKE_CURRENT_SOURCE_DIR}/study/study.cmake)

# The fuzz targets (tests/fuzz) replayed over their corpus and regressions with the normal compiler.
add_executable(fuzz_replay_test
  ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_replay_test.cpp ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_support.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/command_parser_fuzz.cpp ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/http_request_fuzz.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/urdf_fuzz.cpp ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/hand_json_fuzz.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/mesh_fuzz.cpp ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/mesh_geometry_fuzz.cpp)
target_include_directories(fuzz_replay_test PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(fuzz_replay_test PRIVATE graspd_server PkgConfig::URDFDOM GTest::gtest_main)
target_compile_definitions(fuzz_replay_test PRIVATE GRASPD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  GRASPD_FUZZ_SCENE="${PROJECT_SOURCE_DIR}/tests/server/data/scene.json")
gtest_discover_tests(fuzz_replay_test DISCOVERY_TIMEOUT 60)

# Short functions: none in engine/ or server/ longer than 80 lines (scripts/check_function_size.py,
# a brace matcher that first checks itself on samples; about a second).
find_program(GRASPD_STYLE_PYTHON python3)
if(GRASPD_STYLE_PYTHON)
  add_test(NAME function_size
           COMMAND ${GRASPD_STYLE_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/check_function_size.py --max=80 --self-test
                   ${PROJECT_SOURCE_DIR}/engine ${PROJECT_SOURCE_DIR}/server)
  set_tests_properties(function_size PROPERTIES TIMEOUT 60)
endif()
