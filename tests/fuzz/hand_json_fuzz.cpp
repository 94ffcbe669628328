// The hand configuration (JSON) with the scene around it: bytes as hand.json of a fixed scene,
// loaded by load_model. A model or a std::exception, never a crash.
#include <console_bridge/console.h>
#include <fstream>

#include "engine/model/loader.hpp"
#include "tests/fuzz/fuzz_target.hpp"

namespace {
/// The scene folder: work/x/y/{scene.json, objects.json, hand.json}, the test URDFs in work/x/y
/// and work/data/robots (hand files name them relative to themselves).
std::filesystem::path scene_dir() {
  static const std::filesystem::path dir = [] {
    namespace fs = std::filesystem;
    const fs::path root = graspd::fuzz::work_dir(), dir = root / "x" / "y";
    fs::create_directories(dir);
    fs::create_directories(root / "data" / "robots");
    for (const fs::path& from : {fs::path(GRASPD_SOURCE_DIR) / "tests/data/robots", fs::path(GRASPD_SOURCE_DIR) / "assets/robots"})
      for (const auto& e : fs::directory_iterator(from))
        if (e.path().extension() == ".urdf") {
          fs::copy_file(e.path(), dir / e.path().filename(), fs::copy_options::overwrite_existing);
          fs::copy_file(e.path(), root / "data" / "robots" / e.path().filename(), fs::copy_options::overwrite_existing);
        }
    fs::copy_file(fs::path(GRASPD_SOURCE_DIR) / "tests/server/data/objects.json", dir / "objects.json",
                  fs::copy_options::overwrite_existing);
    std::ofstream(dir / "scene.json") << R"({"hand": "hand.json", "objects": "objects.json", "default_object": "ball"})";
    return dir;
  }();
  return dir;
}
}  // namespace

GRASPD_FUZZ_TARGET(hand_json) {
  static const bool quiet = (console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE), true);
  (void)quiet;
  const auto dir = scene_dir();
  graspd::fuzz::write_file(dir / "hand.json", data, size);
  graspd::engine::LoadLimits limits;
  limits.max_file_bytes = 1 << 20;
  try {
    const auto model = graspd::engine::load_model((dir / "scene.json").string(), limits);
    graspd::fuzz::require(model->hand.palm_link >= 0, "a model without a palm");
  } catch (const std::exception&) {
  }
  return 0;
}
