// Segment against shape: the interval of a segment that lies inside a convex shape. Used by the
// vision model for occlusion rays and to sample points on object surfaces. Allocation free.
#pragma once

#include "engine/geometry/shape.hpp"

namespace graspd::engine {

/// The part of the segment p(s) = from + s (to - from), s in [0, 1], inside (or on) `shape`
/// (both points in the shape's frame). Exact for every kind (spheres, boxes, cylinders with
/// their caps, capsules, ellipsoids, convex hulls). Returns false when the segment misses the
/// shape; otherwise `s_enter <= s_exit` bound the inside part.
bool segment_shape_interval(const Shape& shape, const Vec3& from, const Vec3& to, double& s_enter, double& s_exit);

/// True when the segment touches or crosses `shape`.
inline bool segment_hits_shape(const Shape& shape, const Vec3& from, const Vec3& to) {
  double s0 = 0.0, s1 = 0.0;
  return segment_shape_interval(shape, from, to, s0, s1);
}

}  // namespace graspd::engine
