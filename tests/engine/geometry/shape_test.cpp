// Tests of the shapes: exact nearest surface points against brute force over dense surface
// samplings, signed-distance properties, mass properties, qhull hulls and mesh loading.
#include "engine/geometry/shape.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

// Heap allocations of this test binary, to check that the queries do not allocate.
namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace graspd::engine {
namespace {

constexpr double kPi = std::numbers::pi;

// ----------------------------------------------------------------------------------------------
// Independent descriptions of the shapes (not using the code under test).

/// Implicit function, < 0 inside, 0 on the surface (metres for all but the ellipsoid, whose
/// value is scaled by its smallest radius so that it is of the order of a distance near the
/// surface).
double implicit(const Shape& shape, const Vec3& p) {
  if (const auto* s = std::get_if<Sphere>(&shape)) return p.norm() - s->radius_m;
  if (const auto* b = std::get_if<Box>(&shape)) {
    return (p.cwiseAbs() - b->half_extents_m).maxCoeff();
  }
  if (const auto* c = std::get_if<Cylinder>(&shape)) {
    return std::max(std::hypot(p.x(), p.y()) - c->radius_m, std::abs(p.z()) - c->half_length_m);
  }
  if (const auto* c = std::get_if<Capsule>(&shape)) {
    const Vec3 a(0, 0, std::clamp(p.z(), -c->half_length_m, c->half_length_m));
    return (p - a).norm() - c->radius_m;
  }
  if (const auto* e = std::get_if<Ellipsoid>(&shape)) {
    return (std::sqrt(p.cwiseQuotient(e->radii_m).squaredNorm()) - 1.0) * e->radii_m.minCoeff();
  }
  const auto& h = std::get<ConvexHull>(shape);
  double m = -1e300;
  for (std::size_t k = 0; k < h.plane_normals.size(); ++k) {
    m = std::max(m, h.plane_normals[k].dot(p) - h.plane_offsets_m[k]);
  }
  return m;
}

/// Points on the surface and an upper bound on the distance from any surface point to the
/// nearest sample (the largest diagonal of a parameter cell).
struct Sampling {
  std::vector<Vec3> points;
  double resolution_m = 0.0;

  /// Adds the image of an (nu+1) x (nv+1) grid of [0,1]^2 under `f`.
  void add_grid(int nu, int nv, const std::function<Vec3(double, double)>& f) {
    std::vector<Vec3> grid;
    grid.reserve(static_cast<std::size_t>((nu + 1) * (nv + 1)));
    for (int i = 0; i <= nu; ++i) {
      for (int j = 0; j <= nv; ++j) grid.push_back(f(double(i) / nu, double(j) / nv));
    }
    const auto at = [&](int i, int j) -> const Vec3& {
      return grid[static_cast<std::size_t>(i * (nv + 1) + j)];
    };
    for (int i = 0; i < nu; ++i) {
      for (int j = 0; j < nv; ++j) {
        resolution_m = std::max({resolution_m, (at(i, j) - at(i + 1, j + 1)).norm(),
                                 (at(i + 1, j) - at(i, j + 1)).norm()});
      }
    }
    points.insert(points.end(), grid.begin(), grid.end());
  }

  double min_distance(const Vec3& x) const {
    double best = 1e300;
    for (const Vec3& p : points) best = std::min(best, (p - x).squaredNorm());
    return std::sqrt(best);
  }
};

Vec3 on_sphere(double u, double v) {
  const double t = kPi * u;
  const double p = 2.0 * kPi * v;
  return {std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t)};
}

Sampling sample_surface(const Shape& shape, double density = 1.0) {
  const auto k = [density](int n) { return std::max(4, static_cast<int>(n * density)); };
  Sampling s;
  if (const auto* sp = std::get_if<Sphere>(&shape)) {
    const double r = sp->radius_m;
    s.add_grid(k(300), k(600), [r](double u, double v) { return Vec3(r * on_sphere(u, v)); });
  } else if (const auto* b = std::get_if<Box>(&shape)) {
    const Vec3 h = b->half_extents_m;
    for (int axis = 0; axis < 3; ++axis) {
      for (const double sign : {-1.0, 1.0}) {
        const int i1 = (axis + 1) % 3;
        const int i2 = (axis + 2) % 3;
        s.add_grid(k(200), k(200), [=](double u, double v) {
          Vec3 p;
          p[axis] = sign * h[axis];
          p[i1] = (2 * u - 1) * h[i1];
          p[i2] = (2 * v - 1) * h[i2];
          return p;
        });
      }
    }
  } else if (const auto* c = std::get_if<Cylinder>(&shape)) {
    const double r = c->radius_m;
    const double hl = c->half_length_m;
    s.add_grid(k(200), k(600), [=](double u, double v) {
      return Vec3(r * std::cos(2 * kPi * v), r * std::sin(2 * kPi * v), (2 * u - 1) * hl);
    });
    for (const double sign : {-1.0, 1.0}) {
      s.add_grid(k(100), k(600), [=](double u, double v) {
        return Vec3(r * u * std::cos(2 * kPi * v), r * u * std::sin(2 * kPi * v), sign * hl);
      });
    }
  } else if (const auto* c = std::get_if<Capsule>(&shape)) {
    const double r = c->radius_m;
    const double hl = c->half_length_m;
    s.add_grid(k(200), k(600), [=](double u, double v) {
      return Vec3(r * std::cos(2 * kPi * v), r * std::sin(2 * kPi * v), (2 * u - 1) * hl);
    });
    for (const double sign : {-1.0, 1.0}) {
      s.add_grid(k(150), k(600), [=](double u, double v) {
        Vec3 p = r * on_sphere(0.5 * u, v);
        p.z() = sign * (hl + p.z());
        return p;
      });
    }
  } else if (const auto* e = std::get_if<Ellipsoid>(&shape)) {
    const Vec3 a = e->radii_m;
    s.add_grid(k(300), k(600), [a](double u, double v) { return Vec3(a.cwiseProduct(on_sphere(u, v))); });
  } else {
    const auto& h = std::get<ConvexHull>(shape);
    for (const Eigen::Vector3i& t : h.triangles) {
      const Vec3 a = h.vertices_m[static_cast<std::size_t>(t[0])];
      const Vec3 b = h.vertices_m[static_cast<std::size_t>(t[1])];
      const Vec3 c = h.vertices_m[static_cast<std::size_t>(t[2])];
      const int n = std::max(8, static_cast<int>(std::ceil(std::max((b - a).norm(), (c - a).norm()) / 4e-4)));
      s.add_grid(k(n), k(n), [=](double u, double v) { return Vec3(a + u * (b - a) + u * v * (c - b)); });
    }
  }
  return s;
}

/// Random points: `n` strictly inside and `n` outside (up to 1.6 bounding radii away).
std::vector<Vec3> random_points(const Shape& shape, int n, unsigned seed, bool inside) {
  std::mt19937 rng(seed);
  const double r = bounding_radius_m(shape);
  std::uniform_real_distribution<double> u(-1.6 * r, 1.6 * r);
  std::vector<Vec3> out;
  while (static_cast<int>(out.size()) < n) {
    const Vec3 p(u(rng), u(rng), u(rng));
    const double f = implicit(shape, p);
    if (inside ? f < -1e-9 : f > 1e-9) out.push_back(p);
  }
  return out;
}

ConvexHull box_hull(const Vec3& h, const Vec3& shift = Vec3::Zero()) {
  std::vector<Vec3> corners;
  for (const double x : {-1.0, 1.0}) {
    for (const double y : {-1.0, 1.0}) {
      for (const double z : {-1.0, 1.0}) corners.push_back(shift + Vec3(x, y, z).cwiseProduct(h));
    }
  }
  return convex_hull(corners);
}

std::vector<Vec3> fibonacci_sphere(int n, double r) {
  std::vector<Vec3> p;
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n;
    const double rho = std::sqrt(1.0 - z * z);
    p.emplace_back(r * rho * std::cos(golden * i), r * rho * std::sin(golden * i), r * z);
  }
  return p;
}

ConvexHull random_hull() {
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Vec3> p;
  for (int i = 0; i < 60; ++i) {
    Vec3 v(g(rng), g(rng), g(rng));
    p.push_back(Vec3(0.04, 0.03, 0.02).cwiseProduct(v.normalized()) * (0.7 + 0.3 * std::abs(g(rng))));
  }
  ConvexHull h = convex_hull(p);
  centre_hull(h);
  return h;
}

struct NamedShape {
  const char* name;
  Shape shape;
};

std::vector<NamedShape> all_shapes() {
  return {
      {"sphere", Sphere{0.03}},
      {"box", Box{Vec3(0.03, 0.02, 0.045)}},
      {"cylinder", Cylinder{0.025, 0.04}},
      {"flat_cylinder", Cylinder{0.04, 0.01}},
      {"capsule", Capsule{0.02, 0.03}},
      {"ellipsoid", Ellipsoid{Vec3(0.04, 0.03, 0.02)}},
      {"ellipsoid_permuted", Ellipsoid{Vec3(0.02, 0.045, 0.03)}},
      {"spheroid_oblate", Ellipsoid{Vec3(0.04, 0.04, 0.015)}},
      {"spheroid_prolate", Ellipsoid{Vec3(0.02, 0.05, 0.02)}},
      {"ellipsoid_sphere", Ellipsoid{Vec3(0.03, 0.03, 0.03)}},
      {"ellipsoid_needle", Ellipsoid{Vec3(0.002, 0.05, 0.004)}},
      {"box_hull", box_hull(Vec3(0.03, 0.02, 0.045))},
      {"random_hull", random_hull()},
  };
}

/// Checks the invariants of one answer and returns it.
SurfacePoint check_answer(const NamedShape& s, const Vec3& x) {
  const SurfacePoint sp = nearest_surface_point(s.shape, x);
  EXPECT_NEAR(sp.normal.norm(), 1.0, 1e-12) << s.name << " x=" << x.transpose();
  EXPECT_NEAR(sp.signed_distance_m, sp.normal.dot(x - sp.point_m), 1e-12) << s.name;
  EXPECT_NEAR(implicit(s.shape, sp.point_m), 0.0, 1e-12) << s.name << " o=" << sp.point_m.transpose();
  EXPECT_LT((x - sp.signed_distance_m * sp.normal - sp.point_m).norm(), 1e-12)
      << s.name << " x=" << x.transpose();
  // The sign agrees with the independent implicit function.
  const double f = implicit(s.shape, x);
  if (std::abs(f) > 1e-12) {
    EXPECT_EQ(sp.signed_distance_m > 0.0, f > 0.0) << s.name << " x=" << x.transpose();
  }
  return sp;
}

// ----------------------------------------------------------------------------------------------
// Nearest point.

TEST(NearestSurfacePoint, MatchesBruteForceInsideAndOutside) {
  unsigned seed = 1;
  for (const NamedShape& s : all_shapes()) {
    const Sampling sampling = sample_surface(s.shape);
    ASSERT_LT(sampling.resolution_m, 0.002) << s.name;
    for (const bool inside : {false, true}) {
      for (const Vec3& x : random_points(s.shape, 120, seed++, inside)) {
        const SurfacePoint sp = check_answer(s, x);
        EXPECT_EQ(sp.signed_distance_m < 0.0, inside) << s.name << " x=" << x.transpose();
        const double brute = sampling.min_distance(x);
        const double l = std::abs(sp.signed_distance_m);
        // No surface sample is nearer than o, and o is no farther than the sampling allows.
        EXPECT_LE(l, brute + 1e-12) << s.name << " x=" << x.transpose();
        EXPECT_LE(brute, l + sampling.resolution_m) << s.name << " x=" << x.transpose();
      }
    }
  }
}

TEST(NearestSurfacePoint, GradientOfSignedDistanceIsTheNormalOutside) {
  const double h = 1e-7;
  unsigned seed = 100;
  for (const NamedShape& s : all_shapes()) {
    for (const Vec3& x : random_points(s.shape, 200, seed++, false)) {
      const SurfacePoint sp = nearest_surface_point(s.shape, x);
      Vec3 grad;
      for (int i = 0; i < 3; ++i) {
        Vec3 dx = Vec3::Zero();
        dx[i] = h;
        grad[i] = (nearest_surface_point(s.shape, x + dx).signed_distance_m -
                   nearest_surface_point(s.shape, x - dx).signed_distance_m) /
                  (2 * h);
      }
      EXPECT_LT((grad - sp.normal).norm(), 1e-6) << s.name << " x=" << x.transpose();
      // Outside, n = (x - o)/|x - o|.
      EXPECT_LT((sp.normal - (x - sp.point_m).normalized()).norm(), 1e-9) << s.name;
    }
  }
}

TEST(NearestSurfacePoint, SignedDistanceIsOneLipschitzAcrossTheSurface) {
  // Continuity (and more): |l(a) - l(b)| <= |a - b| for nearby pairs, many of which straddle
  // the surface or the medial axis inside.
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  for (const NamedShape& s : all_shapes()) {
    const double r = bounding_radius_m(s.shape);
    std::uniform_real_distribution<double> u(-1.2 * r, 1.2 * r);
    for (int i = 0; i < 3000; ++i) {
      const Vec3 a(u(rng), u(rng), u(rng));
      const Vec3 b = a + 1e-3 * r * Vec3(g(rng), g(rng), g(rng));
      const double la = nearest_surface_point(s.shape, a).signed_distance_m;
      const double lb = nearest_surface_point(s.shape, b).signed_distance_m;
      EXPECT_LE(std::abs(la - lb), (a - b).norm() + 1e-12) << s.name << " a=" << a.transpose();
    }
  }
}

TEST(NearestSurfacePoint, SpecialPoints) {
  for (const NamedShape& s : all_shapes()) {
    const double r = bounding_radius_m(s.shape);
    const Sampling sampling = sample_surface(s.shape);
    std::vector<Vec3> points = {Vec3::Zero()};
    for (int axis = 0; axis < 3; ++axis) {
      for (const double t : {1e-300, 1e-9, 0.1, 0.5, 0.999, 1.0, 1.001, 2.0}) {
        Vec3 p = Vec3::Zero();
        p[axis] = t * r;
        points.push_back(p);
        points.push_back(-p);
        Vec3 q = Vec3::Constant(0.3 * r);
        q[axis] = 0.0;  // in a coordinate plane
        points.push_back(q + p);
      }
    }
    // Tiny coordinates (underflow in naive norms).
    for (const Vec3& p : {Vec3(1e-300, 3e-301, 0.0), Vec3(1e-300, 2e-300, 1e-301),
                          Vec3(0.0, 5e-324, 1e-310), Vec3(0.2, 1e-200, 1e-250)}) {
      points.push_back(r * p);
    }
    // On and very near the surface.
    for (const Vec3& p : {Vec3(0.3, 0.5, 0.8), Vec3(-0.7, 0.1, 0.2), Vec3(0.0, 0.6, -0.8)}) {
      const Vec3 o = nearest_surface_point(s.shape, r * p).point_m;
      points.push_back(o);
      points.push_back(o * (1.0 + 1e-12));
      points.push_back(o * (1.0 - 1e-12));
    }
    for (const Vec3& x : points) {
      const SurfacePoint sp = check_answer(s, x);
      const double brute = sampling.min_distance(x);
      EXPECT_LE(std::abs(sp.signed_distance_m), brute + 1e-12) << s.name << " x=" << x.transpose();
      EXPECT_LE(brute, std::abs(sp.signed_distance_m) + sampling.resolution_m)
          << s.name << " x=" << x.transpose();
    }
  }
}

TEST(NearestSurfacePoint, DoesNotAllocate) {
  const std::vector<NamedShape> shapes = all_shapes();
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-0.08, 0.08);
  double sum = 0.0;
  const long before = g_allocations.load();
  for (const NamedShape& s : shapes) {
    for (int i = 0; i < 200; ++i) {
      sum += nearest_surface_point(s.shape, Vec3(u(rng), u(rng), u(rng))).signed_distance_m;
    }
  }
  const long after = g_allocations.load();
  EXPECT_GT(before, 0) << "the counting operator new is not in use";
  EXPECT_EQ(after, before);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(NearestSurfacePoint, ClosedFormValues) {
  // Sphere.
  SurfacePoint sp = nearest_surface_point(Sphere{0.03}, Vec3(0.0, 0.05, 0.0));
  EXPECT_NEAR(sp.signed_distance_m, 0.02, 1e-15);
  EXPECT_TRUE(sp.normal.isApprox(Vec3::UnitY()));
  // Box face, inside and outside.
  const Box box{Vec3(0.03, 0.02, 0.01)};
  sp = nearest_surface_point(box, Vec3(0.01, 0.005, 0.008));
  EXPECT_NEAR(sp.signed_distance_m, -0.002, 1e-15);
  EXPECT_EQ(sp.normal, Vec3::UnitZ());
  sp = nearest_surface_point(box, Vec3(0.01, -0.025, 0.0));
  EXPECT_NEAR(sp.signed_distance_m, 0.005, 1e-15);
  EXPECT_EQ(sp.normal, -Vec3::UnitY());
  // Box corner region.
  sp = nearest_surface_point(box, Vec3(0.04, 0.03, 0.02));
  EXPECT_NEAR(sp.signed_distance_m, std::sqrt(3.0) * 0.01, 1e-15);
  EXPECT_TRUE(sp.point_m.isApprox(box.half_extents_m));
  // Cylinder: the axis is nearer the side than the caps, the centre of a flat one the caps.
  sp = nearest_surface_point(Cylinder{0.02, 0.05}, Vec3::Zero());
  EXPECT_NEAR(sp.signed_distance_m, -0.02, 1e-15);
  EXPECT_NEAR(sp.normal.z(), 0.0, 1e-15);
  sp = nearest_surface_point(Cylinder{0.05, 0.02}, Vec3(0.01, 0.0, -0.001));
  EXPECT_NEAR(sp.signed_distance_m, -0.019, 1e-15);
  EXPECT_EQ(sp.normal, -Vec3::UnitZ());
  // Capsule cap.
  sp = nearest_surface_point(Capsule{0.02, 0.03}, Vec3(0.0, 0.0, 0.06));
  EXPECT_NEAR(sp.signed_distance_m, 0.01, 1e-15);
  EXPECT_TRUE(sp.point_m.isApprox(Vec3(0, 0, 0.05)));
  // Ellipsoid: at the centre the smallest axis; on the long axis inside, the point where the
  // evolute says (x0 = a^2 y0/(a^2 - c^2), off the axis).
  const Ellipsoid el{Vec3(0.04, 0.03, 0.02)};
  sp = nearest_surface_point(el, Vec3::Zero());
  EXPECT_NEAR(sp.signed_distance_m, -0.02, 1e-15);
  EXPECT_NEAR(std::abs(sp.normal.z()), 1.0, 1e-15);
  sp = nearest_surface_point(el, Vec3(0.01, 0.0, 0.0));
  const double x0 = 0.04 * 0.04 * 0.01 / (0.04 * 0.04 - 0.02 * 0.02);
  EXPECT_NEAR(sp.point_m.x(), x0, 1e-15);
  EXPECT_NEAR(std::abs(sp.point_m.z()), 0.02 * std::sqrt(1 - (x0 / 0.04) * (x0 / 0.04)), 1e-15);
  sp = nearest_surface_point(el, Vec3(0.0, 0.0, -0.05));
  EXPECT_NEAR(sp.signed_distance_m, 0.03, 1e-15);
  EXPECT_EQ(sp.normal, -Vec3::UnitZ());
}

TEST(ConvexHull, HullOfBoxCornersEqualsTheBox) {
  const Vec3 h(0.03, 0.02, 0.045);
  const Box box{h};
  const ConvexHull hull = box_hull(h);
  EXPECT_EQ(hull.vertices_m.size(), 8u);
  EXPECT_EQ(hull.triangles.size(), 12u);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-0.08, 0.08);
  for (int i = 0; i < 5000; ++i) {
    const Vec3 x(u(rng), u(rng), u(rng));
    const SurfacePoint a = nearest_surface_point(box, x);
    const SurfacePoint b = nearest_surface_point(hull, x);
    EXPECT_NEAR(a.signed_distance_m, b.signed_distance_m, 1e-12) << x.transpose();
    EXPECT_LT((a.point_m - b.point_m).norm(), 1e-12) << x.transpose();
    EXPECT_LT((a.normal - b.normal).norm(), 1e-12) << x.transpose();
  }
  EXPECT_NEAR(volume_m3(hull), volume_m3(box), 1e-18);
  EXPECT_LT((inertia_kg_m2(hull, 0.7) - inertia_kg_m2(box, 0.7)).norm(), 1e-15);
  EXPECT_NEAR(bounding_radius_m(hull), bounding_radius_m(box), 1e-15);
}

TEST(ConvexHull, AccelerationSpheresChangeNothing) {
  ConvexHull fast = convex_hull(fibonacci_sphere(300, 0.03));
  ASSERT_EQ(fast.triangle_spheres_m.size(), fast.triangles.size());
  for (std::size_t k = 0; k < fast.triangles.size(); ++k) {
    for (int i = 0; i < 3; ++i) {
      const Vec3& v = fast.vertices_m[static_cast<std::size_t>(fast.triangles[k][i])];
      EXPECT_LE((v - fast.triangle_spheres_m[k].head<3>()).norm(), fast.triangle_spheres_m[k][3]);
    }
  }
  ConvexHull plain = fast;
  plain.triangle_spheres_m.clear();
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  for (int i = 0; i < 3000; ++i) {
    const Vec3 x(u(rng), u(rng), u(rng));
    const SurfacePoint a = nearest_surface_point(fast, x);
    const SurfacePoint b = nearest_surface_point(plain, x);
    EXPECT_EQ(a.signed_distance_m, b.signed_distance_m) << x.transpose();
    EXPECT_EQ(a.point_m, b.point_m) << x.transpose();
  }
  // centre_hull moves the spheres with the vertices.
  ConvexHull shifted = convex_hull(fibonacci_sphere(300, 0.03));
  for (Vec3& v : shifted.vertices_m) v += Vec3(0.5, 0.0, 0.0);
  for (std::size_t k = 0; k < shifted.triangles.size(); ++k) {
    shifted.plane_offsets_m[k] += shifted.plane_normals[k].x() * 0.5;
    shifted.triangle_spheres_m[k].x() += 0.5;
  }
  const Vec3 c = centre_hull(shifted);
  for (std::size_t k = 0; k < shifted.triangles.size(); ++k) {
    const Eigen::Vector4d expected =
        fast.triangle_spheres_m[k] + (Eigen::Vector4d() << Vec3(0.5, 0, 0) - c, 0.0).finished();
    EXPECT_LT((shifted.triangle_spheres_m[k] - expected).norm(), 1e-12);
  }
}

TEST(ConvexHull, HullOfSpherePointsApproximatesTheSphere) {
  const double r = 0.03;
  const ConvexHull hull = convex_hull(fibonacci_sphere(2000, r));
  const double inradius = *std::min_element(hull.plane_offsets_m.begin(), hull.plane_offsets_m.end());
  ASSERT_GT(inradius, 0.995 * r);
  // ball(inradius) within hull within sphere, so the signed distances are bracketed.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-2 * r, 2 * r);
  for (int i = 0; i < 2000; ++i) {
    const Vec3 x(u(rng), u(rng), u(rng));
    const double l = nearest_surface_point(hull, x).signed_distance_m;
    const double ls = x.norm() - r;
    EXPECT_GE(l, ls - 1e-12) << x.transpose();
    EXPECT_LE(l, ls + (r - inradius) + 1e-12) << x.transpose();
  }
  EXPECT_NEAR(volume_m3(hull) / volume_m3(Sphere{r}), 1.0, 3e-3);
  EXPECT_NEAR(inertia_kg_m2(hull, 1.0)(0, 0) / inertia_kg_m2(Sphere{r}, 1.0)(0, 0), 1.0, 3e-3);
  EXPECT_NEAR(characteristic_radius_m(hull), r, 1e-3 * r);
}

TEST(ConvexHull, TrianglesPlanesAndTopology) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  std::vector<Vec3> points;
  for (int i = 0; i < 300; ++i) points.emplace_back(u(rng), u(rng), 0.5 * u(rng));
  const ConvexHull hull = convex_hull(points);
  ASSERT_EQ(hull.triangles.size(), hull.plane_normals.size());
  ASSERT_EQ(hull.triangles.size(), hull.plane_offsets_m.size());
  // Euler: V - E + F = 2 with E = 3F/2.
  EXPECT_EQ(2 * static_cast<int>(hull.vertices_m.size()) - static_cast<int>(hull.triangles.size()), 4);
  for (std::size_t k = 0; k < hull.triangles.size(); ++k) {
    const Vec3& n = hull.plane_normals[k];
    const double d = hull.plane_offsets_m[k];
    EXPECT_NEAR(n.norm(), 1.0, 1e-14);
    const Eigen::Vector3i& t = hull.triangles[k];
    const Vec3& a = hull.vertices_m[static_cast<std::size_t>(t[0])];
    const Vec3& b = hull.vertices_m[static_cast<std::size_t>(t[1])];
    const Vec3& c = hull.vertices_m[static_cast<std::size_t>(t[2])];
    EXPECT_GT((b - a).cross(c - a).dot(n), 0.0) << "triangle " << k << " is not CCW from outside";
    for (const Vec3* v : {&a, &b, &c}) EXPECT_NEAR(n.dot(*v), d, 1e-14);
    for (const Vec3& p : points) EXPECT_LE(n.dot(p), d + 1e-14);
  }
}

TEST(ConvexHull, CentreHullShiftsToTheCentroid) {
  const Vec3 h(0.03, 0.02, 0.01);
  const Vec3 shift(0.1, -0.2, 0.05);
  ConvexHull hull = box_hull(h, shift);
  // Before centring: the inertia about the (off-centre) origin follows the parallel-axis rule.
  const double m = 0.3;
  const Mat3 expected = inertia_kg_m2(Box{h}, m) +
                        m * (shift.squaredNorm() * Mat3::Identity() - shift * shift.transpose());
  EXPECT_LT((inertia_kg_m2(hull, m) - expected).norm(), 1e-14);
  const Vec3 c = centre_hull(hull);
  EXPECT_LT((c - shift).norm(), 1e-15);
  for (const Vec3& v : hull.vertices_m) EXPECT_LT((v.cwiseAbs() - h).norm(), 1e-15);
  for (std::size_t k = 0; k < hull.triangles.size(); ++k) {
    const Vec3& v = hull.vertices_m[static_cast<std::size_t>(hull.triangles[k][0])];
    EXPECT_NEAR(hull.plane_normals[k].dot(v), hull.plane_offsets_m[k], 1e-15);
  }
  EXPECT_LT((inertia_kg_m2(hull, m) - inertia_kg_m2(Box{h}, m)).norm(), 1e-15);
  EXPECT_LT(centre_hull(hull).norm(), 1e-16);
}

TEST(ConvexHull, RejectsDegenerateInputQuietly) {
  const auto message = [](const std::vector<Vec3>& p) {
    try {
      convex_hull(p);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const std::string few = message({Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY()});
  std::vector<Vec3> plane;
  for (int i = 0; i < 20; ++i) plane.emplace_back(std::cos(i), std::sin(3 * i), 0.0);
  const std::string flat = message(plane);
  const std::string same = message(std::vector<Vec3>(6, Vec3(1, 2, 3)));
  std::vector<Vec3> line;
  for (int i = 0; i < 10; ++i) line.emplace_back(i, 2 * i, 3 * i);
  const std::string collinear = message(line);
  const std::string out = testing::internal::GetCapturedStdout();
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(few.find("at least 4"), std::string::npos) << few;
  EXPECT_NE(flat.find("coplanar"), std::string::npos) << flat;
  EXPECT_NE(same.find("degenerate"), std::string::npos) << same;
  EXPECT_NE(collinear.find("degenerate"), std::string::npos) << collinear;
  EXPECT_EQ(out, "");
  EXPECT_EQ(err, "");
  EXPECT_THROW(convex_hull({Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY(), Vec3(0, 0, NAN)}),
               std::invalid_argument);
}

// ----------------------------------------------------------------------------------------------
// Mass properties.

/// Volume and inertia by midpoint integration over a grid, with the implicit inside test.
void integrate(const Shape& shape, double mass, double& volume, Mat3& inertia) {
  // Axis-aligned half extents of the shape, from a sampling of its surface.
  Vec3 r = Vec3::Zero();
  for (const Vec3& p : sample_surface(shape, 0.3).points) r = r.cwiseMax(p.cwiseAbs());
  const int n = 150;
  const Vec3 step = 2 * r / n;
  double count = 0;
  Mat3 second = Mat3::Zero();
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      for (int k = 0; k < n; ++k) {
        const Vec3 p = -r + step.cwiseProduct(Vec3(i + 0.5, j + 0.5, k + 0.5));
        if (implicit(shape, p) < 0) {
          count += 1;
          second += p * p.transpose();
        }
      }
    }
  }
  volume = count * step.prod();
  second *= step.prod();
  inertia = mass / volume * (second.trace() * Mat3::Identity() - second);
}

TEST(MassProperties, PrimitivesClosedForm) {
  const double m = 2.0;
  EXPECT_NEAR(volume_m3(Sphere{0.1}), 4.0 / 3.0 * kPi * 1e-3, 1e-15);
  EXPECT_TRUE(inertia_kg_m2(Sphere{0.1}, m).isApprox(Mat3::Identity() * 0.4 * m * 0.01));
  // Box 0.2 x 0.4 x 0.6.
  EXPECT_NEAR(volume_m3(Box{Vec3(0.1, 0.2, 0.3)}), 0.048, 1e-15);
  EXPECT_TRUE(inertia_kg_m2(Box{Vec3(0.1, 0.2, 0.3)}, m)
                  .isApprox(Vec3(m / 12 * (0.16 + 0.36), m / 12 * (0.04 + 0.36),
                                 m / 12 * (0.04 + 0.16))
                                .asDiagonal()
                                .toDenseMatrix()));
  // Cylinder r = 0.1, length 0.4.
  EXPECT_NEAR(volume_m3(Cylinder{0.1, 0.2}), kPi * 0.01 * 0.4, 1e-15);
  EXPECT_TRUE(inertia_kg_m2(Cylinder{0.1, 0.2}, m)
                  .isApprox(Vec3(m / 12 * (3 * 0.01 + 0.16), m / 12 * (3 * 0.01 + 0.16), m / 2 * 0.01)
                                .asDiagonal()
                                .toDenseMatrix()));
  // Ellipsoid.
  EXPECT_NEAR(volume_m3(Ellipsoid{Vec3(0.1, 0.2, 0.3)}), 4.0 / 3.0 * kPi * 0.006, 1e-15);
  EXPECT_TRUE(inertia_kg_m2(Ellipsoid{Vec3(0.1, 0.2, 0.3)}, m)
                  .isApprox(Vec3(m / 5 * 0.13, m / 5 * 0.10, m / 5 * 0.05).asDiagonal().toDenseMatrix()));
  // Capsule r = 0.1, h = 0.2: cylinder + sphere volumes; a zero-length capsule is a sphere.
  EXPECT_NEAR(volume_m3(Capsule{0.1, 0.2}), kPi * 0.01 * 0.4 + 4.0 / 3.0 * kPi * 1e-3, 1e-15);
  EXPECT_TRUE(inertia_kg_m2(Capsule{0.1, 0.0}, m).isApprox(inertia_kg_m2(Sphere{0.1}, m)));
}

TEST(MassProperties, PrimitivesAgainstNumericalIntegration) {
  for (const NamedShape& s : all_shapes()) {
    const double m = 1.5;
    double volume = 0;
    Mat3 inertia;
    integrate(s.shape, m, volume, inertia);
    EXPECT_NEAR(volume_m3(s.shape) / volume, 1.0, 5e-3) << s.name;
    const Mat3 exact = inertia_kg_m2(s.shape, m);
    EXPECT_LT((exact - inertia).norm() / exact.norm(), 5e-3) << s.name << "\n" << exact << "\n" << inertia;
    EXPECT_LT((exact - exact.transpose()).norm(), 1e-15 * exact.norm()) << s.name;
  }
}

TEST(MassProperties, PrimitivesAgainstDenseHulls) {
  for (const NamedShape& s : all_shapes()) {
    if (std::holds_alternative<ConvexHull>(s.shape)) continue;
    ConvexHull hull = convex_hull(sample_surface(s.shape, 0.25).points);
    EXPECT_LT(centre_hull(hull).norm(), 1e-6) << s.name;
    EXPECT_NEAR(volume_m3(hull) / volume_m3(s.shape), 1.0, 2e-3) << s.name;
    const Mat3 exact = inertia_kg_m2(s.shape, 1.0);
    EXPECT_LT((inertia_kg_m2(hull, 1.0) - exact).norm() / exact.norm(), 3e-3) << s.name;
  }
}

TEST(MassProperties, Radii) {
  EXPECT_DOUBLE_EQ(bounding_radius_m(Sphere{0.03}), 0.03);
  EXPECT_DOUBLE_EQ(bounding_radius_m(Box{Vec3(0.01, 0.02, 0.02)}), 0.03);
  EXPECT_DOUBLE_EQ(bounding_radius_m(Cylinder{0.03, 0.04}), 0.05);
  EXPECT_DOUBLE_EQ(bounding_radius_m(Capsule{0.02, 0.03}), 0.05);
  EXPECT_DOUBLE_EQ(bounding_radius_m(Ellipsoid{Vec3(0.01, 0.05, 0.02)}), 0.05);
  EXPECT_DOUBLE_EQ(characteristic_radius_m(Sphere{0.03}), 0.03);
  EXPECT_DOUBLE_EQ(characteristic_radius_m(Box{Vec3(0.01, 0.02, 0.03)}), 0.02);
  EXPECT_DOUBLE_EQ(characteristic_radius_m(Cylinder{0.03, 0.06}), 0.04);
  EXPECT_DOUBLE_EQ(characteristic_radius_m(Capsule{0.02, 0.03}), 0.03);
  EXPECT_DOUBLE_EQ(characteristic_radius_m(Ellipsoid{Vec3(0.01, 0.05, 0.03)}), 0.03);
  const ConvexHull cube = box_hull(Vec3::Constant(0.01));
  EXPECT_NEAR(characteristic_radius_m(cube), std::cbrt(3 * 8e-6 / (4 * kPi)), 1e-15);
  for (const NamedShape& s : all_shapes()) {
    // Every vertex of a dense sampling lies within the bounding radius.
    const double r = bounding_radius_m(s.shape);
    double max_r = 0;
    for (const Vec3& p : sample_surface(s.shape).points) max_r = std::max(max_r, p.norm());
    EXPECT_LE(max_r, r * (1 + 1e-12)) << s.name;
    EXPECT_GE(max_r, r * (1 - 1e-3)) << s.name;
  }
}

TEST(Shape, Kind) {
  EXPECT_STREQ(shape_kind(Sphere{}), "sphere");
  EXPECT_STREQ(shape_kind(Box{}), "box");
  EXPECT_STREQ(shape_kind(Cylinder{}), "cylinder");
  EXPECT_STREQ(shape_kind(Capsule{}), "capsule");
  EXPECT_STREQ(shape_kind(Ellipsoid{}), "ellipsoid");
  EXPECT_STREQ(shape_kind(ConvexHull{}), "mesh");
}

// ----------------------------------------------------------------------------------------------
// Mesh loading.

std::string mesh_path(const std::string& name) {
  return std::string(GRASPD_TEST_DATA_DIR) + "/meshes/" + name;
}

std::string load_error(const std::string& path) {
  try {
    load_mesh(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no exception";
}

void expect_valid(const LoadedMesh& m) {
  ConvexHull hull = m.hull;  // already centred: centring again moves nothing
  EXPECT_LT(centre_hull(hull).norm(), 1e-12);
  for (const Eigen::Vector3i& t : m.render_triangles) {
    for (int i = 0; i < 3; ++i) {
      ASSERT_GE(t[i], 0);
      ASSERT_LT(t[i], static_cast<int>(m.render_vertices_m.size()));
    }
  }
}

TEST(LoadMesh, ObjCubeWithQuads) {
  const LoadedMesh m = load_mesh(mesh_path("cube.obj"), 0.01);
  expect_valid(m);
  EXPECT_NEAR(volume_m3(m.hull), 8e-6, 1e-18);
  EXPECT_LT((m.centroid_offset_m - Vec3::Constant(0.01)).norm(), 1e-15);
  EXPECT_EQ(m.render_triangles.size(), 12u);
  EXPECT_TRUE(m.was_convex);
  EXPECT_TRUE(m.was_closed);
  EXPECT_NEAR(m.hull_volume_ratio, 1.0, 1e-12);
  for (const Vec3& v : m.render_vertices_m) EXPECT_LT((v.cwiseAbs() - Vec3::Constant(0.01)).norm(), 1e-15);
  // The loaded cube behaves like a Box.
  const Box box{Vec3::Constant(0.01)};
  for (const Vec3& x : {Vec3(0.02, 0.003, -0.001), Vec3(0.002, 0.001, 0.0), Vec3(0.03, 0.03, 0.02)}) {
    EXPECT_NEAR(nearest_surface_point(m.hull, x).signed_distance_m,
                nearest_surface_point(box, x).signed_distance_m, 1e-15);
  }
}

TEST(LoadMesh, AsciiStlTetrahedron) {
  const LoadedMesh m = load_mesh(mesh_path("tetra.stl"), 2.0);
  expect_valid(m);
  EXPECT_NEAR(volume_m3(m.hull), 8.0 / 6.0, 1e-12);
  EXPECT_LT((m.centroid_offset_m - Vec3::Constant(0.5)).norm(), 1e-12);
  EXPECT_EQ(m.hull.triangles.size(), 4u);
  EXPECT_TRUE(m.was_convex);
  EXPECT_TRUE(m.was_closed);
  EXPECT_NEAR(m.hull_volume_ratio, 1.0, 1e-12);
}

TEST(LoadMesh, PlyOctahedron) {
  const LoadedMesh m = load_mesh(mesh_path("octahedron.ply"), 0.05);
  expect_valid(m);
  EXPECT_NEAR(volume_m3(m.hull), 4.0 / 3.0 * 0.05 * 0.05 * 0.05, 1e-15);
  EXPECT_LT(m.centroid_offset_m.norm(), 1e-15);
  EXPECT_EQ(m.hull.triangles.size(), 8u);
  EXPECT_TRUE(m.was_convex);
  // Inside the octahedron |x|+|y|+|z| <= r the distance to a face is (r - sum|x_i|)/sqrt(3).
  const Vec3 x(0.01, -0.005, 0.002);
  EXPECT_NEAR(nearest_surface_point(m.hull, x).signed_distance_m, (0.017 - 0.05) / std::sqrt(3.0), 1e-15);
}

TEST(LoadMesh, GltfWithEmbeddedBuffer) {
  const LoadedMesh m = load_mesh(mesh_path("box.gltf"), 1.0);
  expect_valid(m);
  EXPECT_NEAR(volume_m3(m.hull), 2.0, 1e-12);
  // The node translation (3, 0, 0) is applied.
  EXPECT_LT((m.centroid_offset_m - Vec3(3, 0, 0)).norm(), 1e-12);
  EXPECT_TRUE(m.was_convex);
  EXPECT_TRUE(m.was_closed);
  EXPECT_LT((inertia_kg_m2(m.hull, 1.0) - inertia_kg_m2(Box{Vec3(1, 0.5, 0.5)}, 1.0)).norm(), 1e-12);
}

TEST(LoadMesh, NonConvexLShapeIsFlagged) {
  const LoadedMesh m = load_mesh(mesh_path("l_shape.obj"), 0.1);
  expect_valid(m);
  EXPECT_FALSE(m.was_convex);
  EXPECT_TRUE(m.was_closed);
  EXPECT_NEAR(volume_m3(m.hull), 3.5e-3, 1e-15);
  EXPECT_NEAR(m.hull_volume_ratio, 3.0 / 3.5, 1e-12);
  EXPECT_EQ(m.render_triangles.size(), 20u);
}

TEST(LoadMesh, OpenNonConvexMeshIsFlaggedAndNotDecomposed) {
  // The L-shaped prism without its side x = 0: no inside, so no decomposition, and why is said.
  const std::string path = (std::filesystem::temp_directory_path() / "graspd_open_l.obj").string();
  {
    std::ofstream f(path);
    const int xy[6][2] = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
    for (int z = 0; z < 2; ++z)
      for (const auto& p : xy) f << "v " << p[0] << " " << p[1] << " " << z << "\n";
    f << "f 1 3 2\nf 7 8 9\nf 1 4 3\nf 7 9 10\nf 1 5 4\nf 7 10 11\nf 1 6 5\nf 7 11 12\nf 1 2 8\nf 1 8 7\n"
         "f 2 3 9\nf 2 9 8\nf 3 4 10\nf 3 10 9\nf 4 5 11\nf 4 11 10\nf 5 6 12\nf 5 12 11\n";
  }
  const LoadedMesh m = load_mesh(path, 0.03, /*decompose=*/true);
  std::filesystem::remove(path);
  EXPECT_FALSE(m.was_convex);
  EXPECT_FALSE(m.was_closed);
  EXPECT_TRUE(m.parts.parts.empty());
  EXPECT_NE(m.decomposition_error.find("not closed"), std::string::npos) << m.decomposition_error;
}

TEST(LoadMesh, ErrorsNameThePath) {
  const std::string missing = mesh_path("does_not_exist.obj");
  std::string e = load_error(missing);
  EXPECT_EQ(e.rfind(missing + ": ", 0), 0u) << e;
  EXPECT_NE(e.find("not found"), std::string::npos) << e;

  const std::string garbage = mesh_path("garbage.stl");
  e = load_error(garbage);
  EXPECT_EQ(e.rfind(garbage + ": ", 0), 0u) << e;

  const std::string nan = mesh_path("nan_vertex.obj");
  e = load_error(nan);
  EXPECT_EQ(e.rfind(nan + ": ", 0), 0u) << e;
  EXPECT_NE(e.find("non-finite"), std::string::npos) << e;

  const std::string flat = mesh_path("flat.obj");
  e = load_error(flat);
  EXPECT_EQ(e.rfind(flat + ": ", 0), 0u) << e;
  EXPECT_NE(e.find("degenerate"), std::string::npos) << e;

  const std::string dir = mesh_path("");
  e = load_error(dir);
  EXPECT_EQ(e.rfind(dir + ": ", 0), 0u) << e;

  const std::string cube = mesh_path("cube.obj");
  try {
    load_mesh(cube, -1.0);
    ADD_FAILURE() << "negative scale accepted";
  } catch (const std::runtime_error& err) {
    EXPECT_EQ(std::string(err.what()).rfind(cube + ": ", 0), 0u) << err.what();
  }
}

}  // namespace
}  // namespace graspd::engine
