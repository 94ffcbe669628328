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
target_link_libraries(graspd PRIVATE graspd_engine graspd_server)
