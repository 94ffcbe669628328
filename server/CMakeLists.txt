add_executable(graspd main.cpp)
target_link_libraries(graspd PRIVATE graspd_engine)
