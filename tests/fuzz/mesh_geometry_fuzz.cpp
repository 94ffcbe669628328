// The mesh loader after assimp, in process (the `mesh` target goes through the importer's child
// process, a few runs a second): the importer's reply as it comes off the pipe, then
// mesh_from_triangles (scaling, the hull, convexity, the decomposition) on any triangle soup.
// Byte 0 picks the number of vertices (4-63), byte 1 whether to decompose; then 3 bytes per
// vertex on a coarse grid (so that duplicates, collinear and coplanar points are common), then 3
// bytes per triangle (indices modulo the vertex count). A mesh or a std::exception, never a crash.
#include <cmath>
#include <string_view>

#include "engine/geometry/shape.hpp"
#include "tests/fuzz/fuzz_target.hpp"

namespace {

constexpr std::size_t kMaxTriangles = 256;  // the decomposition of a large soup takes seconds

graspd::engine::MeshTriangles soup_of(const std::uint8_t* data, std::size_t size) {
  graspd::engine::MeshTriangles mesh;
  const std::size_t vertex_count = 4 + data[0] % 60;
  std::size_t at = 2;
  for (std::size_t v = 0; v < vertex_count && at + 3 <= size; ++v, at += 3)
    mesh.vertices.emplace_back((data[at] - 128) / 16.0, (data[at + 1] - 128) / 16.0, (data[at + 2] - 128) / 16.0);
  if (mesh.vertices.empty()) return mesh;
  const auto n = static_cast<int>(mesh.vertices.size());
  for (; at + 3 <= size && mesh.triangles.size() < kMaxTriangles; at += 3)
    mesh.triangles.emplace_back(data[at] % n, data[at + 1] % n, data[at + 2] % n);
  return mesh;
}

}  // namespace

GRASPD_FUZZ_TARGET(mesh_geometry) {
  try {
    graspd::engine::decode_mesh_reply(std::string_view(reinterpret_cast<const char*>(data), size));
  } catch (const std::exception&) {
  }
  if (size < 2) return 0;
  const bool decompose = (data[1] & 1) != 0;
  try {
    const graspd::engine::LoadedMesh m = graspd::engine::mesh_from_triangles(soup_of(data, size), 0.01, decompose, "fuzz");
    for (const auto& v : m.hull.vertices_m) graspd::fuzz::require(v.allFinite(), "a hull vertex that is not finite");
    for (const auto& n : m.hull.plane_normals) graspd::fuzz::require(std::abs(n.norm() - 1.0) < 1e-6, "a hull plane normal that is not a unit vector");
    const auto vertex_count = static_cast<int>(m.render_vertices_m.size());
    for (const auto& t : m.render_triangles)
      graspd::fuzz::require(t.minCoeff() >= 0 && t.maxCoeff() < vertex_count, "a render triangle that refers to a missing vertex");
    graspd::fuzz::require(std::isfinite(m.hull_volume_ratio), "a hull volume ratio that is not finite");
  } catch (const std::exception&) {
  }
  return 0;
}
