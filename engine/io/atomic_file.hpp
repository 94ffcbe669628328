// Files that readers never see half-written: written under a temporary name in the same folder,
// then renamed over the target (rename is atomic within a file system). Used for the study's
// results (server/study.cpp) and the decomposition cache (engine/geometry/decomposition_cache.hpp),
// both of which other processes read while they are written.
#pragma once

#include <filesystem>
#include <string_view>

namespace graspd::engine {

/// Writes `bytes` to `path` atomically. The temporary name carries the process and thread ids, so
/// writers of the same path at once do not share it. Throws std::runtime_error naming the file when
/// it cannot be written (the temporary is removed).
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

}  // namespace graspd::engine
