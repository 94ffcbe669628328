// The L bracket of tests/data/meshes/bracket.obj (tests/data/make_test_hands.py) and its exact
// signed distance, for the tests of the convex decomposition, the planner's contacts and the grasp.
#pragma once

#include <algorithm>
#include <cmath>

#include "engine/math/se3.hpp"

namespace graspd::test {

/// In its file frame: legs along x and z of 6 cm, 1 cm thick, 4 cm wide in y (|y| <= 2 cm); the
/// inner corner at x = z = 1 cm.
constexpr double kBracketLeg = 0.06, kBracketThick = 0.01, kBracketHalfWidth = 0.02;

/// Signed distance to the bracket's solid in its file frame, exact: outside, the nearer of its
/// two leg boxes; inside, minus the distance to the complement (the outside of the bounding box,
/// or the notch x > t, z > t).
inline double bracket_distance_file(const engine::Vec3& p) {
  const auto box = [&](const engine::Vec3& lo, const engine::Vec3& hi) {
    const engine::Vec3 c = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
    const engine::Vec3 q = (p - c).cwiseAbs() - h;
    return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
  };
  const double a = box({0, -kBracketHalfWidth, 0}, {kBracketLeg, kBracketHalfWidth, kBracketThick});
  const double b = box({0, -kBracketHalfWidth, 0}, {kBracketThick, kBracketHalfWidth, kBracketLeg});
  if (std::min(a, b) > 0.0) return std::min(a, b);
  const double to_outside = -box({0, -kBracketHalfWidth, 0}, {kBracketLeg, kBracketHalfWidth, kBracketLeg});
  const double to_notch = std::hypot(std::max(kBracketThick - p.x(), 0.0), std::max(kBracketThick - p.z(), 0.0));
  return -std::min(to_outside, to_notch);
}

/// Whether a file-frame point lies in the notch the hull would fill (x > t and z > t, inside the
/// bounding box): free space of the bracket, solid of its hull.
inline bool in_bracket_notch(const engine::Vec3& p) {
  return p.x() > kBracketThick && p.z() > kBracketThick && p.x() + p.z() < kBracketLeg + kBracketThick &&
         std::abs(p.y()) < kBracketHalfWidth;
}

}  // namespace graspd::test
