#include "engine/sensors/raycast.hpp"

#include <gtest/gtest.h>

#include <random>

#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

// The interval against dense sampling of the signed distance along the segment, for every kind.
TEST(Raycast, IntervalMatchesSampledSignedDistanceForEveryShape) {
  std::mt19937_64 rng(17);
  for (const ObjectModel& object : test::every_shape()) {
    const double r = bounding_radius_m(object.shape);
    std::uniform_real_distribution<double> u(-1.6 * r, 1.6 * r);
    int hits = 0, misses = 0;
    for (int trial = 0; trial < 400; ++trial) {
      const Vec3 a(u(rng), u(rng), u(rng)), b(u(rng), u(rng), u(rng));
      const int samples = 4000;
      int first = -1, last = -1;
      for (int i = 0; i <= samples; ++i) {
        const Vec3 p = a + (static_cast<double>(i) / samples) * (b - a);
        if (nearest_surface_point(object.shape, p).signed_distance_m <= 0.0) {
          if (first < 0) first = i;
          last = i;
        }
      }
      double s0 = -1.0, s1 = -1.0;
      const bool hit = segment_shape_interval(object.shape, a, b, s0, s1);
      const double tol = 2.0 / samples;
      if (first < 0) {
        // Missed by sampling: at most a graze shorter than the sample step.
        if (hit) {
          EXPECT_LT(s1 - s0, tol) << object.name << " trial " << trial;
        }
        ++misses;
        continue;
      }
      ASSERT_TRUE(hit) << object.name << " trial " << trial;
      EXPECT_NEAR(s0, static_cast<double>(first) / samples, tol) << object.name << " trial " << trial;
      EXPECT_NEAR(s1, static_cast<double>(last) / samples, tol) << object.name << " trial " << trial;
      EXPECT_EQ(segment_hits_shape(object.shape, a, b), true);
      ++hits;
    }
    EXPECT_GT(hits, 40) << object.name;
    EXPECT_GT(misses, 40) << object.name;
  }
}

TEST(Raycast, SegmentEndingShortOfTheShapeMisses) {
  const Shape box = Box{Vec3(0.1, 0.1, 0.1)};
  EXPECT_FALSE(segment_hits_shape(box, Vec3(0, 0, 1), Vec3(0, 0, 0.11)));
  EXPECT_TRUE(segment_hits_shape(box, Vec3(0, 0, 1), Vec3(0, 0, 0.09)));
  const Shape capsule = Capsule{0.02, 0.05};
  EXPECT_TRUE(segment_hits_shape(capsule, Vec3(0, 0, 1), Vec3(0, 0, 0.069)));   // through the end ball
  EXPECT_FALSE(segment_hits_shape(capsule, Vec3(0.03, 0, 1), Vec3(0.03, 0, -1)));
  const Shape cylinder = Cylinder{0.02, 0.05};
  EXPECT_FALSE(segment_hits_shape(cylinder, Vec3(0, 0, 1), Vec3(0, 0, 0.051)));  // flat cap, not a ball
  // A degenerate segment is a point test.
  EXPECT_TRUE(segment_hits_shape(box, Vec3(0.05, 0, 0), Vec3(0.05, 0, 0)));
  EXPECT_FALSE(segment_hits_shape(box, Vec3(0.15, 0, 0), Vec3(0.15, 0, 0)));
}

}  // namespace
}  // namespace graspd::engine
