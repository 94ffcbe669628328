// One fuzz target per input the server or the CLI reads from outside. Built two ways:
//  - with clang and -fsanitize=fuzzer (scripts/fuzz.sh): the entry point is LLVMFuzzerTestOneInput;
//  - with the project's compiler in the normal build (fuzz_replay_test): each target is a plain
//    function that the replay test runs over its corpus in tests/fuzz/<target>/ (the regressions).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <unistd.h>

#ifdef GRASPD_LIBFUZZER
#define GRASPD_FUZZ_TARGET(name) extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
#else
#define GRASPD_FUZZ_TARGET(name) int fuzz_##name(const std::uint8_t* data, std::size_t size)
#endif

namespace graspd::fuzz {

/// A fresh folder of this process for the files a target writes (removed at exit).
inline const std::filesystem::path& work_dir() {
  struct Dir {
    std::filesystem::path path;
    Dir() {
      path = std::filesystem::temp_directory_path() / ("graspd-fuzz-" + std::to_string(::getpid()));
      std::filesystem::create_directories(path);
    }
    ~Dir() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static const Dir dir;
  return dir.path;
}

/// Writes `data` to `path` (replacing it).
void write_file(const std::filesystem::path& path, const std::uint8_t* data, std::size_t size);

/// Aborts (a finding) with `what` when `ok` is false.
void require(bool ok, const char* what);

}  // namespace graspd::fuzz
