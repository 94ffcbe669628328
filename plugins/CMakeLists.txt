# Driver plugins: shared libraries graspd loads with --driver NAME (see engine/driver/plugin.hpp).
add_subdirectory(udp)
