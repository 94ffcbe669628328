// The URDF loader (urdfdom, then load_urdf's checks): any bytes give a RobotModel or a
// std::exception naming the file, never a crash, a hang or unbounded memory.
#include <console_bridge/console.h>

#include "engine/model/loader.hpp"
#include "tests/fuzz/fuzz_target.hpp"

GRASPD_FUZZ_TARGET(urdf) {
  static const bool quiet = (console_bridge::setLogLevel(console_bridge::CONSOLE_BRIDGE_LOG_NONE), true);
  (void)quiet;
  const auto path = graspd::fuzz::work_dir() / "robot.urdf";
  graspd::fuzz::write_file(path, data, size);
  graspd::engine::LoadLimits limits;
  limits.max_file_bytes = 1 << 20;
  try {
    const graspd::engine::RobotModel robot = graspd::engine::load_urdf(path.string(), limits);
    graspd::fuzz::require(robot.links.size() <= limits.max_links, "more links than the limit");
    graspd::fuzz::require(robot.joints.size() + 1 == robot.links.size(), "a robot that is not a tree");
  } catch (const std::exception&) {
  }
  return 0;
}
