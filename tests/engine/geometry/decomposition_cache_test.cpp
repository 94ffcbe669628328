// The decomposition cache (engine/geometry/decomposition_cache.hpp): what it keeps is read back,
// bit for bit the decomposition it saves; a damaged file is computed again; the folder stays
// bounded; GRASPD_CACHE_DIR=off turns it off.
#include "engine/geometry/decomposition_cache.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <fstream>

#include "engine/geometry/shape.hpp"
#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

namespace fs = std::filesystem;

/// A fresh cache folder for one test, set as GRASPD_CACHE_DIR while it lives.
struct CacheFolder {
  fs::path dir;
  CacheFolder() {
    dir = fs::temp_directory_path() / ("graspd-cache-test-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
                                       "-" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    setenv("GRASPD_CACHE_DIR", dir.c_str(), 1);
  }
  ~CacheFolder() {
    unsetenv("GRASPD_CACHE_DIR");
    fs::remove_all(dir);
  }
  int files() const {
    int n = 0;
    if (fs::exists(dir))
      for (const auto& e : fs::directory_iterator(dir)) n += e.path().extension() == ".bin" ? 1 : 0;
    return n;
  }
};

LoadedMesh bracket() { return load_mesh(test::data_path("meshes/bracket.obj"), 1.0, true); }

void expect_same_parts(const LoadedMesh& a, const LoadedMesh& b) {
  ASSERT_EQ(a.parts.parts.size(), b.parts.parts.size());
  for (size_t i = 0; i < a.parts.parts.size(); ++i) {
    ASSERT_EQ(a.parts.parts[i].vertices_m.size(), b.parts.parts[i].vertices_m.size()) << "part " << i;
    for (size_t v = 0; v < a.parts.parts[i].vertices_m.size(); ++v)
      EXPECT_EQ(a.parts.parts[i].vertices_m[v], b.parts.parts[i].vertices_m[v]) << "part " << i << " vertex " << v;
  }
}

TEST(DecompositionCache, AReadBackDecompositionIsTheComputedOneBitForBit) {
  setenv("GRASPD_CACHE_DIR", "off", 1);
  const LoadedMesh computed = bracket();
  ASSERT_GE(computed.parts.parts.size(), 2u) << computed.decomposition_error;
  CacheFolder cache;
  const LoadedMesh first = bracket();  // computes and writes
  EXPECT_EQ(cache.files(), 1);
  const LoadedMesh second = bracket();  // reads
  EXPECT_EQ(cache.files(), 1);
  expect_same_parts(computed, first);
  expect_same_parts(computed, second);
}

TEST(DecompositionCache, WhatTheFileHoldsIsWhatTheLoaderUses) {
  CacheFolder cache;
  const LoadedMesh computed = bracket();
  ASSERT_EQ(cache.files(), 1);
  const fs::path file = fs::directory_iterator(cache.dir)->path();
  // Replace the clusters under the same key by one box: the loader must then build one part.
  const std::string name = file.filename().string();
  const std::uint64_t key = std::stoull(name.substr(5, 16), nullptr, 16);
  std::ifstream in(file, std::ios::binary);
  char header[48];
  in.read(header, sizeof header);
  std::uint64_t vertices = 0, triangles = 0;
  std::memcpy(&vertices, header + 24, 8);
  std::memcpy(&triangles, header + 32, 8);
  in.close();
  std::vector<Vec3> box;
  for (double x : {-0.01, 0.01})
    for (double y : {-0.01, 0.01})
      for (double z : {-0.01, 0.01}) box.emplace_back(x, y, z);
  write_cached_clusters(cache.dir, key, vertices, triangles, {box});
  EXPECT_EQ(bracket().parts.parts.size(), 1u) << "the cached clusters were not read";
}

TEST(DecompositionCache, ADamagedFileIsComputedAgain) {
  CacheFolder cache;
  const LoadedMesh computed = bracket();
  const fs::path file = fs::directory_iterator(cache.dir)->path();
  fs::resize_file(file, fs::file_size(file) / 2);  // truncated, as by a crash mid-write elsewhere
  expect_same_parts(computed, bracket());
  EXPECT_GT(fs::file_size(file), 100u) << "written again whole";
  std::ofstream(file, std::ios::binary | std::ios::trunc) << "not a cache file";
  expect_same_parts(computed, bracket());
}

TEST(DecompositionCache, TheFolderStaysBounded) {
  CacheFolder cache;
  const std::vector<std::vector<Vec3>> clusters = {{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)}};
  for (std::uint64_t key = 0; key < kMaxCacheFiles + 40; ++key) write_cached_clusters(cache.dir, key, 4, 4, clusters);
  EXPECT_LE(cache.files(), kMaxCacheFiles);
  EXPECT_GE(cache.files(), kMaxCacheFiles - 1);
  EXPECT_TRUE(read_cached_clusters(cache.dir, kMaxCacheFiles + 39, 4, 4).has_value()) << "the newest is kept";
  EXPECT_FALSE(read_cached_clusters(cache.dir, kMaxCacheFiles + 39, 5, 4).has_value()) << "another mesh's counts";
}

TEST(DecompositionCache, OffMeansNoFolder) {
  const fs::path dir = fs::temp_directory_path() / "graspd-cache-test-off";
  fs::remove_all(dir);
  setenv("GRASPD_CACHE_DIR", "off", 1);
  EXPECT_FALSE(decomposition_cache_dir().has_value());
  setenv("GRASPD_CACHE_DIR", dir.c_str(), 1);
  EXPECT_EQ(decomposition_cache_dir(), dir);
  unsetenv("GRASPD_CACHE_DIR");
  setenv("XDG_CACHE_HOME", "/tmp/xdg", 1);
  EXPECT_EQ(decomposition_cache_dir(), fs::path("/tmp/xdg/graspd"));
  unsetenv("XDG_CACHE_HOME");
}

}  // namespace
}  // namespace graspd::engine
