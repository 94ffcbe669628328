// Convex decomposition of a closed triangle mesh with HACD (Khaled Mamou's hierarchical
// approximate convex decomposition, as Debian's libbullet-extras-dev ships it).
#pragma once

#include <string>
#include <vector>

#include "engine/geometry/shape.hpp"

namespace graspd::engine {

/// Options of `convex_decomposition`. Lengths are relative to the mesh's bounding-box diagonal.
struct DecompositionOptions {
  double concavity = 0.02;        ///< largest concavity a part may keep (fraction of the diagonal)
  int max_vertices_per_part = 64; ///< the hull of a part is simplified to at most this many vertices
  int min_parts = 1;              ///< HACD stops merging at this many clusters
};

/// Convex parts of a closed mesh (vertices in m, counter-clockwise triangles seen from outside),
/// each a ConvexHull with planes and triangle spheres. Throws std::runtime_error naming the
/// problem when HACD fails or a part is degenerate.
std::vector<ConvexHull> convex_decomposition(const std::vector<Vec3>& vertices_m,
                                             const std::vector<Eigen::Vector3i>& triangles,
                                             const DecompositionOptions& options = {});

/// Builds the ConvexParts shape of `parts`: the part spheres and the hull of all their vertices;
/// the mass properties are left to the caller (they are the mesh's, not the parts').
ConvexParts make_convex_parts(std::vector<ConvexHull> parts);

}  // namespace graspd::engine
