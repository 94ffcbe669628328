// A test plugin built for another interface version (it reports 999): the loader must refuse it.
#include <cstdint>

#include "engine/driver/plugin.hpp"

extern "C" __attribute__((visibility("default"))) std::uint32_t graspd_driver_interface_version() { return 999; }
extern "C" __attribute__((visibility("default"))) graspd::engine::Driver* graspd_driver_create() { return nullptr; }
extern "C" __attribute__((visibility("default"))) void graspd_driver_destroy(graspd::engine::Driver*) {}
