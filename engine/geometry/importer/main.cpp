// graspd-mesh-import: reads one mesh file with assimp and writes its triangles to standard output
// (the format of mesh_reader.hpp). graspd starts it for every mesh it loads and stops it after a
// time limit: Debian's assimp loops forever on some malformed files (tests/fuzz/mesh/), and a
// crash or a runaway allocation here costs one error message, not the server.
//   graspd-mesh-import [--max-memory-bytes N] FILE
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <exception>
#include <new>
#include <string>
#include <string_view>

#include "engine/geometry/importer/mesh_reader.hpp"

namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAddressSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kAddressSanitizer = true;
#else
constexpr bool kAddressSanitizer = false;
#endif
#else
constexpr bool kAddressSanitizer = false;
#endif

/// Caps this process's address space (not under ASan, whose shadow memory needs terabytes of it).
void limit_memory(std::uint64_t max_bytes) {
  if (max_bytes == 0 || kAddressSanitizer) return;
  const rlimit limit{static_cast<rlim_t>(max_bytes), static_cast<rlim_t>(max_bytes)};
  setrlimit(RLIMIT_AS, &limit);
}

bool write_all(const std::string& bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(STDOUT_FILENO, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

int usage() {
  std::fputs("usage: graspd-mesh-import [--max-memory-bytes N] FILE\n", stderr);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t max_memory_bytes = 0;
  int arg = 1;
  if (argc == 4 && std::string_view(argv[1]) == "--max-memory-bytes") {
    const std::string_view text(argv[2]);
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), max_memory_bytes);
    if (ec != std::errc() || end != text.data() + text.size()) return usage();
    arg = 3;
  }
  if (arg != argc - 1) return usage();
  limit_memory(max_memory_bytes);
  std::string reply;
  try {
    reply = graspd::engine::encode_mesh_reply(graspd::engine::read_mesh_with_assimp(argv[arg]));
  } catch (const std::bad_alloc&) {
    reply = graspd::engine::encode_mesh_error("the mesh needs more memory than the importer's limit");
  } catch (const std::exception& e) {
    reply = graspd::engine::encode_mesh_error(e.what());
  }
  return write_all(reply) ? 0 : 3;
}
