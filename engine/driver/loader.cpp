// Loads driver plugins with Boost.DLL (header-only here: BOOST_DLL_USE_STD_FS makes it use
// std::filesystem instead of Boost.Filesystem, so only libdl is linked).
#include <dlfcn.h>

#include <boost/dll/shared_library.hpp>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "engine/driver/plugin.hpp"

namespace graspd::engine {
namespace fs = std::filesystem;

namespace {

bool is_plain_name(const std::string& s) {
  if (s.empty() || s.size() > 64) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  return true;
}

std::string dirs_text(const std::vector<std::string>& dirs) {
  if (dirs.empty()) return "(none configured)";
  std::string out;
  for (const auto& d : dirs) out += (out.empty() ? "" : ", ") + d;
  return out;
}

/// `p` (canonical) lies inside `dir` (canonical).
bool inside(const fs::path& p, const fs::path& dir) {
  auto pi = p.begin();
  for (auto di = dir.begin(); di != dir.end(); ++di, ++pi) {
    if (di->empty()) continue;  // a trailing separator
    if (pi == p.end() || *pi != *di) return false;
  }
  return pi != p.end();
}

}  // namespace

struct LoadedDriver::Impl {
  std::string name;
  fs::path path;
  boost::dll::shared_library library;
  Driver* driver = nullptr;
  void (*destroy)(Driver*) = nullptr;
  ~Impl() {
    if (driver && destroy) destroy(driver);  // inside the plugin, before the library goes
  }
};

LoadedDriver::LoadedDriver(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
LoadedDriver::~LoadedDriver() = default;
Driver& LoadedDriver::driver() { return *impl_->driver; }
const std::string& LoadedDriver::name() const { return impl_->name; }
const fs::path& LoadedDriver::path() const { return impl_->path; }

fs::path resolve_driver_plugin(const std::string& name_or_path, const std::vector<std::string>& plugin_dirs) {
  const std::string what = "driver plugin '" + name_or_path + "'";
  if (plugin_dirs.empty()) throw std::runtime_error(what + ": no plugin folder is configured (--plugin-dir)");
  std::vector<fs::path> dirs;
  for (const std::string& d : plugin_dirs) {
    std::error_code ec;
    const fs::path c = fs::canonical(d, ec);
    if (!ec && fs::is_directory(c, ec)) dirs.push_back(c);
  }
  if (dirs.empty()) throw std::runtime_error(what + ": none of the plugin folders exists: " + dirs_text(plugin_dirs));
  if (is_plain_name(name_or_path) && name_or_path.find(".so") == std::string::npos) {
    for (const fs::path& dir : dirs)
      for (const std::string& file : {"libgraspd_driver_" + name_or_path + ".so", name_or_path + ".so"}) {
        std::error_code ec;
        const fs::path candidate = fs::canonical(dir / file, ec);
        if (!ec && fs::is_regular_file(candidate, ec) && inside(candidate, dir)) return candidate;
      }
    throw std::runtime_error(what + ": not found (libgraspd_driver_" + name_or_path + ".so) in the plugin folders " +
                             dirs_text(plugin_dirs));
  }
  std::error_code ec;
  const fs::path candidate = fs::canonical(name_or_path, ec);
  if (ec) throw std::runtime_error(what + ": no such file (" + ec.message() + ")");
  if (!fs::is_regular_file(candidate, ec)) throw std::runtime_error(what + ": not a regular file");
  for (const fs::path& dir : dirs)
    if (inside(candidate, dir)) return candidate;
  throw std::runtime_error(what + ": " + candidate.string() + " is outside the plugin folders " + dirs_text(plugin_dirs) +
                           " (plugins load only from configured folders)");
}

std::unique_ptr<LoadedDriver> load_driver_plugin(const DriverSpec& spec, const DriverInfo& info) {
  const std::string what = "driver plugin '" + spec.name_or_path + "'";
  const fs::path path = resolve_driver_plugin(spec.name_or_path, spec.plugin_dirs);
  {
    const auto parsed = nlohmann::json::parse(spec.config_json, nullptr, false);
    if (parsed.is_discarded() || !parsed.is_object())
      throw std::runtime_error(what + ": its configuration is not a JSON object");
  }
  auto impl = std::make_unique<LoadedDriver::Impl>();
  impl->name = spec.name_or_path;
  impl->path = path;
  boost::dll::fs::error_code ec;
  // rtld_local: two plugins may define the same names; rtld_now: unresolved symbols fail here.
  impl->library.load(path, ec, boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
  if (ec) {
    const char* detail = ::dlerror();
    throw std::runtime_error(what + " (" + path.string() + "): cannot be loaded as a shared library: " +
                             (detail ? std::string(detail) : ec.message()));
  }
  for (const char* symbol : {kDriverVersionSymbol, kDriverCreateSymbol, kDriverDestroySymbol})
    if (!impl->library.has(symbol))
      throw std::runtime_error(what + " (" + path.string() + "): missing symbol " + symbol +
                               " (a driver plugin defines it with GRASPD_DRIVER_PLUGIN)");
  const std::uint32_t version = impl->library.get<std::uint32_t()>(kDriverVersionSymbol)();
  if (version != kDriverInterfaceVersion)
    throw std::runtime_error(what + " (" + path.string() + "): interface version " + std::to_string(version) +
                             ", this graspd needs version " + std::to_string(kDriverInterfaceVersion) +
                             " (rebuild the plugin against this graspd)");
  impl->destroy = impl->library.get<void(Driver*)>(kDriverDestroySymbol);
  impl->driver = impl->library.get<Driver*()>(kDriverCreateSymbol)();
  if (!impl->driver) throw std::runtime_error(what + ": " + kDriverCreateSymbol + " returned no driver");
  if (impl->driver->init(info, spec.config_json) != DriverResult::Ok)
    throw std::runtime_error(what + ": init failed: " + impl->driver->last_error());
  return std::make_unique<LoadedDriver>(std::move(impl));
}

std::shared_ptr<Driver> load_driver_shared(const DriverSpec& spec, const DriverInfo& info) {
  std::shared_ptr<LoadedDriver> loaded = load_driver_plugin(spec, info);
  Driver* driver = &loaded->driver();
  return std::shared_ptr<Driver>(std::move(loaded), driver);  // aliasing: owns the library and the instance
}

std::vector<std::string> default_plugin_dirs() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("GRASPD_PLUGIN_DIR"); env && *env) {
    std::string s = env;
    for (std::size_t start = 0; start <= s.size();) {
      const std::size_t end = std::min(s.find(':', start), s.size());
      if (end > start) dirs.push_back(s.substr(start, end - start));
      start = end + 1;
    }
    return dirs;
  }
#ifdef GRASPD_BUILD_PLUGIN_DIR
  dirs.emplace_back(GRASPD_BUILD_PLUGIN_DIR);
#endif
#ifdef GRASPD_INSTALL_PLUGIN_DIR
  dirs.emplace_back(GRASPD_INSTALL_PLUGIN_DIR);
#endif
  return dirs;
}

}  // namespace graspd::engine
