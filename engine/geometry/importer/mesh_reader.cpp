#include "engine/geometry/importer/mesh_reader.hpp"

#include <cstring>
#include <stdexcept>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#pragma GCC diagnostic pop

namespace graspd::engine {
namespace {

constexpr char kMagic[8] = {'G', 'M', 'E', 'S', 'H', '0', '1', '\n'};
constexpr unsigned char kStatusMesh = 0;
constexpr unsigned char kStatusError = 1;
constexpr std::size_t kHeaderBytes = sizeof(kMagic) + 1;
constexpr std::size_t kVertexBytes = 3 * sizeof(double);
constexpr std::size_t kTriangleBytes = 3 * sizeof(std::int32_t);

template <class T>
void append_raw(std::string& out, const T& value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof(T));
}
template <class T>
T read_raw(std::string_view bytes, std::size_t offset) {
  T value;
  std::memcpy(&value, bytes.data() + offset, sizeof(T));
  return value;
}

/// Appends the triangles (faces of three indices) of `mesh` and, when it has any, its vertices.
void append_mesh(const aiMesh& mesh, MeshTriangles& out) {
  const auto base = static_cast<int>(out.vertices.size());
  const std::size_t first_triangle = out.triangles.size();
  for (unsigned fi = 0; fi < mesh.mNumFaces; ++fi) {
    const aiFace& f = mesh.mFaces[fi];
    if (f.mNumIndices != 3) continue;
    for (unsigned k = 0; k < 3; ++k) {
      if (f.mIndices[k] >= mesh.mNumVertices) throw std::runtime_error("a triangle refers to a missing vertex");
    }
    out.triangles.emplace_back(base + static_cast<int>(f.mIndices[0]), base + static_cast<int>(f.mIndices[1]),
                               base + static_cast<int>(f.mIndices[2]));
  }
  if (out.triangles.size() == first_triangle) return;
  for (unsigned vi = 0; vi < mesh.mNumVertices; ++vi) {
    const aiVector3D& v = mesh.mVertices[vi];
    out.vertices.emplace_back(v.x, v.y, v.z);
  }
}

}  // namespace

MeshTriangles read_mesh_with_assimp(const std::string& path) {
  Assimp::Importer importer;
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const aiScene* scene = importer.ReadFile(
      path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_PreTransformVertices | aiProcess_SortByPType);
  if (scene == nullptr) throw std::runtime_error(std::string("cannot read the mesh: ") + importer.GetErrorString());
  MeshTriangles out;
  for (unsigned mi = 0; mi < scene->mNumMeshes; ++mi) {
    const aiMesh* mesh = scene->mMeshes[mi];
    if (mesh != nullptr && mesh->mVertices != nullptr && mesh->mFaces != nullptr) append_mesh(*mesh, out);
  }
  return out;
}

std::string encode_mesh_reply(const MeshTriangles& mesh) {
  std::string out(kMagic, sizeof(kMagic));
  out.push_back(static_cast<char>(kStatusMesh));
  append_raw(out, static_cast<std::uint64_t>(mesh.vertices.size()));
  append_raw(out, static_cast<std::uint64_t>(mesh.triangles.size()));
  out.reserve(out.size() + mesh.vertices.size() * kVertexBytes + mesh.triangles.size() * kTriangleBytes);
  for (const Eigen::Vector3d& v : mesh.vertices) {
    for (int i = 0; i < 3; ++i) append_raw(out, v[i]);
  }
  for (const Eigen::Vector3i& t : mesh.triangles) {
    for (int i = 0; i < 3; ++i) append_raw(out, static_cast<std::int32_t>(t[i]));
  }
  return out;
}

std::string encode_mesh_error(std::string_view message) {
  std::string out(kMagic, sizeof(kMagic));
  out.push_back(static_cast<char>(kStatusError));
  out.append(message);
  return out;
}

MeshTriangles decode_mesh_reply(std::string_view bytes) {
  if (bytes.size() < kHeaderBytes || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0)
    throw std::runtime_error("the mesh importer's reply is malformed (" + std::to_string(bytes.size()) + " bytes, no header)");
  const auto status = static_cast<unsigned char>(bytes[sizeof(kMagic)]);
  if (status == kStatusError) throw std::runtime_error(std::string(bytes.substr(kHeaderBytes)));
  const std::size_t counts_end = kHeaderBytes + 2 * sizeof(std::uint64_t);
  if (status != kStatusMesh || bytes.size() < counts_end)
    throw std::runtime_error("the mesh importer's reply is malformed (status " + std::to_string(status) + ")");
  const auto vertex_count = read_raw<std::uint64_t>(bytes, kHeaderBytes);
  const auto triangle_count = read_raw<std::uint64_t>(bytes, kHeaderBytes + sizeof(std::uint64_t));
  const std::size_t payload = bytes.size() - counts_end;
  if (vertex_count > payload / kVertexBytes || triangle_count > payload / kTriangleBytes ||
      vertex_count * kVertexBytes + triangle_count * kTriangleBytes != payload || vertex_count > INT32_MAX)
    throw std::runtime_error("the mesh importer's reply is malformed (" + std::to_string(vertex_count) + " vertices and " +
                             std::to_string(triangle_count) + " triangles in " + std::to_string(payload) + " bytes)");
  MeshTriangles out;
  out.vertices.resize(vertex_count);
  out.triangles.resize(triangle_count);
  std::size_t at = counts_end;
  for (Eigen::Vector3d& v : out.vertices) {
    for (int i = 0; i < 3; ++i, at += sizeof(double)) v[i] = read_raw<double>(bytes, at);
  }
  for (Eigen::Vector3i& t : out.triangles) {
    for (int i = 0; i < 3; ++i, at += sizeof(std::int32_t)) {
      t[i] = read_raw<std::int32_t>(bytes, at);
      if (t[i] < 0 || static_cast<std::uint64_t>(t[i]) >= vertex_count)
        throw std::runtime_error("the mesh importer's reply is malformed (a triangle refers to vertex " + std::to_string(t[i]) + ")");
    }
  }
  return out;
}

}  // namespace graspd::engine
