#pragma once
// The part of mesh loading that runs assimp: graspd-mesh-import (main.cpp) runs it in a child
// process, so that a file on which assimp loops, crashes or eats memory costs an error message
// and not the server (see engine/geometry/mesh_import.hpp). Also the reply's wire format.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace graspd::engine {

/// The triangles of a mesh file as assimp reads them: every mesh of the file's scene that has
/// triangles, its vertices appended (in the file's units, unscaled, not yet checked for NaN).
struct MeshTriangles {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> triangles;
};

/// Reads `path` with assimp in this process (triangulated, identical vertices joined, the node
/// transforms applied, points and lines dropped). Throws std::runtime_error with assimp's reason.
MeshTriangles read_mesh_with_assimp(const std::string& path);

/// The importer's reply on its standard output: a magic, a status byte, then either the counts,
/// the vertices (3 doubles each) and the triangles (3 int32 each), or an error message.
std::string encode_mesh_reply(const MeshTriangles& mesh);
std::string encode_mesh_error(std::string_view message);

/// Decodes a reply. Throws std::runtime_error (naming what is wrong) for an error reply, or for a
/// malformed one: a wrong magic or size, a count that does not fit the bytes, an index out of range.
MeshTriangles decode_mesh_reply(std::string_view bytes);

}  // namespace graspd::engine
