#include "engine/control/control.hpp"

#include <algorithm>
#include <cmath>

namespace graspd::engine {

void resize_arm_ik(const Model& model, ArmIkData& d) {
  const auto n = static_cast<Eigen::Index>(model.hand.arm_dofs.size());
  resize_kinematics(model.robot, d.kin);
  d.jacobian.setZero(6, n);
  d.JJt.setZero(6, 6);
  d.llt = Eigen::LLT<Eigen::MatrixXd>(6);
  d.dq.setZero(n);
  d.posture.setZero(n);
  d.tmp.setZero(6);
}

double arm_ik_step(const Model& model, const Params& params, const Pose& world_T_palm_target,
                   Eigen::VectorXd& q_robot, ArmIkData& d) {
  const HandModel& hand = model.hand;
  const auto n = static_cast<Eigen::Index>(hand.arm_dofs.size());
  if (n == 0) return 0.0;
  forward_kinematics(model.robot, model.world_T_robot_base, q_robot, d.kin);
  palm_jacobian(model, d.kin, d.jacobian);
  const Vec6 error = twist_between(d.kin.world_T_link[hand.palm_link], world_T_palm_target);

  // Task: damped least squares.
  d.JJt.noalias() = d.jacobian * d.jacobian.transpose();
  d.JJt.diagonal().array() += params.ik_damping * params.ik_damping;
  d.llt.compute(d.JJt);
  d.tmp = error;
  d.llt.solveInPlace(d.tmp);
  d.dq.noalias() = d.jacobian.transpose() * d.tmp;

  // Null space: towards the home posture, away from joint limits.
  for (Eigen::Index i = 0; i < n; ++i) {
    const JointModel& joint = model.robot.joints[model.robot.dof_joints[hand.arm_dofs[i]]];
    const double q = q_robot[hand.arm_dofs[i]];
    const double range = std::max(joint.upper_rad - joint.lower_rad, 1e-6);
    const double centre_pull = -4.0 * std::pow((q - 0.5 * (joint.lower_rad + joint.upper_rad)) / range, 3);
    d.posture[i] = params.ik_posture_gain * params.dt_s * ((hand.home_arm_rad[i] - q) + centre_pull);
  }
  d.tmp.noalias() = d.jacobian * d.posture;
  d.llt.solveInPlace(d.tmp);
  d.dq += d.posture;
  d.dq.noalias() -= d.jacobian.transpose() * d.tmp;

  for (Eigen::Index i = 0; i < n; ++i) {
    const JointModel& joint = model.robot.joints[model.robot.dof_joints[hand.arm_dofs[i]]];
    const double cap = (joint.velocity_limit > 0 ? joint.velocity_limit : 3.0) * params.dt_s;
    double& q = q_robot[hand.arm_dofs[i]];
    q = std::clamp(q + std::clamp(d.dq[i], -cap, cap), joint.lower_rad, joint.upper_rad);
  }
  d.last_error = error;
  return error.head<3>().norm() + error.tail<3>().norm();
}

void gravity_torques(const Model& model, const KinematicsData& kin, const Vec3& gravity_world, Eigen::VectorXd& torque) {
  const RobotModel& robot = model.robot;
  torque.setZero();
  // Each link's weight loads every movable joint above it.
  for (size_t l = 0; l < robot.links.size(); ++l) {
    const LinkModel& link = robot.links[l];
    if (link.mass_kg <= 0.0) continue;
    const Vec3 com = kin.world_T_link[l] * link.link_T_com.translation_m;
    const Vec3 weight = link.mass_kg * gravity_world;
    for (int j = link.parent_joint; j >= 0; j = robot.links[robot.joints[j].parent_link].parent_joint) {
      const JointModel& joint = robot.joints[j];
      if (joint.dof < 0) continue;
      const Vec3& axis = kin.joint_axis_world[j];
      // Torque the joint must supply against gravity.
      torque[joint.dof] -= joint.type == JointType::Revolute
                               ? axis.dot((com - kin.joint_origin_world_m[j]).cross(weight))
                               : axis.dot(weight);
    }
  }
}

void servo_torques(const Model& model, const Params& params, const Eigen::VectorXd& target_rad,
                   const Eigen::VectorXd& target_velocity_rad_s, const Eigen::VectorXd& position_rad,
                   const Eigen::VectorXd& velocity_rad_s, const Eigen::VectorXd& feed_forward, Eigen::VectorXd& torque) {
  const RobotModel& robot = model.robot;
  for (int dof = 0; dof < robot.dof_count(); ++dof) {
    const JointModel& joint = robot.joints[robot.dof_joints[dof]];
    const bool finger = model.hand.finger_index_of_dof(dof) >= 0;
    const double effort = joint.effort_limit > 0 ? joint.effort_limit : 1.0;
    const double kp = effort * (finger ? params.finger_kp_per_effort : params.arm_kp_per_effort);
    const double kd = effort * (finger ? params.finger_kd_per_effort : params.arm_kd_per_effort);
    const double t = kp * (target_rad[dof] - position_rad[dof]) +
                     kd * (target_velocity_rad_s[dof] - velocity_rad_s[dof]) + feed_forward[dof];
    const double limit = joint.effort_limit > 0 ? joint.effort_limit : 1e9;
    torque[dof] = std::clamp(t, -limit, limit);
  }
}

Vec3 drag_force(const Params& params, double mass_kg, const Vec3& grab_point_world_m,
                const Vec3& grab_point_velocity_m_s, const Vec3& target_world_m) {
  const double k = mass_kg * params.drag_stiffness_per_kg;
  const double c = 2.0 * std::sqrt(k * mass_kg);  // critical damping
  Vec3 f = k * (target_world_m - grab_point_world_m) - c * grab_point_velocity_m_s;
  const double norm = f.norm();
  if (norm > params.drag_max_force_N) f *= params.drag_max_force_N / norm;
  return f;
}

}  // namespace graspd::engine
