file(GLOB GRASPD_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
if(GRASPD_BENCH_SOURCES)
  add_executable(graspd_bench ${GRASPD_BENCH_SOURCES})
  # graspd_server for the telemetry frame (server/json_codec).
  target_link_libraries(graspd_bench PRIVATE graspd_engine graspd_world graspd_sensors graspd_server
                        benchmark::benchmark benchmark::benchmark_main)
endif()
