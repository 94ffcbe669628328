#pragma once
// Mesh files are read by assimp in a child process, graspd-mesh-import (importer/main.cpp), with a
// time and a memory limit. Debian's assimp 5.2.5 loops forever on some malformed files (a PLY
// header found by the fuzzer, tests/fuzz/mesh/) without calling a progress handler, so no
// deadline inside this process could stop it; a crash or a runaway allocation in assimp would
// take the whole server along. A child costs a few milliseconds per mesh, once per load.
#include <cstdint>
#include <string>

#include "engine/geometry/importer/mesh_reader.hpp"

namespace graspd::engine {

struct MeshImportLimits {
  double max_seconds = 10.0;                     ///< the importer is stopped after this (--mesh-import-seconds)
  std::uint64_t max_memory_bytes = 4ull << 30;   ///< the importer's address space (not under ASan)
  std::uint64_t max_reply_bytes = 1ull << 30;    ///< the triangles it may send back
};

/// The importer executable: $GRASPD_MESH_IMPORTER when set, else graspd-mesh-import beside this
/// process's executable, in the build tree, or where it is installed. Throws when there is none.
std::string mesh_importer_path();

/// The triangles of `path` as assimp reads them, read in a child process within `limits`.
/// Throws std::runtime_error with the reason (assimp's message, a timeout, a crash of the
/// importer, a reply over the limit); the caller names the file.
MeshTriangles import_mesh(const std::string& path, const MeshImportLimits& limits);

}  // namespace graspd::engine
