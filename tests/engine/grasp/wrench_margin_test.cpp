// The wrench margin (engine/grasp/wrench_margin.hpp) against closed forms, against the exact
// Ferrari-Canny epsilon it bounds, and its partials against central differences.
#include "engine/grasp/wrench_margin.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "engine/grasp/quality.hpp"

namespace graspd::engine {
namespace {

ContactState on_unit_sphere(const std::vector<Vec3>& directions) {
  ContactState c;
  const auto m = static_cast<Eigen::Index>(directions.size());
  c.object_point_world_m.resize(3, m);
  c.object_normal_world.resize(3, m);
  c.pad_point_world_m.resize(3, m);
  c.pad_normal_world.resize(3, m);
  c.distance_m.setZero(m);
  for (Eigen::Index k = 0; k < m; ++k) {
    const Vec3 n = directions[static_cast<size_t>(k)].normalized();
    c.object_point_world_m.col(k) = n;
    c.object_normal_world.col(k) = n;
    c.pad_point_world_m.col(k) = n;
    c.pad_normal_world.col(k) = -n;
  }
  return c;
}

std::vector<Vec3> equator(int n) {
  std::vector<Vec3> d;
  for (int k = 0; k < n; ++k) d.emplace_back(std::cos(2 * M_PI * k / n), std::sin(2 * M_PI * k / n), 0.0);
  return d;
}

TEST(WrenchMargin, AnAntipodalPinchHoldsAMomentAboutItsAxisOnlyByTorsion) {
  // Two opposed contacts on the x axis: a moment about x meets lever arms along x (no moment from
  // the cones) and only the torsion g = torsion / rho; every other direction holds more.
  const ContactState c = on_unit_sphere({Vec3::UnitX(), -Vec3::UnitX()});
  EXPECT_NEAR(wrench_margin(c, Pose::identity(), 1.0, {0.5, 0.02, 1e-7}, Vec6::Zero()).hard_min, 0.02, 1e-5);
  EXPECT_NEAR(wrench_margin(c, Pose::identity(), 2.0, {0.5, 0.02, 1e-7}, Vec6::Zero()).hard_min, 0.01, 1e-5) << "torques over rho";
  EXPECT_NEAR(wrench_margin(c, Pose::identity(), 1.0, {0.5, 0.0, 1e-7}, Vec6::Zero()).hard_min, 0.0, 1e-5) << "point contacts";
}

TEST(WrenchMargin, ThreeContactsAt120DegreesHoldMuSin120AgainstTheirWeakestMoment) {
  // Contacts on the equator at 0, 120, 240 degrees: the moment about x is held by the tangential
  // forces of the contacts at 120 and 240 degrees, lever arm sin(120) each: mu sqrt(3)/2.
  const double mu = 0.5;
  const WrenchMargin m = wrench_margin(on_unit_sphere(equator(3)), Pose::identity(), 1.0, {mu, 0.0, 1e-7}, Vec6::Zero());
  EXPECT_NEAR(m.hard_min, mu * std::sqrt(3.0) / 2.0, 1e-6);
  EXPECT_LT(m.margin, m.hard_min);
  EXPECT_GT(m.margin, m.hard_min - 0.01 * std::log(72.0));
}

TEST(WrenchMargin, OneContactCannotHoldThePullAwayFromIt) {
  // A single contact on top pushes down only: the support along its outward normal is -1.
  const WrenchMargin m = wrench_margin(on_unit_sphere({Vec3::UnitZ()}), Pose::identity(), 1.0, {0.5, 0.0, 0.01}, Vec6::Zero());
  EXPECT_NEAR(m.hard_min, -1.0, 1e-6);
}

TEST(WrenchMargin, BoundsTheFerrariCannyEpsilonFromAboveAndTurnsWithTheObject) {
  std::mt19937 rng(7);
  std::normal_distribution<double> gauss;
  const FrictionModel fine{0.5, 32, 0.0, false};  // a 32-edge pyramid lies inside the circular cone
  int closures = 0;
  for (int trial = 0; trial < 30; ++trial) {
    std::vector<Vec3> d;
    for (int k = 0; k < 3 + trial % 3; ++k) d.emplace_back(gauss(rng), gauss(rng), gauss(rng));
    const ContactState c = on_unit_sphere(d);
    const WrenchMargin m = wrench_margin(c, Pose::identity(), 1.0, {0.5, 0.0, 0.01}, Vec6::Zero());
    const GraspQuality q = grasp_quality(c, Vec3::Zero(), 1.0, fine);
    if (q.force_closure) {
      EXPECT_GE(m.hard_min, q.epsilon_l1 - 1e-9) << "trial " << trial;
      ++closures;
    }
    // The directions are the object's: turning the object and its contacts together changes nothing.
    Pose turned;
    turned.rotation = Eigen::AngleAxisd(0.3 + trial, Vec3(1, 2, 3).normalized()).toRotationMatrix();
    turned.translation_m = Vec3(0.4, -0.1, 0.7);
    ContactState moved = c;
    for (Eigen::Index k = 0; k < c.distance_m.size(); ++k) {
      moved.object_point_world_m.col(k) = turned * c.object_point_world_m.col(k);
      moved.object_normal_world.col(k) = turned.rotation * c.object_normal_world.col(k);
    }
    EXPECT_NEAR(wrench_margin(moved, turned, 1.0, {0.5, 0.0, 0.01}, Vec6::Zero()).margin, m.margin, 1e-12);
  }
  EXPECT_GE(closures, 8) << "the bound was checked on enough force-closure grasps";
}

ContactState in_frame(const std::vector<Vec3>& points, const std::vector<Vec3>& normals) {
  ContactState c = on_unit_sphere(normals);
  for (size_t k = 0; k < points.size(); ++k) {
    c.object_point_world_m.col(static_cast<Eigen::Index>(k)) = points[k];
    c.pad_point_world_m.col(static_cast<Eigen::Index>(k)) = points[k];
  }
  return c;
}

TEST(WrenchMargin, TheTrackedDirectionFindsAWeaknessTheFixedOnesMiss) {
  // A four-finger grasp of a capsule (radius 25 mm, rho 33 mm) as headless fig12 ends with the
  // null-space term: the fixed directions read 0.30; the weak direction mixes a sideways force
  // with a tilting moment, and the exact epsilon is under 0.03.
  const ContactState c = in_frame({Vec3(-0.0140, -0.0207, 0.0125), Vec3(0.0239, -0.0074, 0.0248),
                                   Vec3(0.0138, 0.0209, 0.0125), Vec3(-0.0066, 0.0241, -0.0135)},
                                  {Vec3(-0.558, -0.830, 0), Vec3(0.955, -0.297, 0), Vec3(0.551, 0.835, 0),
                                   Vec3(-0.263, 0.965, 0)});
  const double rho = 0.0333;
  const MarginModel cones{0.5, 0.001, 0.01};
  const double epsilon = grasp_quality(c, Vec3::Zero(), rho, {0.5, 32, 0.001, false}).epsilon_l1;
  ASSERT_GT(epsilon, 0.0);
  ASSERT_LT(epsilon, 0.05);
  EXPECT_GT(wrench_margin(c, Pose::identity(), rho, cones, Vec6::Zero()).hard_min, 5 * epsilon) << "fixed directions";
  Vec6 tracked = Vec6::Zero();
  MarginExplorers explorers = MarginExplorers::Zero();
  int tick = 0;
  while (tick < 30) track_margin_direction(c, Pose::identity(), rho, cones, {3, 3}, {tracked, explorers, tick});
  // The tracked direction's support with a hard maximum over the contacts (the soft maximum lies
  // above it by up to softness * ln m_c where contacts tie, as they do at the minimum).
  const double found = wrench_margin(c, Pose::identity(), rho, {cones.mu, cones.torsion_m, 1e-7}, tracked).hard_min;
  EXPECT_GE(found, epsilon - 1e-9);
  EXPECT_LT(found, 1.15 * epsilon) << "within the 32-edge pyramid's gap to the circular cone";
}

// The tracker is a local descent with restarts (3 explorers from the 2nd-25th lowest fixed
// directions): the support has local minima on the sphere, and a restart may miss the basin of the
// global one. Measured: within 15% + 0.02 of the exact epsilon on all but one of the force-closure
// grasps below (trial 15: 0.064 against 0.034). The test asserts the bound on nine in ten, and
// that the tracked support never falls below the exact epsilon (it is an upper bound).
TEST(WrenchMargin, TrackedMarginFollowsTheEpsilonOfRandomGrasps) {
  std::mt19937 rng(11);
  std::normal_distribution<double> gauss;
  const MarginModel cones{0.5, 0.0, 0.005};
  int checked = 0, within = 0;
  for (int trial = 0; trial < 30; ++trial) {
    std::vector<Vec3> d;
    for (int k = 0; k < 3 + trial % 3; ++k) d.emplace_back(gauss(rng), gauss(rng), gauss(rng));
    const ContactState c = on_unit_sphere(d);
    const GraspQuality q = grasp_quality(c, Vec3::Zero(), 1.0, {0.5, 32, 0.0, false});
    if (!q.force_closure) continue;
    Vec6 tracked = Vec6::Zero();
    MarginExplorers explorers = MarginExplorers::Zero();
    int tick = 0;  // 3 explorers, 8 ticks each: 18 restarts by tick 50
    while (tick < 50) track_margin_direction(c, Pose::identity(), 1.0, cones, {3, 3}, {tracked, explorers, tick});
    const double found = wrench_margin(c, Pose::identity(), 1.0, {cones.mu, cones.torsion_m, 1e-7}, tracked).hard_min;
    EXPECT_GE(found, q.epsilon_l1 - 1e-9) << "trial " << trial;
    if (found < 1.15 * q.epsilon_l1 + 0.02) ++within;
    else std::printf("trial %d: tracked %.4f, exact %.4f\n", trial, found, q.epsilon_l1);
    ++checked;
  }
  std::printf("%d of %d within\n", within, checked);
  EXPECT_GE(checked, 8);
  EXPECT_GE(10 * within, 9 * checked) << within << " of " << checked << " within 15% + 0.02 of the exact epsilon";
}

TEST(WrenchMargin, PartialsMatchCentralDifferences) {
  const ContactState base = on_unit_sphere({Vec3(1, 0.2, 0.1), Vec3(-0.6, 0.8, -0.2), Vec3(-0.5, -0.9, 0.3)});
  Pose pose;
  pose.translation_m = Vec3(0.05, -0.02, 0.01);
  const MarginModel cones{0.5, 0.003, 0.02};
  const double rho = 0.8;
  Vec6 tracked = Vec6::Zero();
  MarginExplorers explorers = MarginExplorers::Zero();
  int tick = 0;
  track_margin_direction(base, pose, rho, cones, {20, 0}, {tracked, explorers, tick});  // a constant of the margin below
  ASSERT_NEAR(tracked.norm(), 1.0, 1e-12);
  Eigen::Matrix3Xd d_normal = Eigen::Matrix3Xd::Zero(3, 3), d_point = Eigen::Matrix3Xd::Zero(3, 3);
  const MarginPartials into{&d_normal, &d_point, 1.0};
  wrench_margin(base, pose, rho, cones, tracked, &into);
  const double h = 1e-6;
  for (Eigen::Index k = 0; k < 3; ++k)
    for (int i = 0; i < 3; ++i) {
      ContactState plus = base, minus = base;
      plus.object_normal_world(i, k) += h;
      minus.object_normal_world(i, k) -= h;
      const double dn = (wrench_margin(plus, pose, rho, cones, tracked).margin - wrench_margin(minus, pose, rho, cones, tracked).margin) / (2 * h);
      EXPECT_NEAR(d_normal(i, k), dn, 1e-6 * std::max(1.0, std::abs(dn))) << "n " << k << " " << i;
      plus = base;
      minus = base;
      plus.object_point_world_m(i, k) += h;
      minus.object_point_world_m(i, k) -= h;
      const double dp = (wrench_margin(plus, pose, rho, cones, tracked).margin - wrench_margin(minus, pose, rho, cones, tracked).margin) / (2 * h);
      EXPECT_NEAR(d_point(i, k), dp, 1e-6 * std::max(1.0, std::abs(dp))) << "o " << k << " " << i;
    }
}

}  // namespace
}  // namespace graspd::engine
