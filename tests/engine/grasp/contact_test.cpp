#include "engine/grasp/contact.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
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
