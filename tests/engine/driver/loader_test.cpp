#include <dlfcn.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "engine/driver/plugin.hpp"

namespace graspd::engine {
namespace {

namespace fs = std::filesystem;

DriverInfo two_joints() {
  DriverInfo info;
  info.joint_names = {"a", "b"};
  info.pad_names = {"p"};
  return info;
}

DriverSpec spec(const std::string& name, const std::string& config = "{}") {
  DriverSpec s;
  s.name_or_path = name;
  s.config_json = config;
  s.plugin_dirs = {GRASPD_TEST_PLUGIN_DIR};
  return s;
}

std::string load_error(const DriverSpec& s) {
  try {
    load_driver_plugin(s, two_joints());
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

bool library_is_loaded(const fs::path& path) {
  void* h = ::dlopen(path.c_str(), RTLD_NOW | RTLD_NOLOAD);
  if (h) ::dlclose(h);
  return h != nullptr;
}

TEST(DriverLoader, LoadsAPluginByNameRunsItsLifeCycleAndUnloadsIt) {
  fs::path path;
  {
    auto loaded = load_driver_plugin(spec("test_echo"), two_joints());
    path = loaded->path();
    EXPECT_EQ(path.filename(), "libgraspd_driver_test_echo.so");
    EXPECT_TRUE(library_is_loaded(path));
    Driver& d = loaded->driver();
    EXPECT_FALSE(d.simulated());
    ASSERT_EQ(d.configure(), DriverResult::Ok);
    ASSERT_EQ(d.activate(), DriverResult::Ok);
    DriverInfo info = two_joints();
    DriverState st;
    DriverCommand cmd;
    resize_driver_state(info, st);
    resize_driver_command(info, cmd);
    cmd.position_rad << 0.25, -0.5;
    ASSERT_EQ(d.write(1.0, cmd), DriverResult::Ok);
    ASSERT_EQ(d.read(1.001, st), DriverResult::Ok);
    EXPECT_EQ(st.sequence, 1u);
    EXPECT_DOUBLE_EQ(st.joint_position_rad[0], 0.25);
    EXPECT_DOUBLE_EQ(st.joint_position_rad[1], -0.5);
    EXPECT_EQ(d.deactivate(), DriverResult::Ok);
    EXPECT_EQ(d.cleanup(), DriverResult::Ok);
  }
  EXPECT_FALSE(library_is_loaded(path)) << "the library stays loaded after its driver was destroyed";
}

TEST(DriverLoader, LoadsByAPathInsideThePluginFolder) {
  const auto loaded = load_driver_plugin(spec(std::string(GRASPD_TEST_PLUGIN_DIR) + "/libgraspd_driver_test_echo.so"),
                                         two_joints());
  EXPECT_EQ(loaded->path().filename(), "libgraspd_driver_test_echo.so");
}

TEST(DriverLoader, AWrongInterfaceVersionIsAClearError) {
  const std::string e = load_error(spec("test_wrong_version"));
  EXPECT_NE(e.find("driver plugin 'test_wrong_version'"), std::string::npos) << e;
  EXPECT_NE(e.find("interface version 999"), std::string::npos) << e;
  EXPECT_NE(e.find("needs version " + std::to_string(kDriverInterfaceVersion)), std::string::npos) << e;
}

TEST(DriverLoader, AMissingSymbolIsAClearError) {
  const std::string e = load_error(spec("test_missing_symbol"));
  EXPECT_NE(e.find("driver plugin 'test_missing_symbol'"), std::string::npos) << e;
  EXPECT_NE(e.find("missing symbol graspd_driver_create"), std::string::npos) << e;
}

TEST(DriverLoader, AFailingInitIsAClearErrorWithThePluginsMessage) {
  const std::string e = load_error(spec("test_echo", R"({"fail_init": true})"));
  EXPECT_NE(e.find("driver plugin 'test_echo': init failed: init refused by its configuration"), std::string::npos) << e;
}

TEST(DriverLoader, BadConfigurationJsonIsAClearError) {
  const std::string e = load_error(spec("test_echo", "{not json"));
  EXPECT_NE(e.find("configuration is not a JSON object"), std::string::npos) << e;
}

TEST(DriverLoader, LoadsOnlyFromTheConfiguredFolders) {
  // A name that is not there.
  std::string e = load_error(spec("nope"));
  EXPECT_NE(e.find("not found"), std::string::npos) << e;
  // .. out of the folder, to a real plugin elsewhere.
  const fs::path outside = fs::temp_directory_path() / "graspd_loader_test";
  fs::create_directories(outside);
  fs::copy_file(fs::path(GRASPD_TEST_PLUGIN_DIR) / "libgraspd_driver_test_echo.so", outside / "libgraspd_driver_x.so",
                fs::copy_options::overwrite_existing);
  e = load_error(spec(std::string(GRASPD_TEST_PLUGIN_DIR) + "/../../../../../../../" + (outside / "libgraspd_driver_x.so").string()));
  EXPECT_NE(e.find("outside the plugin folders"), std::string::npos) << e;
  e = load_error(spec((outside / "libgraspd_driver_x.so").string()));
  EXPECT_NE(e.find("outside the plugin folders"), std::string::npos) << e;
  // A symlink in the folder pointing out of it.
  const fs::path link = fs::path(GRASPD_TEST_PLUGIN_DIR) / "libgraspd_driver_escape.so";
  fs::remove(link);
  fs::create_symlink(outside / "libgraspd_driver_x.so", link);
  e = load_error(spec("escape"));
  EXPECT_NE(e.find("not found"), std::string::npos) << e;
  fs::remove(link);
  // No folder configured.
  DriverSpec none = spec("test_echo");
  none.plugin_dirs.clear();
  e = load_error(none);
  EXPECT_NE(e.find("no plugin folder is configured"), std::string::npos) << e;
  // Names with path characters are paths, and must resolve.
  e = load_error(spec("../test_echo"));
  EXPECT_NE(e.find("no such file"), std::string::npos) << e;
}

TEST(DriverLoader, AFileThatIsNotASharedLibraryIsAClearError) {
  const fs::path bogus = fs::path(GRASPD_TEST_PLUGIN_DIR) / "libgraspd_driver_bogus.so";
  std::ofstream(bogus) << "not an ELF file\n";
  const std::string e = load_error(spec("bogus"));
  fs::remove(bogus);
  EXPECT_NE(e.find("cannot be loaded as a shared library"), std::string::npos) << e;
}

}  // namespace
}  // namespace graspd::engine
