#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <unistd.h>

#include "tests/fuzz/fuzz_target.hpp"

namespace graspd::fuzz {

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
