# The server (Boost.Beast/Asio, header-only in Boost 1.74) and the graspd binary.
find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
add_library(graspd_server STATIC
  server.cpp session_manager.cpp rest.cpp ws.cpp static_files.cpp safe_text.cpp http_request.cpp cli_support.cpp telemetry_export.cpp json_codec.cpp bench_rt.cpp)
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
