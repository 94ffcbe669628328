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
