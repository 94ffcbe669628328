// Tests of the convex decomposition (HACD) and of the nearest-point query over convex parts:
// a bracket's inner corner and a torus's hole are free space, not solid.
#include "engine/geometry/decomposition.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "support/bracket.hpp"
#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

using test::bracket_distance_file;
constexpr double kLeg = test::kBracketLeg, kThick = test::kBracketThick, kHalfWidth = test::kBracketHalfWidth;

LoadedMesh bracket() { return load_mesh(test::data_path("meshes/bracket.obj"), 1.0, true); }

TEST(ConvexDecomposition, BracketSplitsIntoPartsWithTheMeshVolume) {
  const LoadedMesh m = bracket();
  EXPECT_FALSE(m.was_convex);
  EXPECT_TRUE(m.was_closed);
  ASSERT_GE(m.parts.parts.size(), 2u) << m.decomposition_error;
  const double volume = (kLeg * kThick + (kLeg - kThick) * kThick) * 2 * kHalfWidth;
  EXPECT_NEAR(m.parts.volume_m3, volume, 1e-6 * volume);  // assimp reads floats
  EXPECT_NEAR(volume_m3(Shape(m.parts)), m.parts.volume_m3, 1e-15);
  // The origin is the solid's centroid (the L's, not its hull's).
  const double leg_centre = (kLeg * kThick * (kLeg / 2) + (kLeg - kThick) * kThick * (kThick / 2)) /
                            (kLeg * kThick + (kLeg - kThick) * kThick);
  EXPECT_NEAR(m.centroid_offset_m.x(), leg_centre, 1e-9);
  EXPECT_NEAR(m.centroid_offset_m.z(), leg_centre, 1e-9);
  EXPECT_NEAR(m.centroid_offset_m.y(), 0.0, 1e-9);
}

TEST(ConvexDecomposition, InnerCornerIsFreeSpace) {
  const LoadedMesh m = bracket();
  ASSERT_FALSE(m.parts.parts.empty()) << m.decomposition_error;
  const Shape parts(m.parts);
  const Shape hull(m.hull);
  // A point in the corner's free space, 1.5 cm from each leg.
  const Vec3 corner_file(kThick + 0.015, 0.0, kThick + 0.015);
  const Vec3 corner = corner_file - m.centroid_offset_m;
  EXPECT_LT(nearest_surface_point(hull, corner).signed_distance_m, 0.0);  // the hull fills the corner
  const SurfacePoint sp = nearest_surface_point(parts, corner);
  EXPECT_NEAR(sp.signed_distance_m, 0.015, 2e-3);
  EXPECT_GT(sp.signed_distance_m, 0.01);
}

TEST(ConvexDecomposition, BracketSignedDistanceMatchesTheSolid) {
  const LoadedMesh m = bracket();
  ASSERT_FALSE(m.parts.parts.empty()) << m.decomposition_error;
  const Shape parts(m.parts);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.02, 0.08);
  int checked = 0;
  for (int i = 0; i < 4000; ++i) {
    const Vec3 p_file(u(rng), 0.6 * u(rng) - 0.012, u(rng));
    const double truth = bracket_distance_file(p_file);
    const SurfacePoint sp = nearest_surface_point(parts, p_file - m.centroid_offset_m);
    // HACD's parts are hulls of triangle clusters: within a concavity of 2% of the diagonal.
    if (truth > 0.0) {
      EXPECT_NEAR(sp.signed_distance_m, truth, 2e-3) << p_file.transpose();
    } else if (truth < -1e-3) {
      EXPECT_LT(sp.signed_distance_m, 0.0) << p_file.transpose();
      EXPECT_NEAR(sp.signed_distance_m, truth, 2e-3) << p_file.transpose();
    }
    // The answer is consistent: l = n . (x - o), n unit.
    EXPECT_NEAR(sp.normal.norm(), 1.0, 1e-9);
    EXPECT_NEAR(sp.normal.dot(p_file - m.centroid_offset_m - sp.point_m), sp.signed_distance_m, 1e-9);
    ++checked;
  }
  EXPECT_EQ(checked, 4000);
}

TEST(ConvexDecomposition, TorusHoleIsFreeSpace) {
  const LoadedMesh m = load_mesh(test::data_path("meshes/torus.obj"), 1.0, true);
  ASSERT_GE(m.parts.parts.size(), 3u) << m.decomposition_error;
  const Shape parts(m.parts);
  // The centre of the hole: ring radius 3.5 cm, tube 1.2 cm (the faceted tube is a little thinner).
  const SurfacePoint centre = nearest_surface_point(parts, -m.centroid_offset_m);
  EXPECT_NEAR(centre.signed_distance_m, 0.035 - 0.012, 2e-3);
  EXPECT_LT(nearest_surface_point(Shape(m.hull), -m.centroid_offset_m).signed_distance_m, 0.0);
  // Inside the tube.
  const Vec3 in_tube = Vec3(0.035, 0.0, 0.0) - m.centroid_offset_m;
  EXPECT_NEAR(nearest_surface_point(parts, in_tube).signed_distance_m, -0.012, 2e-3);
}

TEST(ConvexDecomposition, ConvexMeshAndDefaultLoadKeepTheHull) {
  EXPECT_TRUE(load_mesh(test::data_path("meshes/cube.obj"), 0.01, true).parts.parts.empty());
  EXPECT_TRUE(load_mesh(test::data_path("meshes/bracket.obj"), 1.0).parts.parts.empty());
}

TEST(ConvexDecomposition, TooSmallInputIsAnError) {
  EXPECT_THROW(convex_decomposition({Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY()}, {Eigen::Vector3i(0, 1, 2)}),
               std::runtime_error);
}

}  // namespace
}  // namespace graspd::engine
