#include "engine/geometry/decomposition_cache.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <system_error>

#include "engine/io/atomic_file.hpp"

namespace graspd::engine {
namespace {

namespace fs = std::filesystem;

constexpr char kMagic[8] = {'g', 'r', 'a', 's', 'p', 'd', 'C', 'D'};
/// Bumped whenever HACD's settings in decomposition.cpp or this layout change.
constexpr std::uint64_t kFormatVersion = 1;
constexpr std::uint64_t kMaxClusterCount = 1 << 16;
constexpr std::uint64_t kMaxClusterPoints = 1 << 20;

struct Fnv1a {
  std::uint64_t h = 14695981039346656037ull;
  void bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  }
  template <class T> void value(const T& v) { bytes(&v, sizeof v); }
};

fs::path file_of(const fs::path& dir, std::uint64_t key) {
  char name[32];
  std::snprintf(name, sizeof name, "hacd-%016llx.bin", static_cast<unsigned long long>(key));
  return dir / name;
}

template <class T> bool read_value(std::ifstream& in, T& v) {
  return static_cast<bool>(in.read(reinterpret_cast<char*>(&v), sizeof v));
}
template <class T> void append_value(std::string& out, const T& v) { out.append(reinterpret_cast<const char*>(&v), sizeof v); }

/// Removes the oldest files while the folder holds kMaxCacheFiles or more.
void keep_bounded(const fs::path& dir) {
  std::error_code ec;
  std::vector<std::pair<fs::file_time_type, fs::path>> files;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file(ec) || entry.path().extension() != ".bin") continue;
    files.emplace_back(entry.last_write_time(ec), entry.path());
  }
  if (static_cast<int>(files.size()) < kMaxCacheFiles) return;
  std::sort(files.begin(), files.end());
  for (std::size_t i = 0; i + kMaxCacheFiles - 1 < files.size(); ++i) fs::remove(files[i].second, ec);
}

}  // namespace

std::optional<fs::path> decomposition_cache_dir() {
  if (const char* dir = std::getenv("GRASPD_CACHE_DIR")) {
    if (std::strcmp(dir, "off") == 0 || *dir == '\0') return std::nullopt;
    return fs::path(dir);
  }
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg != nullptr && *xdg == '/') return fs::path(xdg) / "graspd";
  if (const char* home = std::getenv("HOME"); home != nullptr && *home == '/') return fs::path(home) / ".cache" / "graspd";
  return std::nullopt;
}

std::uint64_t decomposition_key(const std::vector<Vec3>& vertices_m, const std::vector<Eigen::Vector3i>& triangles,
                                const DecompositionOptions& options) {
  Fnv1a f;
  f.value(kFormatVersion);
  f.value(options.concavity);
  f.value(options.max_vertices_per_part);
  f.value(options.min_parts);
  f.value(vertices_m.size());
  for (const Vec3& v : vertices_m) f.bytes(v.data(), 3 * sizeof(double));
  f.value(triangles.size());
  for (const Eigen::Vector3i& t : triangles) f.bytes(t.data(), 3 * sizeof(int));
  return f.h;
}

std::optional<std::vector<std::vector<Vec3>>> read_cached_clusters(const fs::path& dir, std::uint64_t key,
                                                                   std::size_t vertex_count, std::size_t triangle_count) {
  std::ifstream in(file_of(dir, key), std::ios::binary);
  if (!in) return std::nullopt;
  char magic[8];
  std::uint64_t version = 0, stored_key = 0, vertices = 0, triangles = 0, count = 0;
  if (!in.read(magic, sizeof magic) || std::memcmp(magic, kMagic, sizeof magic) != 0) return std::nullopt;
  if (!read_value(in, version) || !read_value(in, stored_key) || !read_value(in, vertices) ||
      !read_value(in, triangles) || !read_value(in, count))
    return std::nullopt;
  if (version != kFormatVersion || stored_key != key || vertices != vertex_count || triangles != triangle_count ||
      count == 0 || count > kMaxClusterCount)
    return std::nullopt;
  std::vector<std::vector<Vec3>> clusters(count);
  for (auto& cluster : clusters) {
    std::uint64_t n = 0;
    if (!read_value(in, n) || n > kMaxClusterPoints) return std::nullopt;
    cluster.resize(n);
    for (Vec3& p : cluster)
      if (!in.read(reinterpret_cast<char*>(p.data()), 3 * sizeof(double))) return std::nullopt;
  }
  if (in.peek() != std::ifstream::traits_type::eof()) return std::nullopt;  // more than was written
  return clusters;
}

void write_cached_clusters(const fs::path& dir, std::uint64_t key, std::size_t vertex_count, std::size_t triangle_count,
                           const std::vector<std::vector<Vec3>>& clusters) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return;
  keep_bounded(dir);
  std::string bytes(kMagic, sizeof kMagic);
  append_value(bytes, kFormatVersion);
  append_value(bytes, key);
  append_value(bytes, static_cast<std::uint64_t>(vertex_count));
  append_value(bytes, static_cast<std::uint64_t>(triangle_count));
  append_value(bytes, static_cast<std::uint64_t>(clusters.size()));
  for (const auto& cluster : clusters) {
    append_value(bytes, static_cast<std::uint64_t>(cluster.size()));
    for (const Vec3& p : cluster) bytes.append(reinterpret_cast<const char*>(p.data()), 3 * sizeof(double));
  }
  try {
    write_file_atomic(file_of(dir, key), bytes);
  } catch (const std::runtime_error&) {
    // Best effort: a folder that cannot be written is no cache, and the mesh is decomposed each time.
  }
}

}  // namespace graspd::engine
