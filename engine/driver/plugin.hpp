// Driver plugins: shared libraries that export three C functions (no C++ name mangling, so the
// loader finds them by name), loaded with Boost.DLL from configured folders only.
//
//   std::uint32_t graspd_driver_interface_version();  // must equal kDriverInterfaceVersion
//   graspd::engine::Driver* graspd_driver_create();   // a new driver (nullptr on failure)
//   void graspd_driver_destroy(graspd::engine::Driver*);
//
// A plugin defines them with GRASPD_DRIVER_PLUGIN(ClassName). The object is created and
// destroyed inside the plugin (its allocator), and the library stays loaded while it lives.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "engine/driver/driver.hpp"

#define GRASPD_DRIVER_PLUGIN(DriverClass)                                                                  \
  extern "C" __attribute__((visibility("default"))) std::uint32_t graspd_driver_interface_version() {      \
    return ::graspd::engine::kDriverInterfaceVersion;                                                     \
  }                                                                                                        \
  extern "C" __attribute__((visibility("default"))) ::graspd::engine::Driver* graspd_driver_create() {     \
    try {                                                                                                  \
      return new DriverClass();                                                                            \
    } catch (...) {                                                                                        \
      return nullptr;                                                                                      \
    }                                                                                                      \
  }                                                                                                        \
  extern "C" __attribute__((visibility("default"))) void graspd_driver_destroy(::graspd::engine::Driver* d) { \
    delete d;                                                                                              \
  }

namespace graspd::engine {

inline constexpr const char* kDriverVersionSymbol = "graspd_driver_interface_version";
inline constexpr const char* kDriverCreateSymbol = "graspd_driver_create";
inline constexpr const char* kDriverDestroySymbol = "graspd_driver_destroy";

/// Where plugins may come from, and which one.
struct DriverSpec {
  std::string name_or_path;  ///< "sim" (built-in), a NAME (libgraspd_driver_NAME.so in a plugin dir) or a PATH
  std::string config_json = "{}";
  std::vector<std::string> plugin_dirs;  ///< the only folders a plugin is loaded from
};

/// The file a NAME or PATH resolves to: a NAME (letters, digits, '_', '-') is looked up as
/// libgraspd_driver_NAME.so, then NAME.so, in each plugin dir in order; a PATH (contains '/' or
/// ends in .so) must exist and resolve (symlinks and .. followed) inside one of the plugin dirs.
/// Throws std::runtime_error naming the plugin and the problem.
std::filesystem::path resolve_driver_plugin(const std::string& name_or_path, const std::vector<std::string>& plugin_dirs);

/// A loaded driver: the library and the instance it created (destroyed by the plugin, before
/// the library is unloaded).
class LoadedDriver {
 public:
  struct Impl;
  explicit LoadedDriver(std::unique_ptr<Impl> impl);
  ~LoadedDriver();
  LoadedDriver(const LoadedDriver&) = delete;
  LoadedDriver& operator=(const LoadedDriver&) = delete;
  Driver& driver();
  const std::string& name() const;                ///< as asked for
  const std::filesystem::path& path() const;      ///< the file loaded

 private:
  std::unique_ptr<Impl> impl_;
};

/// Resolves, loads, checks the interface version, creates the driver and calls its init with
/// `info` and the configuration. Every failure (not found, outside the plugin dirs, not a shared
/// library, a missing symbol, a version mismatch, create returning null, init failing, bad
/// configuration JSON) is a std::runtime_error whose message names the plugin and the problem.
std::unique_ptr<LoadedDriver> load_driver_plugin(const DriverSpec& spec, const DriverInfo& info);

/// load_driver_plugin as a shared Driver that keeps its library loaded while it lives.
std::shared_ptr<Driver> load_driver_shared(const DriverSpec& spec, const DriverInfo& info);

/// The default plugin folders: $GRASPD_PLUGIN_DIR (':'-separated) if set, else the build's
/// plugin folder and <prefix>/lib/graspd/plugins.
std::vector<std::string> default_plugin_dirs();

}  // namespace graspd::engine
