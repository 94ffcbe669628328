// Object shapes in their own frame (origin at the centre of gravity for objects) and the
// exact nearest surface point, outward normal and signed distance of a query point.
#pragma once

#include <string>
#include <variant>
#include <vector>

#include "engine/geometry/mesh_import.hpp"
#include "engine/math/se3.hpp"

namespace graspd::engine {

struct Sphere {
  double radius_m = 0.03;
};
/// Axis-aligned box centred on the origin.
struct Box {
  Vec3 half_extents_m{0.03, 0.03, 0.03};
};
/// Cylinder along the z axis, centred on the origin.
struct Cylinder {
  double radius_m = 0.03;
  double half_length_m = 0.05;
};
/// Capsule: the segment z in [-half_length, half_length] swept by a sphere of radius_m.
struct Capsule {
  double radius_m = 0.025;
  double half_length_m = 0.03;
};
/// Ellipsoid x^2/a^2 + y^2/b^2 + z^2/c^2 = 1.
struct Ellipsoid {
  Vec3 radii_m{0.04, 0.03, 0.025};
};
/// A convex polytope: the hull of a point set, as outward planes n.x <= d and triangles.
struct ConvexHull {
  std::vector<Vec3> vertices_m;
  std::vector<Eigen::Vector3i> triangles;  ///< indices into vertices_m, counter-clockwise seen from outside
  std::vector<Vec3> plane_normals;         ///< one per triangle, unit, outward
  std::vector<double> plane_offsets_m;     ///< n . x = offset on the plane
  /// Optional acceleration data, derived like the planes: per triangle a sphere containing it,
  /// centre (x, y, z) and radius (w) in m. Kept by `convex_hull` and `centre_hull`; queries
  /// ignore it unless there is exactly one per triangle (clear it after editing vertices_m).
  std::vector<Eigen::Vector4d> triangle_spheres_m;
};

/// A non-convex solid as the union of convex parts (a convex decomposition of a closed mesh),
/// with the hull of the whole and the mesh's own mass properties (the parts may overlap a little
/// or leave slivers, so their sum is not used for the mass).
struct ConvexParts {
  std::vector<ConvexHull> parts;          ///< each convex, in the shape frame
  std::vector<Eigen::Vector4d> part_spheres_m;  ///< per part: a sphere containing it (centre, radius), m
  ConvexHull hull;                        ///< the hull of every part's vertices
  double volume_m3 = 0.0;                 ///< of the mesh itself
  Mat3 second_moment_m5 = Mat3::Zero();   ///< integral of x x^T over the mesh's solid, about the origin
};

using Shape = std::variant<Sphere, Box, Cylinder, Capsule, Ellipsoid, ConvexHull, ConvexParts>;

/// The answer of a nearest-point query, in the shape's frame.
struct SurfacePoint {
  Vec3 point_m = Vec3::Zero();   ///< o: nearest point of the surface
  Vec3 normal = Vec3::UnitZ();   ///< n: outward unit normal at o
  double signed_distance_m = 0;  ///< l = n . (x - o): > 0 outside, < 0 inside
};

/// Exact nearest surface point of `x_m` (shape frame). Outside: o is the closest point and
/// n = (x - o)/|x - o| (the face normal on faces); inside: o is the closest surface point and n
/// the outward normal there. Allocation free.
SurfacePoint nearest_surface_point(const Shape& shape, const Vec3& x_m);

/// The same query over a union of convex parts: outside every part, the nearest point over the
/// parts (exact for the union); inside, the nearest point of a part containing x that does not
/// lie inside or on another part (a cut face between two parts is not the surface), else the
/// deepest part's. Allocation free.
SurfacePoint nearest_surface_point_parts(const ConvexParts& parts, const Vec3& x_m);

/// Volume in m^3.
double volume_m3(const Shape& shape);

/// Inertia tensor (kg m^2) about the origin, in the shape frame, for a uniform body of `mass_kg`.
/// For a ConvexHull the origin must be its centroid (see `centre_hull`).
Mat3 inertia_kg_m2(const Shape& shape, double mass_kg);

/// Radius of the smallest origin-centred sphere containing the shape (m).
double bounding_radius_m(const Shape& shape);

/// A characteristic radius rho for the dimensionless grasp map: the mean of the principal
/// semi-axes (sphere: its radius).
double characteristic_radius_m(const Shape& shape);

/// Convex hull of a point cloud (qhull). Throws std::invalid_argument if the points are
/// degenerate (fewer than 4 or coplanar).
ConvexHull convex_hull(const std::vector<Vec3>& points_m);

/// Shifts the hull so that its centroid (as a uniform solid) is at the origin; returns the
/// shift that was subtracted from every vertex.
Vec3 centre_hull(ConvexHull& hull);

/// Short name of the shape kind: "sphere", "box", "cylinder", "capsule", "ellipsoid", "mesh"
/// (a convex hull or convex parts).
const char* shape_kind(const Shape& shape);

/// Result of loading a mesh file as a convex object.
struct LoadedMesh {
  ConvexHull hull;            ///< centred on its centroid
  Vec3 centroid_offset_m;     ///< centroid in the file's frame (after scaling)
  std::vector<Vec3> render_vertices_m;  ///< original triangles (centred), for display
  std::vector<Eigen::Vector3i> render_triangles;
  bool was_convex = true;     ///< false: the hull replaces a non-convex mesh (a warning is due)
  double hull_volume_ratio = 1.0;  ///< mesh volume / hull volume (1 for convex meshes)
  bool was_closed = true;     ///< the mesh is watertight and consistently oriented (else its
                              ///< volume is undefined and hull_volume_ratio is left at 1)
  /// For a closed non-convex mesh: its convex decomposition, centred like `hull` on the mesh's
  /// own centroid (empty when the mesh is convex, open, or the decomposition failed).
  ConvexParts parts;
  std::string decomposition_error;  ///< why a non-convex mesh has no parts ("" otherwise)
};

/// Loads OBJ, STL, PLY or glTF with assimp (in a child process within `import_limits`, see
/// mesh_import.hpp), scales it, and takes its convex hull. With
/// `decompose`, a closed non-convex mesh is also decomposed into convex parts (see
/// convex_decomposition) and centred on its own centroid. Throws std::runtime_error naming `path`
/// and the problem (missing file, unreadable, no triangles, non-finite vertex, degenerate).
LoadedMesh load_mesh(const std::string& path, double scale = 1.0, bool decompose = false,
                     const MeshImportLimits& import_limits = {});
/// What load_mesh does once assimp has read the file: scales the triangles, checks them, takes
/// the hull, judges convexity and, with `decompose`, decomposes. `path` only names the mesh in
/// errors. Every index of `triangles` must refer to one of its vertices.
LoadedMesh mesh_from_triangles(MeshTriangles triangles, double scale, bool decompose, const std::string& path);

}  // namespace graspd::engine
