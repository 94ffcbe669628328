// A test plugin without graspd_driver_create: the loader must name the missing symbol.
#include <cstdint>

#include "engine/driver/plugin.hpp"

extern "C" __attribute__((visibility("default"))) std::uint32_t graspd_driver_interface_version() {
  return graspd::engine::kDriverInterfaceVersion;
}
extern "C" __attribute__((visibility("default"))) void graspd_driver_destroy(graspd::engine::Driver*) {}
