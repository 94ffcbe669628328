// Replays every input kept in tests/fuzz/<target>/ (the seed corpus and the regressions: inputs
// that once crashed or hung a target) through the fuzz targets, in the normal build and ctest.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <iterator>
#include <vector>

#include "tests/fuzz/fuzz_target.hpp"

int fuzz_command_parser(const std::uint8_t* data, std::size_t size);
int fuzz_http_request(const std::uint8_t* data, std::size_t size);
int fuzz_urdf(const std::uint8_t* data, std::size_t size);
int fuzz_hand_json(const std::uint8_t* data, std::size_t size);
int fuzz_mesh(const std::uint8_t* data, std::size_t size);
int fuzz_mesh_geometry(const std::uint8_t* data, std::size_t size);

namespace {

namespace fs = std::filesystem;

std::size_t replay(const std::string& target, int (*fn)(const std::uint8_t*, std::size_t)) {
  const fs::path dir = fs::path(GRASPD_SOURCE_DIR) / "tests/fuzz" / target;
  std::size_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::ifstream in(e.path(), std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_EQ(fn(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()), 0) << e.path();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_LT(s, 5.0) << e.path() << " took " << s << " s";
    ++n;
  }
  return n;
}

TEST(FuzzReplay, CommandParser) { EXPECT_GT(replay("command_parser", fuzz_command_parser), 5u); }
TEST(FuzzReplay, HttpRequest) { EXPECT_GT(replay("http_request", fuzz_http_request), 5u); }
TEST(FuzzReplay, Urdf) { EXPECT_GT(replay("urdf", fuzz_urdf), 2u); }
TEST(FuzzReplay, HandJson) { EXPECT_GT(replay("hand_json", fuzz_hand_json), 2u); }
TEST(FuzzReplay, Mesh) { EXPECT_GT(replay("mesh", fuzz_mesh), 2u); }
TEST(FuzzReplay, MeshGeometry) { EXPECT_GT(replay("mesh_geometry", fuzz_mesh_geometry), 2u); }

}  // namespace
