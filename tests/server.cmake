# Server tests: node (tests/server/*.test.mjs) starts a real `graspd serve` on a free port and
# drives it with real clients (ws), validating against api/. Install their packages first:
#   npm ci --prefix tests/server   (scripts/test.sh does it)
find_program(GRASPD_NODE node)
if(GRASPD_NODE)
  add_test(NAME server_node
           COMMAND ${GRASPD_NODE} --test --test-concurrency=1 ${CMAKE_CURRENT_SOURCE_DIR}/server/)
  set_tests_properties(server_node PROPERTIES
    ENVIRONMENT "GRASPD_BIN=$<TARGET_FILE:graspd>;GRASPD_FAKE_ROBOT=$<TARGET_FILE:graspd-fake-robot>;GRASPD_PLUGIN_DIR_FOR_TESTS=${GRASPD_PLUGIN_OUTPUT_DIR};GRASPD_SCENE=${CMAKE_CURRENT_SOURCE_DIR}/server/data/scene.json;GRASPD_FIGURES=${CMAKE_BINARY_DIR}/server_figures.json"
    TIMEOUT 400 RUN_SERIAL TRUE)
else()
  message(WARNING "node not found: the server tests (tests/server) are not registered")
endif()

# The loop runner (engine/loop/runner.*): its own binary, since it replaces the global operator new.
add_executable(loop_runner_test ${CMAKE_CURRENT_SOURCE_DIR}/server/runner_test.cpp)
target_link_libraries(loop_runner_test PRIVATE graspd_engine GTest::gtest_main)
target_compile_definitions(loop_runner_test PRIVATE GRASPD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(loop_runner_test DISCOVERY_TIMEOUT 60)

# The capacity search of bench-rt (server/bench_rt.*), with stand-in runs.
add_executable(server_bench_rt_test ${CMAKE_CURRENT_SOURCE_DIR}/server/bench_rt_test.cpp)
target_link_libraries(server_bench_rt_test PRIVATE graspd_server GTest::gtest_main)
gtest_discover_tests(server_bench_rt_test DISCOVERY_TIMEOUT 60)

# The telemetry frame and the scene against the recording schema (server/json_codec).
add_executable(server_json_codec_test ${CMAKE_CURRENT_SOURCE_DIR}/server/json_codec_test.cpp)
target_link_libraries(server_json_codec_test PRIVATE graspd_server graspd_scenario GTest::gtest_main)
target_include_directories(server_json_codec_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(server_json_codec_test PRIVATE GRASPD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  GRASPD_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(server_json_codec_test DISCOVERY_TIMEOUT 60)
