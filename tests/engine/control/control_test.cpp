#include "engine/control/control.hpp"

#include <gtest/gtest.h>

#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

Eigen::VectorXd home_q(const Model& m) {
  Eigen::VectorXd q = Eigen::VectorXd::Zero(m.robot.dof_count());
  for (size_t i = 0; i < m.hand.arm_dofs.size(); ++i) q[m.hand.arm_dofs[i]] = m.hand.home_arm_rad[i];
  for (size_t i = 0; i < m.hand.finger_dofs.size(); ++i) q[m.hand.finger_dofs[i]] = m.hand.home_finger_rad[i];
  return q;
}

TEST(ArmIk, ReachesAPalmPoseNearHome) {
  auto m = load_model(test::default_config());
  ArmIkData ik;
  resize_arm_ik(*m, ik);
  Eigen::VectorXd q = home_q(*m);
  forward_kinematics(m->robot, m->world_T_robot_base, q, ik.kin);
  Pose target = ik.kin.world_T_link[m->hand.palm_link];
  target.translation_m += Vec3(0.05, -0.04, -0.06);
  target.rotation = so3_exp(Vec3(0.1, -0.15, 0.2)) * target.rotation;
  Params p = m->defaults;
  double error = 1;
  for (int i = 0; i < 3000 && error > 1e-6; ++i) error = arm_ik_step(*m, p, target, q, ik);
  EXPECT_LT(error, 1e-5);
  // Joints stay inside their limits.
  for (int dof : m->hand.arm_dofs) {
    const JointModel& j = m->robot.joints[m->robot.dof_joints[dof]];
    EXPECT_GE(q[dof], j.lower_rad);
    EXPECT_LE(q[dof], j.upper_rad);
  }
}

TEST(ArmIk, NullSpaceMotionLeavesThePalmPut) {
  auto m = load_model(test::default_config());
  ArmIkData ik;
  resize_arm_ik(*m, ik);
  Eigen::VectorXd q = home_q(*m);
  q[m->hand.arm_dofs[2]] += 0.3;  // away from the home posture
  forward_kinematics(m->robot, m->world_T_robot_base, q, ik.kin);
  const Pose target = ik.kin.world_T_link[m->hand.palm_link];
  Params p = m->defaults;
  p.ik_posture_gain = 5.0;
  const double start_dev = (q[m->hand.arm_dofs[2]] - m->hand.home_arm_rad[2]);
  for (int i = 0; i < 2000; ++i) arm_ik_step(*m, p, target, q, ik);
  forward_kinematics(m->robot, m->world_T_robot_base, q, ik.kin);
  EXPECT_LT(twist_between(ik.kin.world_T_link[m->hand.palm_link], target).norm(), 1e-4);
  EXPECT_LT(std::abs(q[m->hand.arm_dofs[2]] - m->hand.home_arm_rad[2]), std::abs(start_dev));
}

// Gravity torques are the gradient of the potential energy: tau = dV/dq, V = -sum m g . com.
TEST(Gravity, TorquesAreThePotentialGradient) {
  auto m = load_model(test::default_config());
  KinematicsData kin;
  resize_kinematics(m->robot, kin);
  const Vec3 g(0, 0, -9.81);
  auto potential = [&](const Eigen::VectorXd& q) {
    forward_kinematics(m->robot, m->world_T_robot_base, q, kin);
    double V = 0;
    for (size_t l = 0; l < m->robot.links.size(); ++l)
      V -= m->robot.links[l].mass_kg * g.dot(kin.world_T_link[l] * m->robot.links[l].link_T_com.translation_m);
    return V;
  };
  Eigen::VectorXd q = home_q(*m);
  q.array() += 0.1;
  forward_kinematics(m->robot, m->world_T_robot_base, q, kin);
  Eigen::VectorXd tau(m->robot.dof_count());
  gravity_torques(*m, kin, g, tau);
  for (int d = 0; d < m->robot.dof_count(); ++d) {
    Eigen::VectorXd qp = q, qm = q;
    qp[d] += 1e-6;
    qm[d] -= 1e-6;
    EXPECT_NEAR(tau[d], (potential(qp) - potential(qm)) / 2e-6, 1e-5 * (1 + std::abs(tau[d]))) << "dof " << d;
  }
}

TEST(Servo, ClampsToEffortLimits) {
  auto m = load_model(test::default_config());
  const int n = m->robot.dof_count();
  Eigen::VectorXd target = Eigen::VectorXd::Constant(n, 100.0), zero = Eigen::VectorXd::Zero(n), tau(n);
  servo_torques(*m, m->defaults, target, zero, zero, zero, zero, tau);
  for (int d = 0; d < n; ++d) EXPECT_DOUBLE_EQ(tau[d], m->robot.joints[m->robot.dof_joints[d]].effort_limit);
}

TEST(Drag, CriticallyDampedAndClamped) {
  Params p;
  const double mass = 0.2;
  // Far away: the force is clamped.
  EXPECT_NEAR(drag_force(p, mass, Vec3::Zero(), Vec3::Zero(), Vec3(10, 0, 0)).norm(), p.drag_max_force_N, 1e-12);
  // A point mass on the spring comes to the target without overshoot.
  Vec3 x(0, 0, 0), v(0, 0, 0);
  const Vec3 target(0.02, 0, 0);
  double max_x = 0;
  for (int i = 0; i < 5000; ++i) {  // 0.5 s: ten time constants of omega = 20 rad/s
    v += drag_force(p, mass, x, v, target) / mass * 1e-4;
    x += v * 1e-4;
    max_x = std::max(max_x, x.x());
  }
  EXPECT_NEAR(x.x(), 0.02, 1e-4);
  EXPECT_LT(max_x, 0.02 * 1.01);
}

}  // namespace
}  // namespace graspd::engine
