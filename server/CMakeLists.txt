# The server (Boost.Beast/Asio, header-only in Boost 1.74) and the graspd binary.
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
# The API specifications, built into the binary (served at /api/v1/openapi.yaml and asyncapi.yaml).
file(READ ${PROJECT_SOURCE_DIR}/api/openapi.yaml GRASPD_OPENAPI_YAML)
file(READ ${PROJECT_SOURCE_DIR}/api/asyncapi.yaml GRASPD_ASYNCAPI_YAML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/api/openapi.yaml ${PROJECT_SOURCE_DIR}/api/asyncapi.yaml)
configure_file(api_specs.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/api_specs.cpp @ONLY)
add_library(graspd_server STATIC
  server.cpp session_manager.cpp rest.cpp ws.cpp static_files.cpp safe_text.cpp http_request.cpp cli_support.cpp
  telemetry_export.cpp json_codec.cpp bench_rt.cpp recordings.cpp recordings_cli.cpp foxglove.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/api_specs.cpp)
target_include_directories(graspd_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(graspd_server PUBLIC graspd_engine Boost::boost Threads::Threads nlohmann_json::nlohmann_json spdlog::spdlog)
target_compile_definitions(graspd_server PUBLIC BOOST_BEAST_USE_STD_STRING_VIEW BOOST_ASIO_NO_DEPRECATED
  GRASPD_VERSION="${PROJECT_VERSION}")

add_executable(graspd main.cpp)
target_link_libraries(graspd PRIVATE graspd_engine graspd_server graspd_study_cli)

# graspd study (server/study*.cpp): child processes of `graspd run`, Slurm scripts, the report.
execute_process(COMMAND git -C ${PROJECT_SOURCE_DIR} describe --always --dirty OUTPUT_VARIABLE GRASPD_GIT_DESCRIBE
                OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
add_library(graspd_study_cli STATIC study.cpp study_slurm.cpp study_report.cpp)
target_include_directories(graspd_study_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(graspd_study_cli PUBLIC graspd_study nlohmann_json::nlohmann_json)
target_compile_definitions(graspd_study_cli PRIVATE
  GRASPD_STUDY_VERSION="${PROJECT_VERSION}+${GRASPD_GIT_DESCRIBE}")
