# The udp driver plugin (plain POSIX sockets: one non-blocking datagram socket needs nothing
# more) and graspd-fake-robot, the controller side for tests and trying without a robot.
add_library(graspd_driver_udp MODULE udp_driver.cpp)
target_include_directories(graspd_driver_udp PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(graspd_driver_udp PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json)
set_target_properties(graspd_driver_udp PROPERTIES PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY ${GRASPD_PLUGIN_OUTPUT_DIR}
  CXX_VISIBILITY_PRESET hidden)

add_executable(graspd-fake-robot fake_robot.cpp)
target_include_directories(graspd-fake-robot PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(graspd-fake-robot PRIVATE graspd_model)
