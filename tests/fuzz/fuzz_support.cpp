#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <unistd.h>

#include "tests/fuzz/fuzz_target.hpp"

namespace graspd::fuzz {
namespace {

// Random meshes must not fill the decomposition cache (engine/geometry/decomposition_cache.hpp):
// every fuzz target and the corpus replay run with it off.
[[maybe_unused]] const int kNoDecompositionCache = setenv("GRASPD_CACHE_DIR", "off", 1);

}  // namespace

void write_file(const std::filesystem::path& path, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

void require(bool ok, const char* what) {
  if (ok) return;
  std::fprintf(stderr, "fuzz finding: %s\n", what);
  std::abort();
}

}  // namespace graspd::fuzz
