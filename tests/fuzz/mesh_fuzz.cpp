// The mesh loader (assimp, then the hull): the first byte picks the file's extension (OBJ, STL,
// PLY, glTF, GLB, OFF), the rest is the file. An object or a std::exception, never a crash.
#include <cmath>

#include "engine/model/loader.hpp"
#include "tests/fuzz/fuzz_target.hpp"

GRASPD_FUZZ_TARGET(mesh) {
  if (size < 1) return 0;
  static const char* const kExtensions[] = {".obj", ".stl", ".ply", ".gltf", ".glb", ".off"};
  const auto path = graspd::fuzz::work_dir() / (std::string("mesh") + kExtensions[data[0] % 6]);
  graspd::fuzz::write_file(path, data + 1, size - 1);
  std::vector<std::string> warnings;
  graspd::engine::LoadLimits limits;
  limits.max_file_bytes = 1 << 20;
  limits.mesh_import.max_seconds = 2.0;  // assimp loops on some files (tests/fuzz/mesh/): an error, not a libFuzzer timeout
  try {
    const auto object = graspd::engine::object_from_mesh(path.string(), 0.1, 1.0, warnings, limits);
    graspd::fuzz::require(std::isfinite(object.rho_m) && object.rho_m > 0, "an object without a finite size");
  } catch (const std::exception&) {
  }
  std::error_code ec;
  std::filesystem::remove(path, ec);
  return 0;
}
