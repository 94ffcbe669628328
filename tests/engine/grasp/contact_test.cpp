#include "engine/grasp/contact.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>

#include "engine/grasp/planner.hpp"
#include "support/bracket.hpp"
#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

/// A curled hand around the grasp centre, and the object placed there.
struct Scene {
  std::shared_ptr<const Model> model;
  HandConfiguration q;
  Pose world_T_object;
};

Scene curled_scene(std::mt19937& rng) {
  Scene s;
  s.model = load_model(test::default_config());
  const Model& m = *s.model;
  s.q.theta_rad.resize(m.finger_dof_count());
  for (int i = 0; i < m.finger_dof_count(); ++i) {
    const JointModel& j = m.robot.joints[m.robot.dof_joints[m.hand.finger_dofs[i]]];
    const double home = m.hand.home_finger_rad[i];
    s.q.theta_rad[i] = std::clamp(home + std::uniform_real_distribution<double>(-0.3, 1.2)(rng), j.lower_rad, j.upper_rad);
  }
  s.q.world_T_palm.rotation = rotation_from_rpy(M_PI + 0.2, 0.1, -0.3);
  s.q.world_T_palm.translation_m = {0.45, 0.05, 0.95};
  s.world_T_object.rotation = rotation_from_rpy(0.4, -0.7, 0.9);
  s.world_T_object.translation_m = s.q.world_T_palm * m.hand.grasp_centre_palm_m +
                                   Vec3(std::uniform_real_distribution<double>(-0.01, 0.01)(rng), 0.005, -0.004);
  return s;
}

ContactState contacts_at(const Model& m, const HandConfiguration& q, const ObjectModel& object, const Pose& world_T_object) {
  KinematicsData kin;
  resize_kinematics(m.robot, kin);
  ContactState c;
  resize_contacts(m, c);
  hand_forward_kinematics(m, q.world_T_palm, q.theta_rad, kin);
  compute_contacts(m, kin, object, world_T_object, c);
  return c;
}

Eigen::VectorXd distances(const Model& m, const HandConfiguration& q, const ObjectModel& object, const Pose& world_T_object) {
  return contacts_at(m, q, object, world_T_object).distance_m;
}

HandConfiguration moved(const HandConfiguration& q, const Eigen::VectorXd& dtheta, const Vec6& dpalm, double t) {
  HandConfiguration out = q;
  out.theta_rad += t * dtheta;
  out.world_T_palm = displace(q.world_T_palm, t * dpalm);
  return out;
}

// Eqn (6): dl/dt = N^T (J dtheta/dt + H dp/dt - C dc/dt), against central differences of l,
// with hand and object moving and rotating, for every object shape.
TEST(Eqn6, MatchesCentralDifferencesForEveryShape) {
  std::mt19937 rng(42);
  std::normal_distribution<double> g(0.0, 1.0);
  int checked_outside = 0, checked_inside = 0;
  for (const ObjectModel& object : test::every_shape()) {
    for (int trial = 0; trial < 12; ++trial) {
      Scene s = curled_scene(rng);
      const Model& m = *s.model;
      Eigen::VectorXd dtheta(m.finger_dof_count());
      for (auto& v : dtheta) v = g(rng);
      Vec6 dpalm, dc;
      for (int i = 0; i < 6; ++i) {
        dpalm[i] = (i < 3 ? 0.1 : 1.0) * g(rng);
        dc[i] = (i < 3 ? 0.1 : 1.0) * g(rng);
      }
      const ContactState c = contacts_at(m, s.q, object, s.world_T_object);
      const Eqn6Matrices e = eqn6_matrices(c, s.q.world_T_palm.translation_m, s.world_T_object.translation_m);
      const Eigen::VectorXd predicted = e.N.transpose() * (e.J * dtheta + e.H * dpalm - e.C * dc);

      const double h = 1e-6;
      const Eigen::VectorXd plus = distances(m, moved(s.q, dtheta, dpalm, h), object, displace(s.world_T_object, h * dc));
      const Eigen::VectorXd minus = distances(m, moved(s.q, dtheta, dpalm, -h), object, displace(s.world_T_object, -h * dc));
      const Eigen::VectorXd numeric = (plus - minus) / (2 * h);
      for (int k = 0; k < m.pad_count(); ++k) {
        EXPECT_NEAR(predicted[k], numeric[k], 1e-6 * (1.0 + std::abs(numeric[k])))
            << object.name << " trial " << trial << " pad " << k << " l = " << c.distance_m[k];
        (c.distance_m[k] > 0 ? checked_outside : checked_inside)++;
      }
      // G = N^T [J H] is the object-still part of Eqn (6).
      Eigen::MatrixXd G(m.pad_count(), m.finger_dof_count() + 6);
      grasp_matrix_G(c, s.q.world_T_palm.translation_m, G);
      Eigen::MatrixXd NtJH(m.pad_count(), m.finger_dof_count() + 6);
      NtJH << e.N.transpose() * e.J, e.N.transpose() * e.H;
      EXPECT_LT((G - NtJH).norm(), 1e-12);
    }
  }
  EXPECT_GT(checked_outside, 20);
  EXPECT_GT(checked_inside, 5);
}

// A step along (I - G^+ G) x leaves l unchanged to first order; a random step does not.
TEST(NullSpace, StepKeepsContactDistancesToSecondOrder) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  for (const ObjectModel& object : test::every_shape()) {
    Scene s = curled_scene(rng);
    const Model& m = *s.model;
    const int n = m.finger_dof_count() + 6;
    const ContactState c = contacts_at(m, s.q, object, s.world_T_object);
    Eigen::MatrixXd G(m.pad_count(), n);
    grasp_matrix_G(c, s.q.world_T_palm.translation_m, G);
    const Eigen::MatrixXd G_pinv = G.completeOrthogonalDecomposition().pseudoInverse();
    Eigen::VectorXd x(n);
    for (auto& v : x) v = g(rng);
    x.tail<6>() *= 0.1;
    const Eigen::VectorXd null_dir = (Eigen::MatrixXd::Identity(n, n) - G_pinv * G) * x;
    auto change = [&](const Eigen::VectorXd& dir, double eps) {
      const HandConfiguration q2 = moved(s.q, dir.head(m.finger_dof_count()), dir.tail<6>(), eps);
      return (distances(m, q2, object, s.world_T_object) - c.distance_m).norm();
    };
    const double e1 = 1e-3, e2 = 1e-4;
    // Second order: shrinking the step 10x shrinks the change ~100x.
    EXPECT_LT(change(null_dir, e2), 0.03 * change(null_dir, e1) + 1e-12) << object.name;
    EXPECT_LT(change(null_dir, e2) / e2, 1e-2 * change(x, e2) / e2 + 1e-9) << object.name;
    // G predicts the first-order change of a generic step.
    const Eigen::VectorXd dl = G * x;
    const HandConfiguration q2 = moved(s.q, x.head(m.finger_dof_count()), x.tail<6>(), e2);
    const Eigen::VectorXd actual = (distances(m, q2, object, s.world_T_object) - c.distance_m) / e2;
    EXPECT_LT((actual - dl).norm(), 1e-2 * (1.0 + dl.norm())) << object.name;
  }
}

TEST(Compensation, PalmCarriedWithTheObjectKeepsContactDistances) {
  std::mt19937 rng(9);
  std::normal_distribution<double> g(0.0, 1.0);
  for (const ObjectModel& object : test::every_shape()) {
    Scene s = curled_scene(rng);
    const Model& m = *s.model;
    Vec6 dc;
    for (int i = 0; i < 6; ++i) dc[i] = (i < 3 ? 0.1 : 1.0) * g(rng);
    const Mat6 V = object_to_palm_twist(s.q.world_T_palm.translation_m, s.world_T_object.translation_m);
    const Eigen::VectorXd before = distances(m, s.q, object, s.world_T_object);
    const double h = 1e-5;
    const HandConfiguration q2 = moved(s.q, Eigen::VectorXd::Zero(m.finger_dof_count()), V * dc, h);
    const Eigen::VectorXd after = distances(m, q2, object, displace(s.world_T_object, h * dc));
    EXPECT_LT((after - before).norm() / h, 1e-3) << object.name;
  }
}

/// A pad in a bracket's inner corner: the planner's contact is on the inner faces (the L's real
/// surface), at the corner's free distance, not inside the hull that fills the notch.
TEST(Contact, APadInABracketsInnerCornerSeesTheRealSurface) {
  auto model = load_model(test::default_config());
  std::vector<std::string> warnings;
  const ObjectModel bracket = object_from_mesh(test::data_path("meshes/bracket.obj"), 0.1, 1.0, warnings);
  ASSERT_TRUE(std::holds_alternative<ConvexParts>(bracket.shape));
  ObjectModel hull = bracket;
  hull.shape = std::get<ConvexParts>(bracket.shape).hull;
  const Vec3 offset = load_mesh(test::data_path("meshes/bracket.obj"), 1.0, true).centroid_offset_m;
  Pose world_T_object;
  world_T_object.rotation = rotation_from_rpy(0.3, -0.2, 0.5);
  world_T_object.translation_m = {0.45, 0.0, 0.8};
  ContactState contacts;
  resize_contacts(*model, contacts);
  // Points of the notch's free space: 5 mm to 2 cm from the nearer leg.
  for (const Vec3& corner_file : {Vec3(0.015, 0.0, 0.03), Vec3(0.03, 0.01, 0.02), Vec3(0.025, -0.005, 0.025)}) {
    ASSERT_TRUE(test::in_bracket_notch(corner_file));
    const double truth = test::bracket_distance_file(corner_file);
    contacts.pad_point_world_m.col(0) = world_T_object * (corner_file - offset);
    update_object_contact(hull, world_T_object, 0, contacts);
    EXPECT_LT(contacts.distance_m[0], 0.0) << "the hull fills the notch";
    update_object_contact(bracket, world_T_object, 0, contacts);
    EXPECT_NEAR(contacts.distance_m[0], truth, 1e-4);
    const Vec3 o_file = world_T_object.inverse() * Vec3(contacts.object_point_world_m.col(0)) + offset;
    EXPECT_NEAR(test::bracket_distance_file(o_file), 0.0, 1e-4);
    // The normal points out of an inner face, into the notch (+x or +z of the file frame).
    const Vec3 n_file = world_T_object.rotation.transpose() * Vec3(contacts.object_normal_world.col(0));
    EXPECT_GT(std::max(n_file.x(), n_file.z()), 0.99);
  }
}

}  // namespace
}  // namespace graspd::engine

namespace graspd::engine {
namespace {

double angle_rad(const Vec3& a, const Vec3& b) { return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)); }

// A pad slides across the edge between a box's +x and +y faces 0.1 mm off the surface, turning to
// face the box as a fingertip rolling over it would. The point normal jumps from +x to +y at the
// edge; the patch normal is +x while the patch lies on the face, turns monotonically, by at most a
// few degrees per 0.1 mm, is near the diagonal at the edge, and is +y beyond.
TEST(PatchNormal, TurnsSmoothlyOverABoxEdgeAndIsTheFaceNormalOnAFace) {
  const Shape box = Box{Vec3(0.03, 0.03, 0.03)};
  const double r = 0.008, off = 1e-4;
  const Vec3 ex = Vec3::UnitX(), ey = Vec3::UnitY();
  Vec3 previous = Vec3::Zero(), previous_point = Vec3::Zero();
  double previous_angle = -1.0, largest_step = 0.0, largest_point_step = 0.0;
  for (int i = 0; i <= 400; ++i) {
    const double s = -0.02 + 1e-4 * i + 0.5e-4;  // arc coordinate: < 0 along the +x face, > 0 along +y
    const Vec3 x = s < 0 ? Vec3(0.03 + off, 0.03 + s, 0.0) : Vec3(0.03 - s, 0.03 + off, 0.0);
    const double phi = 0.5 * M_PI * std::clamp((s + r) / (2.0 * r), 0.0, 1.0);
    const Vec3 pad_normal = -Vec3(std::cos(phi), std::sin(phi), 0.0);
    const Vec3 n = patch_normal(box, x, pad_normal, r);
    const Vec3 n_point = nearest_surface_point(box, x).normal;
    EXPECT_NEAR(n.norm(), 1.0, 1e-12);
    if (s <= -r) EXPECT_LT(angle_rad(n, ex), 1e-9) << s;  // the whole patch over the +x face
    if (s >= r) EXPECT_LT(angle_rad(n, ey), 1e-9) << s;
    const double angle = std::atan2(n.y(), n.x());  // 0 at +x, pi/2 at +y
    if (i > 0) {
      EXPECT_GE(angle, previous_angle - 1e-12) << s;
      largest_step = std::max(largest_step, angle_rad(n, previous));
      largest_point_step = std::max(largest_point_step, angle_rad(n_point, previous_point));
    }
    previous = n;
    previous_angle = angle;
    previous_point = n_point;
  }
  EXPECT_LT(largest_step, 5.0 * M_PI / 180.0);
  EXPECT_GT(largest_point_step, 80.0 * M_PI / 180.0) << "the point normal jumps at the edge";
  const Vec3 at_edge = patch_normal(box, Vec3(0.03 + off, 0.03 + off, 0.0), -(ex + ey).normalized(), r);
  EXPECT_LT(angle_rad(at_edge, ex + ey), 0.05);
}

// The same slide with the pad tilted 40 degrees further (about the edge's axis), as a pad the
// null space has rolled off the surface: its ring dips r sin 40 = 0.64 r, below the patch's lift of
// r / 2, so two samples lie inside the box. Inside, the nearest face is whichever is nearer, and
// near the edge it flips from +x to +y at once; those samples fade out as they near the surface
// instead, so the patch normal still turns by at most a few degrees per 0.1 mm, and on the face
// it is the face normal.
TEST(PatchNormal, ATiltedPadsNormalTurnsSmoothlyWhereItsRingDipsInside) {
  const Shape box = Box{Vec3(0.03, 0.03, 0.03)};
  const double r = 0.008, off = 1e-4, tilt = 40.0 * M_PI / 180.0;
  for (const double sign : {1.0, -1.0}) {
    Vec3 previous = Vec3::Zero();
    double largest_step = 0.0;
    for (int i = 0; i <= 400; ++i) {
      const double s = -0.02 + 1e-4 * i + 0.5e-4;
      const Vec3 x = s < 0 ? Vec3(0.03 + off, 0.03 + s, 0.0) : Vec3(0.03 - s, 0.03 + off, 0.0);
      const double phi = 0.5 * M_PI * std::clamp((s + r) / (2.0 * r), 0.0, 1.0) + sign * tilt;
      const Vec3 n = patch_normal(box, x, -Vec3(std::cos(phi), std::sin(phi), 0.0), r);
      EXPECT_NEAR(n.norm(), 1.0, 1e-12);
      if (s <= -2.0 * r) EXPECT_LT(angle_rad(n, Vec3::UnitX()), 1e-9) << s;  // the ring over the +x face
      if (i > 0) largest_step = std::max(largest_step, angle_rad(n, previous));
      previous = n;
    }
    EXPECT_LT(largest_step, 5.0 * M_PI / 180.0) << "tilt " << sign * 40 << " degrees";
  }
}

// On smooth shapes n_k stays the normal at the nearest point (continuous already); edged shapes
// use the patch only with a positive radius.
TEST(PatchNormal, SmoothShapesAndAZeroRadiusKeepThePointNormal) {
  for (const Shape& shape : {Shape{Sphere{0.03}}, Shape{Capsule{0.025, 0.03}}, Shape{Ellipsoid{Vec3(0.04, 0.03, 0.025)}}})
    EXPECT_FALSE(uses_patch_normal(shape, 0.008));
  for (const Shape& shape : {Shape{Box{Vec3(0.03, 0.03, 0.03)}}, Shape{Cylinder{0.03, 0.05}}}) {
    EXPECT_TRUE(uses_patch_normal(shape, 0.008));
    EXPECT_FALSE(uses_patch_normal(shape, 0.0));
  }
  auto model = load_model(test::default_config());
  ContactState contacts;
  resize_contacts(*model, contacts);
  set_patch_radii(*model, 1.0, contacts);
  const ObjectModel sphere = test::every_shape()[0];
  contacts.pad_point_world_m.col(0) = Vec3(0.01, 0.02, 0.05);
  contacts.pad_normal_world.col(0) = Vec3(-0.2, -0.3, -1.0).normalized();
  update_object_contact(sphere, Pose(), 0, contacts);
  EXPECT_NEAR(contacts.object_normal_world.col(0).dot(Vec3(0.01, 0.02, 0.05).normalized()), 1.0, 1e-12);
}

// The contacts take each pad's radius times planner.normal_patch, and n_k follows it.
TEST(PatchNormal, ContactsUseThePadsRadiusTimesTheParameter) {
  auto model = load_model(test::default_config());
  ContactState contacts;
  resize_contacts(*model, contacts);
  EXPECT_EQ(contacts.patch_radius_m.size(), model->pad_count());
  EXPECT_EQ(contacts.patch_radius_m.maxCoeff(), 0.0) << "point normals until set";
  set_patch_radii(*model, 0.5, contacts);
  for (int k = 0; k < model->pad_count(); ++k)
    EXPECT_DOUBLE_EQ(contacts.patch_radius_m[k], 0.5 * model->hand.pads[static_cast<size_t>(k)].radius_m);
  ObjectModel box = test::every_shape()[1];
  ASSERT_TRUE(std::holds_alternative<Box>(box.shape));
  const Vec3 half = std::get<Box>(box.shape).half_extents_m;
  Pose world_T_object;
  contacts.pad_point_world_m.col(0) = Vec3(half.x() + 1e-4, half.y(), 0.0);  // on the +x face's edge
  contacts.pad_normal_world.col(0) = -Vec3::UnitX();
  update_object_contact(box, world_T_object, 0, contacts);
  const Vec3 n_patch = contacts.object_normal_world.col(0);
  set_patch_radii(*model, 0.0, contacts);
  update_object_contact(box, world_T_object, 0, contacts);
  EXPECT_LT(angle_rad(contacts.object_normal_world.col(0), Vec3::UnitX()), 1e-9);
  EXPECT_GT(n_patch.y(), 0.05) << "half the patch overhangs the edge: n_k turns towards +y";
}

}  // namespace
}  // namespace graspd::engine
