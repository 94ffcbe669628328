// Convex decomposition with HACD: the mesh's triangles are clustered so that each cluster's
// hull stays within a concavity bound; each cluster's points then give a part (our qhull hull,
// so that every part carries planes and triangle spheres like any ConvexHull).
#include "engine/geometry/decomposition.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "engine/geometry/decomposition_cache.hpp"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wdeprecated-copy"
#include <HACD/hacdHACD.h>
#pragma GCC diagnostic pop

namespace graspd::engine {
namespace {

/// HACD works on a copy scaled so that the bounding-box diagonal is this long; its concavity and
/// connection distances are in these units.
constexpr double kHacdScale = 1000.0;

/// HACD's clusters of the mesh: the points of each cluster's hull (at least 4 each).
std::vector<std::vector<Vec3>> hacd_clusters(const std::vector<Vec3>& vertices_m,
                                             const std::vector<Eigen::Vector3i>& triangles,
                                             const DecompositionOptions& options) {
  std::vector<HACD::Vec3<HACD::Real>> points;
  points.reserve(vertices_m.size());
  for (const Vec3& v : vertices_m) points.emplace_back(v.x(), v.y(), v.z());
  std::vector<HACD::Vec3<long>> faces;
  faces.reserve(triangles.size());
  for (const Eigen::Vector3i& t : triangles) faces.emplace_back(t[0], t[1], t[2]);

  HACD::HACD hacd;
  hacd.SetPoints(points.data());
  hacd.SetNPoints(points.size());
  hacd.SetTriangles(faces.data());
  hacd.SetNTriangles(faces.size());
  hacd.SetScaleFactor(kHacdScale);
  hacd.SetConcavity(options.concavity * kHacdScale);
  hacd.SetNClusters(static_cast<size_t>(std::max(1, options.min_parts)));
  hacd.SetNVerticesPerCH(static_cast<size_t>(std::max(4, options.max_vertices_per_part)));
  hacd.SetCompacityWeight(1e-4);  // HACD's own example's weights
  hacd.SetVolumeWeight(0.0);
  hacd.SetConnectDist(30.0);
  hacd.SetAddExtraDistPoints(true);
  hacd.SetAddNeighboursDistPoints(true);
  hacd.SetAddFacesPoints(true);
  if (!hacd.Compute()) throw std::runtime_error("convex decomposition: HACD failed on the mesh");

  std::vector<std::vector<Vec3>> clusters;
  std::vector<HACD::Vec3<HACD::Real>> part_points;
  std::vector<HACD::Vec3<long>> part_faces;
  for (size_t c = 0; c < hacd.GetNClusters(); ++c) {
    part_points.resize(hacd.GetNPointsCH(c));
    part_faces.resize(hacd.GetNTrianglesCH(c));
    if (part_points.size() < 4 || !hacd.GetCH(c, part_points.data(), part_faces.data())) continue;
    std::vector<Vec3>& cloud = clusters.emplace_back();
    cloud.reserve(part_points.size());
    for (const auto& p : part_points) cloud.emplace_back(p.X(), p.Y(), p.Z());
  }
  return clusters;
}

}  // namespace

std::vector<ConvexHull> convex_decomposition(const std::vector<Vec3>& vertices_m,
                                             const std::vector<Eigen::Vector3i>& triangles,
                                             const DecompositionOptions& options) {
  if (vertices_m.size() < 4 || triangles.size() < 4) {
    throw std::runtime_error("convex decomposition: the mesh needs at least 4 vertices and 4 triangles");
  }
  // HACD's clusters from the disk cache when this mesh was decomposed before (decomposition_cache.hpp).
  const std::optional<std::filesystem::path> cache = decomposition_cache_dir();
  const std::uint64_t key = decomposition_key(vertices_m, triangles, options);
  std::optional<std::vector<std::vector<Vec3>>> clusters;
  if (cache) clusters = read_cached_clusters(*cache, key, vertices_m.size(), triangles.size());
  if (!clusters) {
    clusters = hacd_clusters(vertices_m, triangles, options);
    if (cache && !clusters->empty()) write_cached_clusters(*cache, key, vertices_m.size(), triangles.size(), *clusters);
  }
  std::vector<ConvexHull> parts;
  for (const std::vector<Vec3>& cloud : *clusters) {
    try {
      parts.push_back(convex_hull(cloud));
    } catch (const std::invalid_argument&) {
      // A flat cluster (a single face's worth): it adds no volume; the others cover it.
    }
  }
  if (parts.empty()) throw std::runtime_error("convex decomposition: HACD gave no part with a volume");
  return parts;
}

ConvexParts make_convex_parts(std::vector<ConvexHull> parts) {
  ConvexParts out;
  std::vector<Vec3> all;
  for (const ConvexHull& part : parts) {
    Vec3 lo = part.vertices_m.front(), hi = lo;
    for (const Vec3& v : part.vertices_m) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
    const Vec3 centre = 0.5 * (lo + hi);
    double radius = 0.0;
    for (const Vec3& v : part.vertices_m) radius = std::max(radius, (v - centre).norm());
    out.part_spheres_m.emplace_back(centre.x(), centre.y(), centre.z(), radius * (1.0 + 1e-9) + 1e-12);
    all.insert(all.end(), part.vertices_m.begin(), part.vertices_m.end());
  }
  out.hull = convex_hull(all);
  out.parts = std::move(parts);
  return out;
}

}  // namespace graspd::engine
