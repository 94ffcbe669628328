// The loaders with explicit bounds (issue 16): the same as load_model, load_urdf and
// object_from_mesh of model.hpp (which use the default LoadLimits), for callers that configure
// them (`--max-file-bytes`) and for the tests and fuzz targets of the limits.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/model/model.hpp"

namespace graspd::engine {

/// Bounds on what the loaders read: a file larger than this, a device such as /dev/zero or a
/// URDF with more links is refused with a message naming the file and the limit.
struct LoadLimits {
  std::uint64_t max_file_bytes = 64ull << 20;  ///< any one file (config, hand, objects, URDF, mesh)
  std::size_t max_links = 1000;                ///< links of a URDF (a 200,000-link chain is refused before parsing)
  MeshImportLimits mesh_import;                ///< assimp's child process: time, memory, reply size
};

/// The text of `path`, reading at most `max_bytes` + 1 bytes: more is an error naming the file
/// and the limit, so /dev/zero answers at once.
std::string read_text_file(const std::string& path, std::uint64_t max_bytes);

std::shared_ptr<const Model> load_model(const std::string& config_path, const LoadLimits& limits);
std::shared_ptr<const Model> load_model_with_object(const std::string& config_path,
                                                    const std::string& object_name_or_path, const LoadLimits& limits);
/// Also refuses a link reached by two joints (a loop) and more than limits.max_links links.
RobotModel load_urdf(const std::string& urdf_path, const LoadLimits& limits);
ObjectModel object_from_mesh(const std::string& path, double mass_kg, double scale, std::vector<std::string>& warnings,
                             const LoadLimits& limits);

}  // namespace graspd::engine
