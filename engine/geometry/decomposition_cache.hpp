// A disk cache of HACD's clusters, so that a process does not decompose the same mesh again: the
// decomposition of the built-in objects (one of their three meshes is closed and non-convex) took
// about half of every `graspd run`'s 0.3 s start-up, which a study pays once per run. The cache keeps each cluster's points exactly (binary doubles); the
// parts are rebuilt from them by the same qhull call, so a cached decomposition is bit for bit the
// computed one. Keyed by a hash of the mesh, the options and a format version; a file that does
// not read back whole (truncated, another version, a hash collision's counts) is ignored and
// written again. Files are written under a temporary name and renamed (two runs of a study may
// write the same key at once); at most kMaxCacheFiles are kept, the oldest removed first.
//   GRASPD_CACHE_DIR=DIR  the folder (default $XDG_CACHE_HOME/graspd, else $HOME/.cache/graspd);
//   GRASPD_CACHE_DIR=off  no cache (the fuzzers, which would fill it with random meshes).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

#include "engine/geometry/decomposition.hpp"

namespace graspd::engine {

inline constexpr int kMaxCacheFiles = 256;

/// The cache folder from the environment, or none (turned off, or no home).
std::optional<std::filesystem::path> decomposition_cache_dir();

/// The key of a decomposition: FNV-1a 64 over the format version, the options and the mesh.
std::uint64_t decomposition_key(const std::vector<Vec3>& vertices_m, const std::vector<Eigen::Vector3i>& triangles,
                                const DecompositionOptions& options);

/// The clusters' points under `key`, when a whole file for this mesh (its vertex and triangle
/// counts) is there; nullopt otherwise.
std::optional<std::vector<std::vector<Vec3>>> read_cached_clusters(const std::filesystem::path& dir, std::uint64_t key,
                                                                   std::size_t vertex_count, std::size_t triangle_count);

/// Stores the clusters under `key` (best effort: a folder that cannot be written is no cache).
void write_cached_clusters(const std::filesystem::path& dir, std::uint64_t key, std::size_t vertex_count,
                           std::size_t triangle_count, const std::vector<std::vector<Vec3>>& clusters);

}  // namespace graspd::engine
