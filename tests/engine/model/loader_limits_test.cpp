// The loaders' bounds (issue 16): every file read is size-limited (a device such as /dev/zero
// answers at once), a URDF with a loop or an absurd number of links is refused with a message,
// never a hang, a crash or unbounded memory.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "engine/model/loader.hpp"
#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

namespace fs = std::filesystem;

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("graspd-limits-" + std::to_string(::getpid()) + "-" +
                                               ::testing::UnitTest::GetInstance()->current_test_info()->name());
  TempDir() { fs::create_directories(path); }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  fs::path write(const std::string& name, const std::string& text) const {
    std::ofstream(path / name) << text;
    return path / name;
  }
};

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "no error";
}

/// Runs f, expecting an error mentioning `needle` within `max_s` (a shared machine is slow).
template <class F>
void expect_quick_error(F&& f, const std::string& needle, double max_s = 2.0) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string e = error_of(f);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_NE(e.find(needle), std::string::npos) << e;
  EXPECT_LT(s, max_s) << e;
}

const char* kJoint = R"(<joint name="%s" type="%s"><parent link="%s"/><child link="%s"/><axis xyz="0 0 1"/>
  <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
)";

std::string joint(const std::string& name, const std::string& type, const std::string& parent, const std::string& child) {
  char text[512];
  std::snprintf(text, sizeof text, kJoint, name.c_str(), type.c_str(), parent.c_str(), child.c_str());
  return text;
}

TEST(LoaderLimits, ReadTextFileRefusesMoreThanTheLimitAndDevZeroAnswersAtOnce) {
  TempDir dir;
  const auto small = dir.write("small.txt", "hello");
  EXPECT_EQ(read_text_file(small.string(), 5), "hello");
  expect_quick_error([&] { read_text_file(small.string(), 4); }, "larger than the limit of 4 bytes");
  expect_quick_error([&] { read_text_file("/dev/zero", 1 << 20); }, "/dev/zero: is a device, not a file");
  expect_quick_error([&] { read_text_file((dir.path / "absent").string(), 10); }, "cannot open");
}

TEST(LoaderLimits, ConfigHandAndObjectsOfDevZeroAreRefusedAtOnce) {
  expect_quick_error([] { load_model("/dev/zero"); }, "/dev/zero: is a device, not a file");
  TempDir big_dir;
  const auto big = big_dir.write("big.json", std::string(2048, ' ') + "{}");
  LoadLimits small;
  small.max_file_bytes = 1024;
  expect_quick_error([&] { load_model(big.string(), small); }, "big.json: larger than the limit of 1024 bytes");
  TempDir dir;
  const auto scene = dir.write("scene.json", R"({"hand": "/dev/zero", "objects": "objects.json"})");
  expect_quick_error([&] { load_model(scene.string()); }, "/dev/zero: is a device");
  const auto hand_path = test::source_path("assets/robots/graspd_hand.json");
  const auto scene2 = dir.write("scene2.json", R"({"hand": ")" + hand_path + R"(", "objects": "/dev/zero"})");
  expect_quick_error([&] { load_model(scene2.string()); }, "/dev/zero: is a device");
  // A configurable limit: the default scene is larger than 1 KiB.
  LoadLimits tiny;
  tiny.max_file_bytes = 64;
  expect_quick_error([&] { load_model(test::default_config(), tiny); }, "larger than the limit of 64 bytes");
}

TEST(LoaderLimits, MeshOfDevZeroOrTooLargeIsRefused) {
  std::vector<std::string> warnings;
  expect_quick_error([&] { object_from_mesh("/dev/zero", 0.1, 1.0, warnings); }, "not a regular file");
  LoadLimits tiny;
  tiny.max_file_bytes = 16;
  expect_quick_error([&] { object_from_mesh(test::data_path("meshes/cube.obj"), 0.1, 1.0, warnings, tiny); },
                     "larger than the limit of 16 bytes");
}

TEST(LoaderLimits, UrdfWithALoopIsRefusedNamingTheLink) {
  TempDir dir;
  // A fixed joint from the palm back to an arm link.
  const std::string xml = "<robot name=\"loop\"><link name=\"base\"/><link name=\"arm\"/><link name=\"palm\"/>" +
                          joint("j1", "revolute", "base", "arm") + joint("j2", "revolute", "arm", "palm") +
                          joint("back", "fixed", "palm", "arm") + "</robot>";
  const auto path = dir.write("loop.urdf", xml);
  expect_quick_error([&] { load_urdf(path.string()); }, "link 'arm' is the child of two joints");
  // Found by fuzz_urdf: refused before urdfdom builds the tree, whose loop of shared pointers leaked.
  const auto leak = test::source_path("tests/fuzz/urdf/loop.urdf");
  expect_quick_error([&] { load_urdf(leak); }, "is the child of two joints");
  const std::string self = "<robot name=\"self\"><link name=\"base\"/><link name=\"a\"/>" + joint("j1", "revolute", "base", "a") +
                           joint("j2", "fixed", "a", "a") + "</robot>";
  const auto self_path = dir.write("self.urdf", self);
  const std::string e = error_of([&] { load_urdf(self_path.string()); });
  EXPECT_TRUE(e.find("two joints") != std::string::npos || e.find("to itself") != std::string::npos ||
              e.find("malformed") != std::string::npos) << e;
}

TEST(LoaderLimits, A200000LinkChainIsRefusedWithoutRecursion) {
  TempDir dir;
  std::ostringstream xml;
  xml << "<robot name=\"chain\">\n";
  constexpr int kLinks = 200000;
  for (int i = 0; i < kLinks; ++i) xml << "<link name=\"l" << i << "\"/>\n";
  for (int i = 1; i < kLinks; ++i)
    xml << "<joint name=\"j" << i << "\" type=\"fixed\"><parent link=\"l" << i - 1 << "\"/><child link=\"l" << i << "\"/></joint>\n";
  xml << "</robot>\n";
  const auto path = dir.write("chain.urdf", xml.str());
  expect_quick_error([&] { load_urdf(path.string()); }, "200000 links, more than the limit of 1000", 20.0);
  // Within the limit a long chain loads (breadth first, no recursion in load_urdf).
  std::ostringstream ok;
  ok << "<robot name=\"chain\">\n";
  for (int i = 0; i < 500; ++i) ok << "<link name=\"l" << i << "\"/>\n";
  for (int i = 1; i < 500; ++i)
    ok << "<joint name=\"j" << i << "\" type=\"fixed\"><parent link=\"l" << i - 1 << "\"/><child link=\"l" << i << "\"/></joint>\n";
  ok << "</robot>\n";
  const auto ok_path = dir.write("chain500.urdf", ok.str());
  EXPECT_EQ(load_urdf(ok_path.string()).links.size(), 500u);
}

}  // namespace
}  // namespace graspd::engine
