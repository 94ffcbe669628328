// Exact nearest surface points of the primitive shapes and convex hulls, mass properties,
// convex hulls with qhull and mesh loading with assimp.
#include "engine/geometry/shape.hpp"

#include "engine/geometry/decomposition.hpp"
#include "engine/geometry/mesh_import.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

// qhull last (qhull_run.hpp includes it): it defines macros such as True/False.
#include "engine/geometry/qhull_run.hpp"

namespace graspd::engine {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kEps = std::numeric_limits<double>::epsilon();
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Builds the answer from o and a unit n: l = n . (x - o).
SurfacePoint make_point(const Vec3& x, const Vec3& o, const Vec3& n) {
  return {o, n, n.dot(x - o)};
}

// ---------------------------------------------------------------------------------------------
// Primitives.

SurfacePoint nearest_sphere(const Sphere& s, const Vec3& x) {
  const double r = x.norm();
  const Vec3 n = r > 0.0 ? Vec3(x / r) : Vec3::UnitZ();
  return make_point(x, s.radius_m * n, n);
}

SurfacePoint nearest_box(const Box& b, const Vec3& x) {
  const Vec3& h = b.half_extents_m;
  const Vec3 q = x.cwiseAbs();
  if ((q.array() > h.array()).any()) {  // outside: clamp
    const Vec3 o = x.cwiseMax(-h).cwiseMin(h);
    const Vec3 d = x - o;
    const double l = d.norm();
    return {o, d / l, l};
  }
  // Inside (or on the surface): the nearest face, ties to the lowest axis.
  int axis = 0;
  double best = h.x() - q.x();
  for (int i = 1; i < 3; ++i) {
    if (h[i] - q[i] < best) {
      best = h[i] - q[i];
      axis = i;
    }
  }
  const double sign = x[axis] < 0.0 ? -1.0 : 1.0;
  Vec3 o = x;
  o[axis] = sign * h[axis];
  Vec3 n = Vec3::Zero();
  n[axis] = sign;
  return {o, n, q[axis] - h[axis]};
}

SurfacePoint nearest_cylinder(const Cylinder& c, const Vec3& x) {
  const double radius = c.radius_m;
  const double half = c.half_length_m;
  const double rho = std::hypot(x.x(), x.y());
  const double ux = rho > 0.0 ? x.x() / rho : 1.0;
  const double uy = rho > 0.0 ? x.y() / rho : 0.0;
  const double az = std::abs(x.z());
  const double sz = x.z() < 0.0 ? -1.0 : 1.0;
  const bool out_side = rho > radius;
  const bool out_cap = az > half;
  if (out_side && out_cap) {  // rim region: x - o = (rho - R) u + (|z| - H) sz e_z
    const double dr = rho - radius;
    const double dz = az - half;
    const double l = std::hypot(dr, dz);
    return {Vec3(radius * ux, radius * uy, sz * half), Vec3(dr / l * ux, dr / l * uy, sz * dz / l),
            l};
  }
  const double side_gap = rho - radius;  // > 0 outside the side
  const double cap_gap = az - half;      // > 0 beyond the cap
  // Outside through the side, or inside and nearer the side than the cap.
  if (out_side || (!out_cap && side_gap >= cap_gap)) {
    return {Vec3(radius * ux, radius * uy, x.z()), Vec3(ux, uy, 0.0), side_gap};
  }
  return {Vec3(x.x(), x.y(), sz * half), Vec3(0.0, 0.0, sz), cap_gap};
}

SurfacePoint nearest_capsule(const Capsule& c, const Vec3& x) {
  const Vec3 axis_point(0.0, 0.0, std::clamp(x.z(), -c.half_length_m, c.half_length_m));
  const Vec3 d = x - axis_point;
  const double r = d.norm();
  const Vec3 n = r > 0.0 ? Vec3(d / r) : Vec3::UnitX();
  return {axis_point + c.radius_m * n, n, r - c.radius_m};
}

// ---------------------------------------------------------------------------------------------
// Ellipsoid: D. Eberly, "Distance from a Point to an Ellipse, an Ellipsoid, or a
// Hyperellipsoid". Semi-axes sorted e[0] >= ... >= e[N-1] > 0, query y[i] > 0. With
// r_i = (e_i/e_last)^2 and z_i = y_i/e_i the closest point is x_i = r_i y_i/(s + r_i), where s is
// the unique root in (-1, inf) of sum (r_i z_i/(s + r_i))^2 = 1 (inside points too).
// We solve for u = s + 1 > 0 (full relative precision when the root is near -1, i.e. inside
// points close to the plane of the larger axes). With q_i(u) = r_i z_i/(u + r_i - 1) the root
// is |q(u)| = 1. R(u) = 1/|q(u)| - 1 is increasing and concave (a power mean of exponent -2 of
// the affine (u + r_i - 1)/(r_i z_i)), so Newton's method started left of the root converges
// monotonically, and fast, since R is nearly affine. The start u0 = max(z_last, r_i z_i - r_i + 1)
// is a lower bound of the root (each q_i <= 1 there), which also keeps every q_i <= 1.

template <int N>
void ellipsoid_closest_positive(const double* e, const double* y, double* x) {
  const double e_last_sq = e[N - 1] * e[N - 1];
  std::array<double, N> num{};    // r_i z_i
  std::array<double, N> shift{};  // r_i - 1 >= 0
  double u = 0.0;
  for (int i = 0; i < N; ++i) {
    const double r = e[i] * e[i] / e_last_sq;
    num[i] = r * (y[i] / e[i]);
    shift[i] = (e[i] * e[i] - e_last_sq) / e_last_sq;
    u = std::max(u, num[i] - shift[i]);
  }
  for (int it = 0; it < 100; ++it) {
    double q_sq = 0.0;  // |q|^2
    double slope = 0.0;  // sum q_i^2/(u + shift_i) = -(d|q|/du) |q|
    for (int i = 0; i < N; ++i) {
      const double inv = 1.0 / (u + shift[i]);
      const double q = num[i] * inv;
      q_sq += q * q;
      slope += q * q * inv;
    }
    const double q_norm = std::sqrt(q_sq);
    if (q_norm <= 1.0) break;  // at the root (or past it by rounding)
    const double step = q_sq * (q_norm - 1.0) / slope;  // -R/R'
    u += step;
    if (step <= 2.0 * kEps * u) break;
  }
  for (int i = 0; i < N; ++i) {
    x[i] = i == N - 1 ? y[i] / u : (shift[i] + 1.0) * y[i] / (u + shift[i]);
  }
}

/// 2-D case, e[0] >= e[1] > 0, y >= 0.
void ellipse_closest(const double* e, const double* y, double* x) {
  if (y[1] > 0.0) {
    if (y[0] > 0.0) {
      ellipsoid_closest_positive<2>(e, y, x);
    } else {
      x[0] = 0.0;
      x[1] = e[1];
    }
    return;
  }
  const double numer = e[0] * y[0];
  const double denom = e[0] * e[0] - e[1] * e[1];
  if (numer < denom) {  // inside, near the centre: the nearest point leaves the major axis
    const double t = numer / denom;
    x[0] = e[0] * t;
    x[1] = e[1] * std::sqrt(std::max(0.0, 1.0 - t * t));
  } else {
    x[0] = e[0];
    x[1] = 0.0;
  }
}

/// 3-D case, e[0] >= e[1] >= e[2] > 0, y >= 0.
void ellipsoid_closest(const double* e, const double* y, double* x) {
  if (y[2] > 0.0) {
    if (y[1] > 0.0) {
      if (y[0] > 0.0) {
        ellipsoid_closest_positive<3>(e, y, x);
      } else {
        x[0] = 0.0;
        ellipse_closest(e + 1, y + 1, x + 1);
      }
    } else if (y[0] > 0.0) {
      const double e2[2] = {e[0], e[2]};
      const double y2[2] = {y[0], y[2]};
      double x2[2];
      ellipse_closest(e2, y2, x2);
      x[0] = x2[0];
      x[1] = 0.0;
      x[2] = x2[1];
    } else {
      x[0] = 0.0;
      x[1] = 0.0;
      x[2] = e[2];
    }
    return;
  }
  // y[2] == 0: inside near the centre the nearest point may leave the plane z = 0.
  const double denom0 = e[0] * e[0] - e[2] * e[2];
  const double denom1 = e[1] * e[1] - e[2] * e[2];
  const double numer0 = e[0] * y[0];
  const double numer1 = e[1] * y[1];
  if (numer0 < denom0 && numer1 < denom1) {
    const double t0 = numer0 / denom0;
    const double t1 = numer1 / denom1;
    const double discr = 1.0 - t0 * t0 - t1 * t1;
    if (discr > 0.0) {
      x[0] = e[0] * t0;
      x[1] = e[1] * t1;
      x[2] = e[2] * std::sqrt(discr);
      return;
    }
  }
  x[2] = 0.0;
  ellipse_closest(e, y, x);
}

SurfacePoint nearest_ellipsoid(const Ellipsoid& el, const Vec3& x) {
  const Vec3& a = el.radii_m;
  // Sort the axes by decreasing radius (stable, so equal radii keep their order and the centre
  // maps to the last of the smallest axes).
  std::array<int, 3> perm{0, 1, 2};
  if (a[perm[0]] < a[perm[1]]) std::swap(perm[0], perm[1]);
  if (a[perm[1]] < a[perm[2]]) std::swap(perm[1], perm[2]);
  if (a[perm[0]] < a[perm[1]]) std::swap(perm[0], perm[1]);
  double e[3];
  double y[3];
  double sign[3];
  for (int k = 0; k < 3; ++k) {
    e[k] = a[perm[k]];
    const double v = x[perm[k]];
    sign[k] = v < 0.0 ? -1.0 : 1.0;
    // Coordinates below 1e-280 radii are taken as 0 (keeps subnormals out of the solver; the
    // nearest point moves by less than that).
    y[k] = std::abs(v) < 1e-280 * e[k] ? 0.0 : std::abs(v);
  }
  double c[3];
  ellipsoid_closest(e, y, c);
  Vec3 o;
  Vec3 grad;
  for (int k = 0; k < 3; ++k) {
    o[perm[k]] = sign[k] * c[k];
    grad[perm[k]] = sign[k] * c[k] / (e[k] * e[k]);
  }
  return make_point(x, o, grad.normalized());
}

// ---------------------------------------------------------------------------------------------
// Convex hull.

/// Closest point of triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5). Sets
/// `interior` when the closest point lies inside the face (not on an edge or a vertex).
Vec3 closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                         bool& interior) {
  interior = false;
  const Vec3 ab = b - a;
  const Vec3 ac = c - a;
  const Vec3 ap = p - a;
  const double d1 = ab.dot(ap);
  const double d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp);
  const double d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp);
  const double d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0) {
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  }
  interior = true;
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

/// Pass 1 of nearest_hull: the plane that x is farthest in front of (inside: all distances
/// <= 0). The planes that see x (s > 0) are kept with their s on the stack (up to kMaxKept; a
/// larger hull recomputes s in pass 2): pass 2 then visits only them, in the same order.
struct PlanePass {
  static constexpr std::size_t kMaxKept = 512;
  std::array<double, kMaxKept> kept_s;
  std::array<std::uint32_t, kMaxKept> kept_k;
  bool keep = false;
  std::size_t kept = 0;
  double max_plane = -kInf;
  std::size_t max_plane_k = 0;
};

inline void farthest_plane(const ConvexHull& h, const Vec3& x, std::size_t count, PlanePass& pass) {
  pass.keep = count <= PlanePass::kMaxKept;
  for (std::size_t k = 0; k < count; ++k) {
    const double s = h.plane_normals[k].dot(x) - h.plane_offsets_m[k];
    if (s > pass.max_plane) {
      pass.max_plane = s;
      pass.max_plane_k = k;
    }
    if (pass.keep) {  // written always, kept when s > 0: no branch on the sign of s
      pass.kept_s[pass.kept] = s;
      pass.kept_k[pass.kept] = static_cast<std::uint32_t>(k);
      pass.kept += s > 0.0 ? 1 : 0;
    }
  }
}

/// Pass 2 of nearest_hull, outside: the closest point found so far over the hull's triangles.
struct NearestTriangle {
  const ConvexHull& h;
  const Vec3& x;
  bool spheres;
  double best_sq = kInf;
  double best_d = kInf;
  Vec3 best_o = Vec3::Zero();
  std::size_t best_k = 0;
  bool best_interior = false;

  void try_triangle(std::size_t k) {
    const Eigen::Vector3i& t = h.triangles[k];
    bool interior = false;
    const Vec3 o = closest_on_triangle(x, h.vertices_m[static_cast<std::size_t>(t[0])],
                                       h.vertices_m[static_cast<std::size_t>(t[1])],
                                       h.vertices_m[static_cast<std::size_t>(t[2])], interior);
    const double d_sq = (x - o).squaredNorm();
    if (d_sq < best_sq) {
      best_sq = d_sq;
      best_d = std::sqrt(d_sq);
      best_o = o;
      best_k = k;
      best_interior = interior;
    }
  }
  /// Triangle k, whose plane sees x at distance s: tested unless it cannot be nearer.
  void consider(std::size_t k, double s) {
    if (s * s >= best_sq) return;
    if (spheres) {  // the triangle is at least |x - c| - radius away
      const Eigen::Vector4d& ball = h.triangle_spheres_m[k];
      const double reach = ball[3] + best_d;
      if ((x - ball.head<3>()).squaredNorm() >= reach * reach) return;
    }
    try_triangle(k);
  }
  /// The surface point of the nearest triangle.
  SurfacePoint result() const {
    if (best_interior) {  // on a face: the exact projection onto its plane
      const Vec3& n = h.plane_normals[best_k];
      const double s = n.dot(x) - h.plane_offsets_m[best_k];
      return {x - s * n, n, s};
    }
    const Vec3 d = x - best_o;
    const double l = d.norm();
    // On an edge or a vertex. When x is so close that rounding dominates x - o, the face normal
    // (which lies in the normal cone there) is the reliable direction.
    if (!(l > 64.0 * kEps * std::max(x.lpNorm<Eigen::Infinity>(), best_o.lpNorm<Eigen::Infinity>()))) {
      return make_point(x, best_o, h.plane_normals[best_k]);
    }
    return {best_o, d / l, l};
  }
};

SurfacePoint nearest_hull(const ConvexHull& h, const Vec3& x) {
  const std::size_t count = std::min(h.triangles.size(), h.plane_normals.size());
  if (count == 0) {  // empty hull: behave like a point at the origin
    const double r = x.norm();
    return {Vec3::Zero(), r > 0.0 ? Vec3(x / r) : Vec3::UnitZ(), r};
  }
  PlanePass pass;
  farthest_plane(h, x, count, pass);
  if (pass.max_plane <= 0.0) {  // inside: the nearest plane
    const Vec3& n = h.plane_normals[pass.max_plane_k];
    return {x - pass.max_plane * n, n, pass.max_plane};
  }
  // Outside: the closest point lies on a face whose plane sees x (s > 0), at least s away.
  // Starting with the most facing triangle usually leaves nothing else to test.
  NearestTriangle search{h, x, h.triangle_spheres_m.size() == count};
  search.try_triangle(pass.max_plane_k);
  if (pass.keep) {
    for (std::size_t i = 0; i < pass.kept; ++i)
      if (pass.kept_k[i] != pass.max_plane_k) search.consider(pass.kept_k[i], pass.kept_s[i]);
  } else {
    for (std::size_t k = 0; k < count; ++k) {
      if (k == pass.max_plane_k) continue;
      const double s = h.plane_normals[k].dot(x) - h.plane_offsets_m[k];
      if (s > 0.0) search.consider(k, s);
    }
  }
  return search.result();
}

/// Volume, first moment and second moment (integral of x x^T) of a closed triangulated
/// surface, by signed tetrahedra from the vertex mean (counter-clockwise triangles seen from
/// outside give positive volume).
struct Moments {
  double volume = 0.0;
  Vec3 first = Vec3::Zero();
  Mat3 second = Mat3::Zero();
};

Moments solid_moments(const std::vector<Vec3>& vertices,
                      const std::vector<Eigen::Vector3i>& triangles) {
  Moments m;
  if (vertices.empty()) return m;
  Vec3 p = Vec3::Zero();
  for (const Vec3& v : vertices) p += v;
  p /= static_cast<double>(vertices.size());
  Vec3 first = Vec3::Zero();
  Mat3 second = Mat3::Zero();
  for (const Eigen::Vector3i& t : triangles) {
    const Vec3 a = vertices[static_cast<std::size_t>(t[0])] - p;
    const Vec3 b = vertices[static_cast<std::size_t>(t[1])] - p;
    const Vec3 c = vertices[static_cast<std::size_t>(t[2])] - p;
    const double det = a.dot(b.cross(c));  // 6 x the signed volume of tetra (p, a, b, c)
    const Vec3 sum = a + b + c;
    m.volume += det / 6.0;
    first += (det / 24.0) * sum;
    second += (det / 120.0) *
              (a * a.transpose() + b * b.transpose() + c * c.transpose() + sum * sum.transpose());
  }
  // Back to the origin: x = p + y.
  m.first = m.volume * p + first;
  m.second = m.volume * p * p.transpose() + p * first.transpose() + first * p.transpose() + second;
  return m;
}

/// Inertia of a body of `mass` whose second moment (per unit density) is `second` over `volume`.
Mat3 inertia_from_second(const Mat3& second, double volume, double mass) {
  const double density = mass / volume;
  return density * (second.trace() * Mat3::Identity() - second);
}

Mat3 diag(double xx, double yy, double zz) { return Vec3(xx, yy, zz).asDiagonal(); }


/// The points as qhull's coordinates (x, y, z each), checked finite; returns the diameter of
/// their bounding box.
double hull_input(const std::vector<Vec3>& points, std::vector<coordT>& coords) {
  if (points.size() < 4) {
    throw std::invalid_argument("convex_hull: need at least 4 points, got " +
                                std::to_string(points.size()));
  }
  if (points.size() > static_cast<std::size_t>(std::numeric_limits<int>::max() / 3)) {
    throw std::invalid_argument("convex_hull: too many points");
  }
  Vec3 lo = points.front();
  Vec3 hi = points.front();
  coords.reserve(points.size() * 3);
  for (const Vec3& p : points) {
    if (!p.allFinite()) throw std::invalid_argument("convex_hull: non-finite point");
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
    coords.insert(coords.end(), {p.x(), p.y(), p.z()});
  }
  const double diameter = (hi - lo).norm();
  if (!(diameter > 0.0)) {
    throw std::invalid_argument("convex_hull: degenerate input (all points coincide)");
  }
  return diameter;
}

/// Adds qhull's triangle `facet` to `hull` (counter-clockwise seen from outside), unless it has
/// zero area; `remap` takes an input point to its hull vertex (-1: not yet one).
void add_hull_facet(qhT* qh, facetT* facet, const std::vector<Vec3>& points, double min_area2,
                    std::vector<int>& remap, std::vector<int>* source, ConvexHull& hull) {
  std::array<Vec3, 3> corner;
  std::array<int, 3> id{};
  int n_vertices = 0;
  vertexT* vertex = nullptr;
  vertexT** vertexp = nullptr;
  FOREACHvertex_(facet->vertices) {
    if (n_vertices < 3) {
      id[static_cast<std::size_t>(n_vertices)] = qh_pointid(qh, vertex->point);
    }
    ++n_vertices;
  }
  if (n_vertices != 3) return;  // cannot happen with 'Qt'
  for (std::size_t i = 0; i < 3; ++i) corner[i] = points[static_cast<std::size_t>(id[i])];
  const Vec3 normal(facet->normal[0], facet->normal[1], facet->normal[2]);
  const Vec3 cross = (corner[1] - corner[0]).cross(corner[2] - corner[0]);
  if (cross.norm() <= min_area2) return;  // zero-area triangle from the triangulation
  if (cross.dot(normal) < 0.0) std::swap(id[1], id[2]);
  Eigen::Vector3i tri;
  for (std::size_t i = 0; i < 3; ++i) {
    int& slot = remap[static_cast<std::size_t>(id[i])];
    if (slot < 0) {
      slot = static_cast<int>(hull.vertices_m.size());
      hull.vertices_m.push_back(points[static_cast<std::size_t>(id[i])]);
      if (source != nullptr) source->push_back(id[i]);
    }
    tri[static_cast<int>(i)] = slot;
  }
  hull.triangles.push_back(tri);
  hull.plane_normals.push_back(normal.normalized());
  hull.plane_offsets_m.push_back(-facet->offset / normal.norm());
}

/// A bounding sphere of each triangle (nearest_hull's pruning), inflated against rounding.
void add_triangle_spheres(double diameter, ConvexHull& hull) {
  for (const Eigen::Vector3i& t : hull.triangles) {
    const Vec3& a = hull.vertices_m[static_cast<std::size_t>(t[0])];
    const Vec3& b = hull.vertices_m[static_cast<std::size_t>(t[1])];
    const Vec3& c = hull.vertices_m[static_cast<std::size_t>(t[2])];
    const Vec3 centre = (a + b + c) / 3.0;
    const double radius = std::sqrt(std::max(
        {(a - centre).squaredNorm(), (b - centre).squaredNorm(), (c - centre).squaredNorm()}));
    // Inflated against rounding: the sphere must contain the triangle.
    hull.triangle_spheres_m.emplace_back(centre.x(), centre.y(), centre.z(),
                                         radius * (1.0 + 1e-9) + 1e-15 * diameter);
  }
}

/// Convex hull; `source` receives, for each hull vertex, its index in `points`.
ConvexHull convex_hull_impl(const std::vector<Vec3>& points, std::vector<int>* source) {
  std::vector<coordT> coords;
  const double diameter = hull_input(points, coords);

  QhullRun run;
  qhT* qh = run.qh();
  char options[] = "qhull Qt";
  const int exit_code = qh_new_qhull(qh, 3, static_cast<int>(points.size()), coords.data(),
                                     False, options, nullptr, run.err());
  if (exit_code != 0) {
    const std::string detail = run.first_error_line();
    throw std::invalid_argument(
        "convex_hull: degenerate input (coplanar or too few distinct points); qhull: " +
        (detail.empty() ? "exit code " + std::to_string(exit_code) : detail));
  }

  ConvexHull hull;
  std::vector<int> remap(points.size(), -1);
  const double min_area2 = 1e-24 * diameter * diameter;  // |cross| of a degenerate triangle
  facetT* facet = nullptr;
  FORALLfacets {
    if (facet->upperdelaunay) continue;
    add_hull_facet(qh, facet, points, min_area2, remap, source, hull);
  }
  add_triangle_spheres(diameter, hull);
  const double volume = solid_moments(hull.vertices_m, hull.triangles).volume;
  if (hull.triangles.size() < 4 || !(volume > 1e-10 * diameter * diameter * diameter)) {
    throw std::invalid_argument("convex_hull: degenerate input (the points are (nearly) coplanar)");
  }
  return hull;
}

double hull_volume(const ConvexHull& h) { return solid_moments(h.vertices_m, h.triangles).volume; }

/// Whether x lies deeper than `depth_m` inside every plane of h (the largest plane distance, a
/// lower bound of the signed distance, is below -depth_m), stopping at the first plane that it
/// does not.
bool deep_inside_hull(const ConvexHull& h, const Vec3& x, double depth_m) {
  for (std::size_t k = 0; k < h.plane_normals.size(); ++k)
    if (h.plane_normals[k].dot(x) - h.plane_offsets_m[k] >= -depth_m) return false;
  return true;
}

/// Whether the probe point lies inside part j of c, deeper than `depth_m`: parts whose bounding
/// sphere (when c has them) does not hold the probe are answered without their planes.
bool probe_inside_part(const ConvexParts& c, std::size_t j, const Vec3& probe, double depth_m) {
  if (c.part_spheres_m.size() == c.parts.size()) {
    const Eigen::Vector4d& ball = c.part_spheres_m[j];
    if ((probe - ball.head<3>()).squaredNorm() > ball[3] * ball[3]) return false;  // outside the sphere, so the part
  }
  return deep_inside_hull(c.parts[j], probe, depth_m);
}

}  // namespace

SurfacePoint nearest_surface_point_parts(const ConvexParts& c, const Vec3& x) {
  const std::size_t n = c.parts.size();
  if (n == 0) return nearest_hull(c.hull, x);
  const bool spheres = c.part_spheres_m.size() == n;
  // Outside every part: the nearest point over the parts (a part's sphere skips it when even
  // its sphere is farther than the best so far).
  SurfacePoint best;
  best.signed_distance_m = kInf;
  bool inside_any = false;
  for (std::size_t i = 0; i < n; ++i) {
    if (spheres && best.signed_distance_m < kInf) {
      const Eigen::Vector4d& ball = c.part_spheres_m[i];
      if ((x - ball.head<3>()).norm() - ball[3] >= best.signed_distance_m) continue;
    }
    const SurfacePoint sp = nearest_hull(c.parts[i], x);
    if (sp.signed_distance_m <= 0.0) inside_any = true;
    if (sp.signed_distance_m < best.signed_distance_m) best = sp;
  }
  if (!inside_any) return best;
  // Inside: the nearest point of the parts' triangles that lies on the union's surface, i.e.
  // just outside it along the face normal lies in no other part (a cut face between two parts
  // is not the surface, an edge where two parts meet is). It is at least as far as the deepest
  // part's nearest face. That part's answer (the union's signed-distance bound) when none
  // qualifies.
  const double size_m = std::max(bounding_radius_m(c.hull), 1e-9);
  const double epsilon = 1e-7 * size_m;
  double best_d = kInf;
  SurfacePoint surface = best;
  for (std::size_t i = 0; i < n; ++i) {
    const ConvexHull& part = c.parts[i];
    const bool spheres_ok = part.triangle_spheres_m.size() == part.triangles.size();
    for (std::size_t k = 0; k < part.triangles.size() && k < part.plane_normals.size(); ++k) {
      if (spheres_ok) {
        const Eigen::Vector4d& ball = part.triangle_spheres_m[k];
        if ((x - ball.head<3>()).norm() - ball[3] >= best_d) continue;
      }
      const Eigen::Vector3i& t = part.triangles[k];
      bool interior = false;
      const Vec3 o = closest_on_triangle(x, part.vertices_m[static_cast<std::size_t>(t[0])],
                                         part.vertices_m[static_cast<std::size_t>(t[1])],
                                         part.vertices_m[static_cast<std::size_t>(t[2])], interior);
      const double d = (x - o).norm();
      if (d >= best_d) continue;
      const Vec3 probe = o + epsilon * part.plane_normals[k];
      bool covered = false;
      for (std::size_t j = 0; j < n && !covered; ++j)
        covered = j != i && probe_inside_part(c, j, probe, 0.5 * epsilon);
      if (covered) continue;
      best_d = d;
      const Vec3 normal = interior || d <= epsilon ? part.plane_normals[k] : Vec3((o - x) / d);
      surface = {o, normal, normal.dot(x - o)};
    }
  }
  return surface;
}

// -----------------------------------------------------------------------------------------------

SurfacePoint nearest_surface_point(const Shape& shape, const Vec3& x_m) {
  struct Visitor {
    const Vec3& x;
    SurfacePoint operator()(const Sphere& s) const { return nearest_sphere(s, x); }
    SurfacePoint operator()(const Box& b) const { return nearest_box(b, x); }
    SurfacePoint operator()(const Cylinder& c) const { return nearest_cylinder(c, x); }
    SurfacePoint operator()(const Capsule& c) const { return nearest_capsule(c, x); }
    SurfacePoint operator()(const Ellipsoid& e) const { return nearest_ellipsoid(e, x); }
    SurfacePoint operator()(const ConvexHull& h) const { return nearest_hull(h, x); }
    SurfacePoint operator()(const ConvexParts& c) const { return nearest_surface_point_parts(c, x); }
  };
  return std::visit(Visitor{x_m}, shape);
}

double volume_m3(const Shape& shape) {
  struct Visitor {
    double operator()(const Sphere& s) const {
      return 4.0 / 3.0 * kPi * s.radius_m * s.radius_m * s.radius_m;
    }
    double operator()(const Box& b) const { return 8.0 * b.half_extents_m.prod(); }
    double operator()(const Cylinder& c) const {
      return kPi * c.radius_m * c.radius_m * 2.0 * c.half_length_m;
    }
    double operator()(const Capsule& c) const {
      const double r = c.radius_m;
      return kPi * r * r * (2.0 * c.half_length_m + 4.0 / 3.0 * r);
    }
    double operator()(const Ellipsoid& e) const { return 4.0 / 3.0 * kPi * e.radii_m.prod(); }
    double operator()(const ConvexHull& h) const { return hull_volume(h); }
    double operator()(const ConvexParts& c) const { return c.volume_m3; }
  };
  return std::visit(Visitor{}, shape);
}

Mat3 inertia_kg_m2(const Shape& shape, double mass_kg) {
  struct Visitor {
    double m;
    Mat3 operator()(const Sphere& s) const {
      const double i = 0.4 * m * s.radius_m * s.radius_m;
      return diag(i, i, i);
    }
    Mat3 operator()(const Box& b) const {
      const Vec3 h2 = b.half_extents_m.cwiseProduct(b.half_extents_m);
      return diag(m / 3.0 * (h2.y() + h2.z()), m / 3.0 * (h2.x() + h2.z()),
                  m / 3.0 * (h2.x() + h2.y()));
    }
    Mat3 operator()(const Cylinder& c) const {
      const double r2 = c.radius_m * c.radius_m;
      const double h2 = c.half_length_m * c.half_length_m;
      const double t = m * (r2 / 4.0 + h2 / 3.0);
      return diag(t, t, m * r2 / 2.0);
    }
    Mat3 operator()(const Capsule& c) const {
      // Cylinder of length 2h plus two hemispheres (centroid 3r/8 from their flat faces).
      const double r = c.radius_m;
      const double h = c.half_length_m;
      const double v_cyl = kPi * r * r * 2.0 * h;
      const double v_sph = 4.0 / 3.0 * kPi * r * r * r;
      const double m_cyl = m * v_cyl / (v_cyl + v_sph);
      const double m_sph = m - m_cyl;
      const double axial = m_cyl * r * r / 2.0 + m_sph * 0.4 * r * r;
      const double transverse =
          m_cyl * (r * r / 4.0 + h * h / 3.0) + m_sph * (0.4 * r * r + h * h + 0.75 * h * r);
      return diag(transverse, transverse, axial);
    }
    Mat3 operator()(const Ellipsoid& e) const {
      const Vec3 a2 = e.radii_m.cwiseProduct(e.radii_m);
      return diag(m / 5.0 * (a2.y() + a2.z()), m / 5.0 * (a2.x() + a2.z()),
                  m / 5.0 * (a2.x() + a2.y()));
    }
    Mat3 operator()(const ConvexHull& h) const {
      const Moments mo = solid_moments(h.vertices_m, h.triangles);
      if (!(mo.volume > 0.0)) return Mat3::Zero();
      return inertia_from_second(mo.second, mo.volume, m);
    }
    Mat3 operator()(const ConvexParts& c) const {
      if (!(c.volume_m3 > 0.0)) return Mat3::Zero();
      return inertia_from_second(c.second_moment_m5, c.volume_m3, m);
    }
  };
  return std::visit(Visitor{mass_kg}, shape);
}

double bounding_radius_m(const Shape& shape) {
  struct Visitor {
    double operator()(const Sphere& s) const { return s.radius_m; }
    double operator()(const Box& b) const { return b.half_extents_m.norm(); }
    double operator()(const Cylinder& c) const { return std::hypot(c.radius_m, c.half_length_m); }
    double operator()(const Capsule& c) const { return c.half_length_m + c.radius_m; }
    double operator()(const Ellipsoid& e) const { return e.radii_m.maxCoeff(); }
    double operator()(const ConvexHull& h) const {
      double r2 = 0.0;
      for (const Vec3& v : h.vertices_m) r2 = std::max(r2, v.squaredNorm());
      return std::sqrt(r2);
    }
    double operator()(const ConvexParts& c) const { return (*this)(c.hull); }
  };
  return std::visit(Visitor{}, shape);
}

double characteristic_radius_m(const Shape& shape) {
  struct Visitor {
    double operator()(const Sphere& s) const { return s.radius_m; }
    double operator()(const Box& b) const { return b.half_extents_m.mean(); }
    double operator()(const Cylinder& c) const {
      return (2.0 * c.radius_m + c.half_length_m) / 3.0;
    }
    double operator()(const Capsule& c) const {
      return (3.0 * c.radius_m + c.half_length_m) / 3.0;
    }
    double operator()(const Ellipsoid& e) const { return e.radii_m.mean(); }
    double operator()(const ConvexHull& h) const {
      return std::cbrt(3.0 * std::max(0.0, hull_volume(h)) / (4.0 * kPi));
    }
    /// The size of the whole (its hull), which is what a hand spans.
    double operator()(const ConvexParts& c) const { return (*this)(c.hull); }
  };
  return std::visit(Visitor{}, shape);
}

ConvexHull convex_hull(const std::vector<Vec3>& points_m) {
  return convex_hull_impl(points_m, nullptr);
}

namespace {

/// Subtracts `c` from every vertex of the hull, keeping its planes and spheres.
void shift_hull(ConvexHull& hull, const Vec3& c) {
  for (Vec3& v : hull.vertices_m) v -= c;
  for (std::size_t k = 0; k < hull.plane_offsets_m.size() && k < hull.plane_normals.size(); ++k) {
    hull.plane_offsets_m[k] -= hull.plane_normals[k].dot(c);
  }
  for (Eigen::Vector4d& ball : hull.triangle_spheres_m) ball.head<3>() -= c;
}

}  // namespace

Vec3 centre_hull(ConvexHull& hull) {
  const Moments m = solid_moments(hull.vertices_m, hull.triangles);
  if (!(m.volume > 0.0)) return Vec3::Zero();
  const Vec3 c = m.first / m.volume;
  shift_hull(hull, c);
  return c;
}

const char* shape_kind(const Shape& shape) {
  struct Visitor {
    const char* operator()(const Sphere&) const { return "sphere"; }
    const char* operator()(const Box&) const { return "box"; }
    const char* operator()(const Cylinder&) const { return "cylinder"; }
    const char* operator()(const Capsule&) const { return "capsule"; }
    const char* operator()(const Ellipsoid&) const { return "ellipsoid"; }
    const char* operator()(const ConvexHull&) const { return "mesh"; }
    const char* operator()(const ConvexParts&) const { return "mesh"; }
  };
  return std::visit(Visitor{}, shape);
}

// -----------------------------------------------------------------------------------------------
// Mesh loading.

namespace {

bool lex_less(const Vec3& a, const Vec3& b) {
  if (a.x() != b.x()) return a.x() < b.x();
  if (a.y() != b.y()) return a.y() < b.y();
  return a.z() < b.z();
}

/// Welds vertices with identical coordinates: returns, per vertex, the id of its position.
std::vector<int> weld_by_position(const std::vector<Vec3>& vertices) {
  std::vector<int> order(vertices.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return lex_less(vertices[static_cast<std::size_t>(a)], vertices[static_cast<std::size_t>(b)]);
  });
  std::vector<int> id(vertices.size(), 0);
  int next = -1;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const auto i = static_cast<std::size_t>(order[k]);
    if (k == 0 || vertices[static_cast<std::size_t>(order[k - 1])] != vertices[i]) ++next;
    id[i] = next;
  }
  return id;
}

/// True when every directed edge of the (welded) triangles occurs once and its reverse once:
/// a closed, consistently oriented surface.
bool is_closed_oriented(const std::vector<Eigen::Vector3i>& triangles, const std::vector<int>& id) {
  std::vector<std::pair<int, int>> edges;
  edges.reserve(triangles.size() * 3);
  for (const Eigen::Vector3i& t : triangles) {
    const int a = id[static_cast<std::size_t>(t[0])];
    const int b = id[static_cast<std::size_t>(t[1])];
    const int c = id[static_cast<std::size_t>(t[2])];
    if (a == b || b == c || c == a) continue;  // collapsed triangle: no area
    edges.emplace_back(a, b);
    edges.emplace_back(b, c);
    edges.emplace_back(c, a);
  }
  if (edges.empty()) return false;
  std::sort(edges.begin(), edges.end());
  if (std::adjacent_find(edges.begin(), edges.end()) != edges.end()) return false;
  for (const auto& [a, b] : edges) {
    if (!std::binary_search(edges.begin(), edges.end(), std::make_pair(b, a))) return false;
  }
  return true;
}

/// The welded mesh (each position once) with its non-collapsed triangles.
void welded_mesh(const std::vector<Vec3>& vertices, const std::vector<Eigen::Vector3i>& triangles,
                 const std::vector<int>& weld, std::vector<Vec3>& points, std::vector<Eigen::Vector3i>& faces) {
  int count = 0;
  for (const int id : weld) count = std::max(count, id + 1);
  points.assign(static_cast<std::size_t>(count), Vec3::Zero());
  for (std::size_t i = 0; i < vertices.size(); ++i) points[static_cast<std::size_t>(weld[i])] = vertices[i];
  for (const Eigen::Vector3i& t : triangles) {
    const Eigen::Vector3i w(weld[static_cast<std::size_t>(t[0])], weld[static_cast<std::size_t>(t[1])],
                            weld[static_cast<std::size_t>(t[2])]);
    if (w[0] != w[1] && w[1] != w[2] && w[2] != w[0]) faces.push_back(w);
  }
}

/// A closed non-convex mesh: its convex parts, and every frame moved to the mesh's own centroid
/// (the centre of gravity of the solid, which is not its hull's). An open mesh, or one HACD
/// cannot decompose, keeps its hull and says why in decomposition_error.
void decompose_loaded_mesh(LoadedMesh& out, const std::vector<int>& weld) {
  if (!out.was_closed) {
    out.decomposition_error = "the mesh is not closed (its inside is undefined)";
    return;
  }
  std::vector<Vec3> points;
  std::vector<Eigen::Vector3i> faces;
  welded_mesh(out.render_vertices_m, out.render_triangles, weld, points, faces);
  try {
    out.parts = make_convex_parts(convex_decomposition(points, faces));
  } catch (const std::exception& e) {
    out.parts = ConvexParts{};
    out.decomposition_error = e.what();
    return;
  }
  const Moments about_hull = solid_moments(points, faces);
  const Vec3 c = about_hull.first / about_hull.volume;
  shift_hull(out.hull, c);
  shift_hull(out.parts.hull, c);
  for (ConvexHull& part : out.parts.parts) shift_hull(part, c);
  for (Eigen::Vector4d& ball : out.parts.part_spheres_m) ball.head<3>() -= c;
  for (Vec3& v : out.render_vertices_m) v -= c;
  for (Vec3& v : points) v -= c;
  out.centroid_offset_m += c;
  const Moments m = solid_moments(points, faces);
  const double orientation = m.volume < 0.0 ? -1.0 : 1.0;  // an inside-out mesh: the same solid
  out.parts.volume_m3 = orientation * m.volume;
  out.parts.second_moment_m5 = orientation * m.second;
}

std::runtime_error mesh_error(const std::string& path, const std::string& what) {
  return std::runtime_error(path + ": " + what);
}

/// The imported triangles, scaled, and checked: every coordinate finite.
void scale_triangles(MeshTriangles&& imported, double scale, const std::string& path, LoadedMesh& out) {
  if (imported.triangles.empty()) throw mesh_error(path, "no triangles in the file");
  const auto vertex_count = static_cast<long long>(imported.vertices.size());
  for (const Eigen::Vector3i& t : imported.triangles) {
    if (t.minCoeff() < 0 || t.maxCoeff() >= vertex_count) throw mesh_error(path, "a triangle refers to a missing vertex");
  }
  out.render_triangles = std::move(imported.triangles);
  out.render_vertices_m.reserve(imported.vertices.size());
  for (std::size_t vi = 0; vi < imported.vertices.size(); ++vi) {
    const Vec3 p = scale * imported.vertices[vi];
    if (!p.allFinite()) throw mesh_error(path, "non-finite vertex coordinate (vertex " + std::to_string(vi) + ")");
    out.render_vertices_m.push_back(p);
  }
}

/// The vertices that triangles use (1) and the others (0).
std::vector<char> used_vertices(const LoadedMesh& out) {
  std::vector<char> used(out.render_vertices_m.size(), 0);
  for (const Eigen::Vector3i& t : out.render_triangles) {
    for (int i = 0; i < 3; ++i) used[static_cast<std::size_t>(t[i])] = 1;
  }
  return used;
}

/// The hull of the used vertices, centred on its centroid (the vertices with it); returns, for
/// each hull vertex, the mesh vertex it came from.
std::vector<int> hull_of_used(const std::vector<char>& used, const std::string& path, LoadedMesh& out) {
  std::vector<Vec3>& vertices = out.render_vertices_m;
  std::vector<Vec3> points;
  std::vector<int> point_vertex;
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    if (used[i] != 0) {
      points.push_back(vertices[i]);
      point_vertex.push_back(static_cast<int>(i));
    }
  }
  std::vector<int> hull_source;
  try {
    out.hull = convex_hull_impl(points, &hull_source);
  } catch (const std::invalid_argument& e) {
    throw mesh_error(path, std::string("degenerate mesh (flat, or fewer than 4 distinct points): ") + e.what());
  }
  out.centroid_offset_m = centre_hull(out.hull);
  for (Vec3& v : vertices) v -= out.centroid_offset_m;
  for (int& s : hull_source) s = point_vertex[static_cast<std::size_t>(s)];
  return hull_source;
}

/// Whether the mesh lies on its hull's surface: every used vertex that is not a hull vertex (by
/// position), and every triangle's centroid (to 0.1% of the size: a non-planar quad of a
/// tessellated curved surface may bend in by less; an inner wall whose corners all lie on hull
/// faces, an L's inner corner on its top and bottom faces, is caught here, open or closed).
bool on_hull_surface(const LoadedMesh& out, const std::vector<char>& used, const std::vector<int>& weld,
                     const std::vector<int>& hull_vertex_source) {
  const std::vector<Vec3>& vertices = out.render_vertices_m;
  std::vector<char> on_hull_vertex(vertices.size(), 0);
  {
    std::vector<char> hull_position(vertices.size(), 0);
    for (const int v : hull_vertex_source) hull_position[static_cast<std::size_t>(weld[static_cast<std::size_t>(v)])] = 1;
    for (std::size_t i = 0; i < vertices.size(); ++i) {
      on_hull_vertex[i] = hull_position[static_cast<std::size_t>(weld[i])];
    }
  }
  const double tolerance = 1e-6 * bounding_radius_m(out.hull);
  const auto on_surface_at = [&](const Vec3& x_m, double tolerance_m) {
    double max_plane = -kInf;
    for (std::size_t k = 0; k < out.hull.plane_normals.size(); ++k)
      max_plane = std::max(max_plane, out.hull.plane_normals[k].dot(x_m) - out.hull.plane_offsets_m[k]);
    return max_plane >= -tolerance_m;
  };
  bool on_surface = true;
  for (std::size_t i = 0; i < vertices.size() && on_surface; ++i) {
    if (used[i] == 0 || on_hull_vertex[i] != 0) continue;
    on_surface = on_surface_at(vertices[i], tolerance);
  }
  const double face_tolerance = 1e-3 * bounding_radius_m(out.hull);
  for (std::size_t t = 0; t < out.render_triangles.size() && on_surface; ++t) {
    const Eigen::Vector3i& tri = out.render_triangles[t];
    on_surface = on_surface_at((vertices[static_cast<std::size_t>(tri[0])] + vertices[static_cast<std::size_t>(tri[1])] +
                                vertices[static_cast<std::size_t>(tri[2])]) / 3.0, face_tolerance);
  }
  return on_surface;
}

}  // namespace

LoadedMesh load_mesh(const std::string& path, double scale, bool decompose, const MeshImportLimits& import_limits) {
  if (!(std::isfinite(scale) && scale > 0.0)) throw mesh_error(path, "the scale must be positive and finite");
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw mesh_error(path, "file not found");
  if (!std::filesystem::is_regular_file(path, ec)) throw mesh_error(path, "not a regular file");

  MeshTriangles imported;
  try {
    imported = import_mesh(path, import_limits);
  } catch (const std::exception& e) {
    throw mesh_error(path, e.what());
  }
  return mesh_from_triangles(std::move(imported), scale, decompose, path);
}

LoadedMesh mesh_from_triangles(MeshTriangles triangles, double scale, bool decompose, const std::string& path) {
  if (!(std::isfinite(scale) && scale > 0.0)) throw mesh_error(path, "the scale must be positive and finite");
  LoadedMesh out;
  scale_triangles(std::move(triangles), scale, path, out);
  const std::vector<char> used = used_vertices(out);
  const std::vector<int> hull_vertex_source = hull_of_used(used, path, out);

  // Convexity: the mesh lies on the hull's surface and, when it is closed, fills the hull.
  const std::vector<int> weld = weld_by_position(out.render_vertices_m);
  const bool on_surface = on_hull_surface(out, used, weld, hull_vertex_source);
  out.was_closed = is_closed_oriented(out.render_triangles, weld);
  out.hull_volume_ratio = 1.0;
  if (out.was_closed) {
    const double mesh_volume = std::abs(solid_moments(out.render_vertices_m, out.render_triangles).volume);
    out.hull_volume_ratio = mesh_volume / hull_volume(out.hull);
  }
  out.was_convex = on_surface && (!out.was_closed || out.hull_volume_ratio > 0.999);
  if (decompose && !out.was_convex) decompose_loaded_mesh(out, weld);
  return out;
}

}  // namespace graspd::engine
