// The classic quality measures against closed forms: the hull machinery on polytopes whose inner
// radius is known, symmetric contacts on a sphere, a parallel-jaw grasp of a box, and grasps that
// cannot be in equilibrium.
#include "engine/grasp/quality.hpp"

#include <Eigen/Geometry>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include "engine/model/params.hpp"

namespace graspd::engine {
namespace {

using Wrenches = Eigen::Matrix<double, 6, Eigen::Dynamic>;

/// Contacts at object points `points` (object at the origin) with outward normals `normals`.
ContactState contacts_at(const std::vector<Vec3>& points, const std::vector<Vec3>& normals) {
  ContactState c;
  const auto m = static_cast<Eigen::Index>(points.size());
  c.object_point_world_m.resize(3, m);
  c.object_normal_world.resize(3, m);
  c.pad_point_world_m.resize(3, m);
  c.pad_normal_world.resize(3, m);
  c.distance_m.setZero(m);
  for (Eigen::Index k = 0; k < m; ++k) {
    c.object_point_world_m.col(k) = points[static_cast<size_t>(k)];
    c.object_normal_world.col(k) = normals[static_cast<size_t>(k)].normalized();
    c.pad_point_world_m.col(k) = c.object_point_world_m.col(k);
    c.pad_normal_world.col(k) = -c.object_normal_world.col(k);
  }
  return c;
}

/// Contacts on a sphere of radius r at the given unit directions.
ContactState on_sphere(double r, const std::vector<Vec3>& directions) {
  std::vector<Vec3> points, normals;
  for (const Vec3& d : directions) {
    points.push_back(r * d.normalized());
    normals.push_back(d.normalized());
  }
  return contacts_at(points, normals);
}

std::vector<Vec3> equator(int n, double phase = 0.0) {
  std::vector<Vec3> d;
  for (int k = 0; k < n; ++k) d.emplace_back(std::cos(phase + 2 * M_PI * k / n), std::sin(phase + 2 * M_PI * k / n), 0.0);
  return d;
}

std::vector<Vec3> tetrahedron() {
  return {Vec3(1, 1, 1), Vec3(1, -1, -1), Vec3(-1, 1, -1), Vec3(-1, -1, 1)};
}

/// The support function h(u) = max_i u . w_i / |u| of the edge wrenches: an upper bound of Q1 in
/// every direction, and exact for Q1 at the nearest facet.
double support(const Wrenches& W, const Vec6& u) { return (u.normalized().transpose() * W).maxCoeff(); }

TEST(Quality, CrossPolytopeAndCubeHaveTheirInnerRadii) {
  // The points +-e_i: the cross-polytope, inner radius 1/sqrt(6). As six contacts of two edges
  // each, the L-infinity sum is the cube [-1, 1]^6: inner radius 1. Volume of the cross-polytope:
  // 2^6 / 6!.
  Wrenches W(6, 12);
  for (int i = 0; i < 6; ++i) {
    W.col(2 * i) = Vec6::Unit(i);
    W.col(2 * i + 1) = -Vec6::Unit(i);
  }
  const GraspQuality q = grasp_quality_from_wrenches(W, 2, W.leftCols(2));
  EXPECT_TRUE(q.force_closure);
  EXPECT_EQ(q.wrench_rank, 6);
  EXPECT_NEAR(q.epsilon_l1, 1.0 / std::sqrt(6.0), 1e-12);
  EXPECT_NEAR(q.epsilon_linf, 1.0, 1e-7);  // a joggled hull (QJ): its facets move by about 1e-8
  EXPECT_NEAR(q.volume, 64.0 / 720.0, 1e-12);
  EXPECT_NEAR(q.net_wrench_residual, 0.0, 1e-15);  // e_1 and -e_1 balance
}

TEST(Quality, MinNormPointOfASimplex) {
  // The triangle e1, e2, e3: its nearest point to the origin is the centroid, at 1/sqrt(3).
  WrenchColumns P(6, 3);
  P.setZero();
  for (int i = 0; i < 3; ++i) P(i, i) = 1.0;
  SimplexWeights f;
  EXPECT_NEAR(min_norm_point(P, f), 1.0 / std::sqrt(3.0), 1e-14);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(f[i], 1.0 / 3.0, 1e-14);
  // A point that lies on the hull's face stays exact: (e1 + e2)/2 nearest for e1, e2, e1 + e2.
  WrenchColumns Q(6, 3);
  Q.setZero();
  Q(0, 0) = 1;
  Q(1, 1) = 1;
  Q(0, 2) = Q(1, 2) = 1;
  EXPECT_NEAR(min_norm_point(Q, f), std::sqrt(0.5), 1e-14);
  EXPECT_NEAR(f.sum(), 1.0, 1e-14);
  EXPECT_GE(f.minCoeff(), 0.0);
}

TEST(Quality, MinNormPointMatchesABruteForceSearch) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 3 + trial % 10;
    WrenchColumns P(6, n);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < 6; ++i) P(i, j) = g(rng) + (i == 0 ? 1.5 : 0.0);  // mostly off the origin
    SimplexWeights f;
    const double d = min_norm_point(P, f);
    EXPECT_NEAR((P * f).norm(), d, 1e-12);
    // No random point of the hull is nearer.
    std::gamma_distribution<double> e(1.0, 1.0);
    for (int s = 0; s < 2000; ++s) {
      SimplexWeights w(n);
      for (int j = 0; j < n; ++j) w[j] = e(rng);
      w /= w.sum();
      ASSERT_GE((P * w).norm(), d - 1e-12) << trial;
    }
  }
}

TEST(Quality, ThreeAndFourSymmetricContactsOnASphereCloseWithFriction) {
  const double r = 0.03;
  const FrictionModel friction{0.5, 8, 0.0};
  for (const auto& dirs : {equator(3), tetrahedron()}) {
    const ContactState c = on_sphere(r, dirs);
    const GraspQuality q = grasp_quality(c, Vec3::Zero(), r, friction);
    EXPECT_TRUE(q.force_closure) << dirs.size();
    EXPECT_EQ(q.wrench_rank, 6);
    EXPECT_GT(q.epsilon_l1, 0.0);
    EXPECT_GE(q.epsilon_linf, q.epsilon_l1 - 1e-9);  // each force <= 1 contains sum of forces <= 1
    EXPECT_NEAR(q.net_wrench_residual, 0.0, 1e-12);  // the normals balance without friction
    // Closed form of the bound: a pure force along a cone's axis needs no friction, and a pure
    // torque about a normal through the centre only the friction of the others (<= mu per
    // unit normal force, at lever arm rho): Q1 <= h(u) in every direction.
    const Wrenches W = friction_cone_wrenches(c, Vec3::Zero(), r, friction);
    std::mt19937 rng(1);
    std::normal_distribution<double> g(0.0, 1.0);
    for (int s = 0; s < 500; ++s) {
      Vec6 u;
      for (auto& v : u) v = g(rng);
      ASSERT_LE(q.epsilon_l1, support(W, u) + 1e-12);
    }
  }
  // Three pads at 120 degrees: a vertical force is held by friction alone; the best any edge
  // does is mu (its tangential part), so Q1 <= mu / |(-n + mu t)| ... <= mu.
  const ContactState c3 = on_sphere(r, equator(3));
  const GraspQuality q3 = grasp_quality(c3, Vec3::Zero(), r, friction);
  const Wrenches W3 = friction_cone_wrenches(c3, Vec3::Zero(), r, friction);
  Vec6 up = Vec6::Zero();
  up[2] = 1.0;
  EXPECT_NEAR(support(W3, up), 0.5, 1e-12);
  EXPECT_LE(q3.epsilon_l1, 0.5);
}

TEST(Quality, FrictionlessContactsOnASphereHaveNoTorqueAndNoClosure) {
  // Every normal of a sphere passes through its centre: the wrenches span forces only (rank 3).
  const double r = 0.03;
  for (const auto& dirs : {equator(3), tetrahedron()}) {
    const GraspQuality q = grasp_quality(on_sphere(r, dirs), Vec3::Zero(), r, FrictionModel{0.0, 8, 0.0});
    EXPECT_EQ(q.wrench_rank, dirs.size() == 3 ? 2 : 3) << dirs.size();  // three equatorial normals span a plane
    EXPECT_FALSE(q.force_closure);
    EXPECT_EQ(q.epsilon_l1, 0.0);
    EXPECT_EQ(q.volume, 0.0);
  }
}

TEST(Quality, ParallelJawGraspOfABox) {
  // Jaws on the +-x faces of a box (half extents a): with point contacts the wrenches miss the
  // torque about the jaw axis (rank 5, no closure); a soft finger adds it, and the torque about x
  // then bounds Q1 by the torsion's moment torsion_m / rho per unit force.
  const double a = 0.025, rho = 0.026;
  const ContactState c = contacts_at({Vec3(a, 0, 0), Vec3(-a, 0, 0)}, {Vec3(1, 0, 0), Vec3(-1, 0, 0)});
  const GraspQuality hard = grasp_quality(c, Vec3::Zero(), rho, FrictionModel{0.5, 8, 0.0});
  EXPECT_EQ(hard.wrench_rank, 5);
  EXPECT_FALSE(hard.force_closure);
  EXPECT_EQ(hard.epsilon_l1, 0.0);
  EXPECT_NEAR(hard.net_wrench_residual, 0.0, 1e-15);  // antipodal: equilibrium without friction
  const FrictionModel soft{0.5, 8, 0.002};
  const GraspQuality q = grasp_quality(c, Vec3::Zero(), rho, soft);
  EXPECT_EQ(q.wrench_rank, 6);
  EXPECT_TRUE(q.force_closure);
  Vec6 torque_x = Vec6::Zero();
  torque_x[3] = 1.0;
  const Wrenches W = friction_cone_wrenches(c, Vec3::Zero(), rho, soft);
  EXPECT_NEAR(support(W, torque_x), 0.002 / rho, 1e-12);
  EXPECT_GT(q.epsilon_l1, 0.0);
  EXPECT_LE(q.epsilon_l1, 0.002 / rho + 1e-12);
  // A wider jaw holds a torque about y or z better: epsilon does not fall with the lever arm.
  const ContactState wide = contacts_at({Vec3(2 * a, 0, 0), Vec3(-2 * a, 0, 0)}, {Vec3(1, 0, 0), Vec3(-1, 0, 0)});
  EXPECT_GE(grasp_quality(wide, Vec3::Zero(), rho, soft).epsilon_l1, q.epsilon_l1 - 1e-12);
}

TEST(Quality, UnstableGraspsHaveEpsilonZero) {
  // Two fingers on the same face of a box push it away: no equilibrium, with or without friction.
  const double a = 0.025, rho = 0.026;
  const ContactState same_face =
      contacts_at({Vec3(a, 0.01, 0), Vec3(a, -0.01, 0)}, {Vec3(1, 0, 0), Vec3(1, 0, 0)});
  const GraspQuality q = grasp_quality(same_face, Vec3::Zero(), rho, FrictionModel{0.5, 8, 0.002});
  EXPECT_FALSE(q.force_closure);
  EXPECT_EQ(q.epsilon_l1, 0.0);
  EXPECT_EQ(q.epsilon_linf, 0.0);
  // The nearest combination is the mean push: force 1 along -x, torques cancelling.
  EXPECT_NEAR(q.net_wrench_residual, 1.0, 1e-12);
  // Three fingers whose normals lie in a half-space (0, 45 and 90 degrees on a sphere's equator)
  // cannot balance without friction: the residual is the distance to the segment's nearest point.
  const ContactState fan = on_sphere(0.03, {Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0)});
  EXPECT_NEAR(net_wrench_residual(fan, Vec3::Zero(), 0.03), std::sqrt(0.5), 1e-12);
}

TEST(Quality, TheDefaultPyramidReadsEpsilonWithinTwoPercentWhateverItsTangents) {
  // A circular cone has no preferred tangent; its inscribed pyramid of N edges does: the edges
  // start from a tangent basis picked from the normal's world components, so turning a grasp as a
  // whole turns its pyramids against it and moves its epsilon, though the grasp is the same. With
  // one basis the 8 edges are among the 16 and the 16 among the 32 (angles 2 pi j / N), so the
  // hulls nest and epsilon can only grow with N; the finer the pyramid, the less a turn moves it.
  // Three equatorial pads on a sphere, turned 40 times at random: the default N keeps the spread
  // within 2% (the tables compare grasps 0.2-3% apart, docs/grasp-math.md section 6); 8 did not.
  const double r = 0.03, mu = 0.5;
  const int default_edges = static_cast<int>(Params{}.quality_cone_edges);
  EXPECT_GE(default_edges, 16);
  const std::array<int, 3> edges = {8, 16, 32};
  std::array<double, 3> low{1e9, 1e9, 1e9}, high{0, 0, 0};
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int turn = 0; turn < 40; ++turn) {
    const Eigen::Quaterniond q = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized();
    std::vector<Vec3> dirs = equator(3);
    for (Vec3& d : dirs) d = q * d;
    const ContactState c = on_sphere(r, dirs);
    std::array<double, 3> eps{};
    for (size_t i = 0; i < edges.size(); ++i) {
      const GraspQuality quality = grasp_quality(c, Vec3::Zero(), r, FrictionModel{mu, edges[i], 0.0, false});
      ASSERT_TRUE(quality.force_closure) << edges[i];
      eps[i] = quality.epsilon_l1;
      low[i] = std::min(low[i], eps[i]);
      high[i] = std::max(high[i], eps[i]);
    }
    EXPECT_LE(eps[0], eps[1] + 1e-12) << "nested pyramids: 8 edges inside 16";
    EXPECT_LE(eps[1], eps[2] + 1e-12) << "nested pyramids: 16 edges inside 32";
  }
  EXPECT_LT(low[0] / high[0], 0.97) << "8 edges: a turn of the whole grasp moves epsilon by more than 3%";
  EXPECT_GE(low[1] / high[1], 0.98) << "16 edges: within 2%";
  EXPECT_GE(low[2] / high[2], 0.99) << "32 edges: within 1%";
}

}  // namespace
}  // namespace graspd::engine
