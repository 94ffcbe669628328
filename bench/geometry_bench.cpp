// Benchmarks of the nearest-surface-point queries (called hundreds of times per control tick)
// and of building a hull.
#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "engine/geometry/shape.hpp"

namespace graspd::engine {
namespace {

/// Query points around the shape, about half inside and half outside.
std::vector<Vec3> query_points(const Shape& shape, int n = 1024) {
  std::mt19937 rng(42);
  const double r = bounding_radius_m(shape);
  std::uniform_real_distribution<double> u(-1.3 * r, 1.3 * r);
  std::vector<Vec3> points;
  for (int i = 0; i < n; ++i) points.emplace_back(u(rng), u(rng), u(rng));
  return points;
}

/// Points on a sphere (Fibonacci lattice): their hull has 2n - 4 triangles.
std::vector<Vec3> sphere_points(int n, double r) {
  std::vector<Vec3> p;
  const double golden = std::numbers::pi * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (i + 0.5) / n;
    const double rho = std::sqrt(1.0 - z * z);
    p.emplace_back(r * rho * std::cos(golden * i), r * rho * std::sin(golden * i), r * z);
  }
  return p;
}

void run_nearest(benchmark::State& state, const Shape& shape) {
  const std::vector<Vec3> points = query_points(shape);
  std::size_t i = 0;
  for (auto _ : state) {
    const SurfacePoint sp = nearest_surface_point(shape, points[i]);
    benchmark::DoNotOptimize(sp);
    i = (i + 1) & (points.size() - 1);
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_NearestSphere(benchmark::State& state) { run_nearest(state, Sphere{0.03}); }
void BM_NearestBox(benchmark::State& state) { run_nearest(state, Box{Vec3(0.03, 0.02, 0.045)}); }
void BM_NearestCylinder(benchmark::State& state) { run_nearest(state, Cylinder{0.025, 0.04}); }
void BM_NearestCapsule(benchmark::State& state) { run_nearest(state, Capsule{0.02, 0.03}); }
void BM_NearestEllipsoid(benchmark::State& state) {
  run_nearest(state, Ellipsoid{Vec3(0.04, 0.03, 0.02)});
}
void BM_NearestHullBox12(benchmark::State& state) {
  std::vector<Vec3> corners;
  for (const double x : {-1.0, 1.0}) {
    for (const double y : {-1.0, 1.0}) {
      for (const double z : {-1.0, 1.0}) corners.emplace_back(0.03 * x, 0.02 * y, 0.045 * z);
    }
  }
  run_nearest(state, convex_hull(corners));
}
void BM_NearestHull200(benchmark::State& state) {
  ConvexHull hull = convex_hull(sphere_points(102, 0.03));  // 200 triangles
  centre_hull(hull);
  state.counters["triangles"] = static_cast<double>(hull.triangles.size());
  run_nearest(state, hull);
}
void BM_ConvexHull1000Points(benchmark::State& state) {
  const std::vector<Vec3> points = sphere_points(1000, 0.03);
  for (auto _ : state) benchmark::DoNotOptimize(convex_hull(points));
}

BENCHMARK(BM_NearestSphere);
BENCHMARK(BM_NearestBox);
BENCHMARK(BM_NearestCylinder);
BENCHMARK(BM_NearestCapsule);
BENCHMARK(BM_NearestEllipsoid);
BENCHMARK(BM_NearestHullBox12);
BENCHMARK(BM_NearestHull200);
BENCHMARK(BM_ConvexHull1000Points);

}  // namespace
}  // namespace graspd::engine
