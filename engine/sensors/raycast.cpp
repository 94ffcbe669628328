#include "engine/sensors/raycast.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>

namespace graspd::engine {
namespace {

constexpr double kTiny = 1e-15;

/// The part of the parameter interval [lo, hi] where the segment lies inside the interval
/// [lower, upper] along one coordinate (start p, change d over the segment).
bool clip_slab(double p, double d, double lower, double upper, double& lo, double& hi) {
  if (std::abs(d) < kTiny) return p >= lower && p <= upper;
  double t0 = (lower - p) / d;
  double t1 = (upper - p) / d;
  if (t0 > t1) std::swap(t0, t1);
  lo = std::max(lo, t0);
  hi = std::min(hi, t1);
  return lo <= hi;
}

/// Clips [lo, hi] to where a s^2 + b s + c <= 0 (a >= 0).
bool clip_quadratic(double a, double b, double c, double& lo, double& hi) {
  if (a < kTiny) {
    if (std::abs(b) < kTiny) return c <= 0.0;
    const double root = -c / b;
    if (b > 0.0) hi = std::min(hi, root);
    else lo = std::max(lo, root);
    return lo <= hi;
  }
  const double disc = b * b - 4.0 * a * c;
  if (disc < 0.0) return false;
  // Numerically stable roots.
  const double sq = std::sqrt(disc);
  const double qq = -0.5 * (b + (b >= 0.0 ? sq : -sq));
  double r0 = qq / a;
  double r1 = std::abs(qq) > kTiny ? c / qq : r0;
  if (r0 > r1) std::swap(r0, r1);
  lo = std::max(lo, r0);
  hi = std::min(hi, r1);
  return lo <= hi;
}

/// Inside a ball of `radius_m` at `centre`: |p + s d - centre|^2 <= r^2.
bool clip_ball(const Vec3& p, const Vec3& d, const Vec3& centre, double radius_m, double& lo, double& hi) {
  const Vec3 q = p - centre;
  return clip_quadratic(d.squaredNorm(), 2.0 * q.dot(d), q.squaredNorm() - radius_m * radius_m, lo, hi);
}

/// Inside the z-axis cylinder of `radius_m` and half length `half_length_m`.
bool clip_cylinder(const Vec3& p, const Vec3& d, double radius_m, double half_length_m, double& lo, double& hi) {
  if (!clip_slab(p.z(), d.z(), -half_length_m, half_length_m, lo, hi)) return false;
  const double a = d.x() * d.x() + d.y() * d.y();
  const double b = 2.0 * (p.x() * d.x() + p.y() * d.y());
  const double c = p.x() * p.x() + p.y() * p.y() - radius_m * radius_m;
  return clip_quadratic(a, b, c, lo, hi);
}

}  // namespace

bool segment_shape_interval(const Shape& shape, const Vec3& from, const Vec3& to, double& s_enter, double& s_exit) {
  if (const auto* c = std::get_if<ConvexParts>(&shape)) {
    // Convex parts: from the first entry into any part to the last exit from any.
    bool any = false;
    for (const ConvexHull& part : c->parts) {
      double lo = 0.0, hi = 0.0;
      if (!segment_shape_interval(Shape(part), from, to, lo, hi)) continue;
      s_enter = any ? std::min(s_enter, lo) : lo;
      s_exit = any ? std::max(s_exit, hi) : hi;
      any = true;
    }
    return any;
  }
  const Vec3 d = to - from;
  double lo = 0.0, hi = 1.0;
  const bool hit = std::visit(
      [&](const auto& s) -> bool {
        using T = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<T, Sphere>) {
          return clip_ball(from, d, Vec3::Zero(), s.radius_m, lo, hi);
        } else if constexpr (std::is_same_v<T, Box>) {
          for (int i = 0; i < 3; ++i)
            if (!clip_slab(from[i], d[i], -s.half_extents_m[i], s.half_extents_m[i], lo, hi)) return false;
          return true;
        } else if constexpr (std::is_same_v<T, Cylinder>) {
          return clip_cylinder(from, d, s.radius_m, s.half_length_m, lo, hi);
        } else if constexpr (std::is_same_v<T, Capsule>) {
          // The union of the side cylinder and the two end balls: convex, so one interval.
          double best_lo = 2.0, best_hi = -1.0;
          double l = 0.0, h = 1.0;
          if (clip_cylinder(from, d, s.radius_m, s.half_length_m, l, h)) best_lo = l, best_hi = h;
          for (const double z : {-s.half_length_m, s.half_length_m}) {
            l = 0.0, h = 1.0;
            if (clip_ball(from, d, Vec3(0.0, 0.0, z), s.radius_m, l, h)) {
              best_lo = std::min(best_lo, l);
              best_hi = std::max(best_hi, h);
            }
          }
          lo = best_lo, hi = best_hi;
          return lo <= hi;
        } else if constexpr (std::is_same_v<T, Ellipsoid>) {
          const Vec3 inv = s.radii_m.cwiseInverse();
          return clip_ball(from.cwiseProduct(inv), d.cwiseProduct(inv), Vec3::Zero(), 1.0, lo, hi);
        } else if constexpr (std::is_same_v<T, ConvexParts>) {
          return false;  // handled above
        } else {  // ConvexHull: n . x <= offset for every face plane (Cyrus-Beck).
          for (size_t f = 0; f < s.plane_normals.size(); ++f) {
            const double nd = s.plane_normals[f].dot(d);
            const double slack = s.plane_offsets_m[f] - s.plane_normals[f].dot(from);  // >= 0 inside
            if (std::abs(nd) < kTiny) {
              if (slack < 0.0) return false;
              continue;
            }
            const double t = slack / nd;
            if (nd > 0.0) hi = std::min(hi, t);
            else lo = std::max(lo, t);
            if (lo > hi) return false;
          }
          return !s.plane_normals.empty();
        }
      },
      shape);
  if (!hit || lo > hi) return false;
  s_enter = lo;
  s_exit = hi;
  return true;
}

}  // namespace graspd::engine
