// Shared helpers of the engine tests: paths of the assets and test data, tiny object factories.
#pragma once

#include <cstdlib>
#include <string>
#include <vector>

#include "engine/model/model.hpp"

namespace graspd::test {

inline std::string source_path(const std::string& relative) { return std::string(GRASPD_SOURCE_DIR) + "/" + relative; }
inline std::string data_path(const std::string& relative) { return std::string(GRASPD_TEST_DATA_DIR) + "/" + relative; }
/// The scene the tests use: the project's default, or GRASPD_TEST_CONFIG when set.
inline std::string default_config() {
  if (const char* env = std::getenv("GRASPD_TEST_CONFIG"); env != nullptr && *env != '\0') return env;
  return source_path("assets/config/default.json");
}

/// An object of the given shape with mass properties filled in.
inline engine::ObjectModel make_object(const std::string& name, engine::Shape shape, double mass_kg = 0.1) {
  engine::ObjectModel o;
  o.name = name;
  o.shape = std::move(shape);
  o.mass_kg = mass_kg;
  o.inertia_kg_m2 = engine::inertia_kg_m2(o.shape, mass_kg);
  o.rho_m = engine::characteristic_radius_m(o.shape);
  return o;
}

/// One object of every primitive kind plus a convex hull (a skewed octahedron-like rock).
inline std::vector<engine::ObjectModel> every_shape() {
  using namespace engine;
  std::vector<Vec3> rock = {{0.03, 0.0, 0.0},   {-0.025, 0.005, 0.0}, {0.0, 0.035, 0.01}, {0.005, -0.03, 0.0},
                            {0.0, 0.0, 0.028},  {0.002, 0.0, -0.032}, {0.02, 0.02, 0.02}, {-0.015, -0.018, 0.02},
                            {0.018, -0.015, -0.02}, {-0.02, 0.02, -0.015}};
  ConvexHull hull = convex_hull(rock);
  centre_hull(hull);
  return {make_object("sphere", Sphere{0.03}),
          make_object("box", Box{Vec3(0.025, 0.03, 0.035)}),
          make_object("cylinder", Cylinder{0.028, 0.045}),
          make_object("capsule", Capsule{0.025, 0.025}),
          make_object("ellipsoid", Ellipsoid{Vec3(0.04, 0.03, 0.028)}),
          make_object("hull", hull)};
}

}  // namespace graspd::test
