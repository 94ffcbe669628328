#include "engine/control/control.hpp"

#include <Eigen/Eigenvalues>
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

namespace {

/// M^-1 of the joint-space inertia matrix M at the posture `q` (every robot dof).
Eigen::MatrixXd inverse_mass_matrix(const Model& model, const Eigen::VectorXd& q) {
  const RobotModel& robot = model.robot;
  const int n = robot.dof_count();
  KinematicsData kin;
  resize_kinematics(robot, kin);
  forward_kinematics(robot, model.world_T_robot_base, q, kin);
  // M = sum over links of m Jv^T Jv + Jw^T I Jw, with each link's Jacobian at its centre of mass.
  Eigen::MatrixXd mass_matrix = Eigen::MatrixXd::Zero(n, n);
  Eigen::MatrixXd jv(3, n), jw(3, n);
  for (const LinkModel& link : robot.links) {
    if (link.mass_kg <= 0.0 || link.parent_joint < 0) continue;
    const int l = robot.joints[static_cast<size_t>(link.parent_joint)].child_link;
    const Pose world_T_com = kin.world_T_link[static_cast<size_t>(l)] * link.link_T_com;
    const Mat3 inertia_world = world_T_com.rotation * link.inertia_kg_m2 * world_T_com.rotation.transpose();
    jv.setZero();
    jw.setZero();
    for (int j = link.parent_joint; j >= 0; j = robot.links[static_cast<size_t>(robot.joints[static_cast<size_t>(j)].parent_link)].parent_joint) {
      const JointModel& joint = robot.joints[static_cast<size_t>(j)];
      if (joint.dof < 0) continue;
      const Vec3& axis = kin.joint_axis_world[static_cast<size_t>(j)];
      if (joint.type == JointType::Prismatic) {
        jv.col(joint.dof) = axis;
      } else {
        jv.col(joint.dof) = axis.cross(world_T_com.translation_m - kin.joint_origin_world_m[static_cast<size_t>(j)]);
        jw.col(joint.dof) = axis;
      }
    }
    mass_matrix.noalias() += link.mass_kg * jv.transpose() * jv + jw.transpose() * inertia_world * jw;
  }
  // A dof that moves no mass keeps a tiny inertia (its gains go to zero, not to NaN).
  mass_matrix.diagonal().array() += 1e-12;
  return mass_matrix.ldlt().solve(Eigen::MatrixXd::Identity(n, n));
}

/// The largest eigenvalue of the group's symmetric matrix whose entry (a, b) is
/// `entry(dofs[a], dofs[b])`.
template <class Entry>
double group_max_eigenvalue(const std::vector<int>& dofs, Entry entry) {
  const auto n = static_cast<Eigen::Index>(dofs.size());
  Eigen::MatrixXd c(n, n);
  for (Eigen::Index a = 0; a < n; ++a)
    for (Eigen::Index b = 0; b < n; ++b) c(a, b) = entry(dofs[static_cast<size_t>(a)], dofs[static_cast<size_t>(b)]);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(c, Eigen::EigenvaluesOnly);
  return eig.eigenvalues().maxCoeff();
}

/// The largest eigenvalue of dt^e G^1/2 B G^1/2, B the group's block of M^-1 and G its gains
/// (kp with e = 2, kd with e = 1): the explicit step's largest factor over the group's coupled
/// modes. For one joint it is dt^e g / I, the per-joint bound's measure.
double coupled_step_factor(const Eigen::MatrixXd& inverse, const std::vector<int>& dofs, const Eigen::VectorXd& gain,
                           double dt_power) {
  return group_max_eigenvalue(
      dofs, [&](int da, int db) { return dt_power * std::sqrt(gain[da] * gain[db]) * inverse(da, db); });
}

/// The largest eigenvalue of the group's block of M^-1 normalised to a unit diagonal
/// (D^-1/2 B D^-1/2): 1 for joints that move independently, up to the group's size when they
/// move one mode together.
double group_coupling(const Eigen::MatrixXd& inverse, const std::vector<int>& dofs) {
  return std::max(1.0, group_max_eigenvalue(dofs, [&](int da, int db) {
                    return inverse(da, db) / std::sqrt(inverse(da, da) * inverse(db, db));
                  }));
}

}  // namespace

void reflected_inertias(const Model& model, const Eigen::VectorXd& q, Eigen::VectorXd& inertia) {
  const Eigen::MatrixXd inverse = inverse_mass_matrix(model, q);
  inertia.resize(inverse.rows());
  for (Eigen::Index j = 0; j < inverse.rows(); ++j) inertia[j] = 1.0 / inverse(j, j);
}

void servo_bounds(const Model& model, const Params& params, const Eigen::VectorXd& q, ServoBounds& bounds) {
  const Eigen::MatrixXd inverse = inverse_mass_matrix(model, q);
  const Eigen::Index n = inverse.rows();
  bounds.inertia.resize(n);
  for (Eigen::Index j = 0; j < n; ++j) bounds.inertia[j] = 1.0 / inverse(j, j);
  bounds.kp_scale.setOnes(n);
  bounds.kd_scale.setOnes(n);
  Eigen::VectorXd kp(n), kd(n);
  for (Eigen::Index j = 0; j < n; ++j) {
    const JointGains g = servo_gains(model, params, static_cast<int>(j), bounds.inertia[j]);
    kp[j] = g.kp;
    kd[j] = g.kd;
  }
  const double dt = params.dt_s;
  auto bound_group = [&](const std::vector<int>& dofs) {
    if (dofs.size() < 2 || !(dt > 0.0)) return;
    const double stiffness = coupled_step_factor(inverse, dofs, kp, dt * dt) / (kServoOmegaDtMax * kServoOmegaDtMax);
    const double damping = coupled_step_factor(inverse, dofs, kd, dt) / kServoCoupledDampingDtMax;
    if (stiffness <= 1.0 && damping <= 1.0) return;  // its coupled modes are within the bounds
    // Past them: each joint bounded on its inertia with the group's coupling divided out (a joint
    // far below its own bound keeps its gains).
    const double coupling = group_coupling(inverse, dofs);
    for (int d : dofs) {
      const JointGains g = servo_gains(model, params, d, bounds.inertia[d] / coupling);
      bounds.kp_scale[d] = kp[d] > 0.0 ? g.kp / kp[d] : 1.0;
      bounds.kd_scale[d] = kd[d] > 0.0 ? g.kd / kd[d] : 1.0;
    }
  };
  bound_group(model.hand.arm_dofs);
  for (const FingerModel& f : model.hand.fingers) bound_group(f.dofs);
}

JointGains servo_gains(const Model& model, const Params& params, int dof, double reflected_inertia,
                       double kp_scale, double kd_scale) {
  const JointModel& joint = model.robot.joints[static_cast<size_t>(model.robot.dof_joints[static_cast<size_t>(dof)])];
  const bool finger = model.hand.finger_index_of_dof(dof) >= 0;
  const double effort = joint.effort_limit > 0 ? joint.effort_limit : 1.0;
  JointGains g;
  g.kp = effort * (finger ? params.finger_kp_per_effort : params.arm_kp_per_effort);
  g.kd = effort * (finger ? params.finger_kd_per_effort : params.arm_kd_per_effort);
  if (!(reflected_inertia > 0.0) || !(params.dt_s > 0.0)) return g;
  const double omega_max = kServoOmegaDtMax / params.dt_s;
  g.kp = std::min(g.kp, omega_max * omega_max * reflected_inertia);
  g.kd = std::min(g.kd, kServoDampingDtMax * reflected_inertia / params.dt_s);
  g.kp *= kp_scale;
  g.kd *= kd_scale;
  return g;
}

void servo_torques(const Model& model, const Params& params, const ServoBounds& bounds, const Eigen::VectorXd& target_rad, const Eigen::VectorXd& target_velocity_rad_s,
                   const Eigen::VectorXd& position_rad, const Eigen::VectorXd& velocity_rad_s,
                   const Eigen::VectorXd& feed_forward, Eigen::VectorXd& torque) {
  const RobotModel& robot = model.robot;
  for (int dof = 0; dof < robot.dof_count(); ++dof) {
    const JointModel& joint = robot.joints[static_cast<size_t>(robot.dof_joints[static_cast<size_t>(dof)])];
    const bool known = dof < bounds.inertia.size() && dof < bounds.kp_scale.size() && dof < bounds.kd_scale.size();
    const JointGains g = known ? servo_gains(model, params, dof, bounds.inertia[dof], bounds.kp_scale[dof], bounds.kd_scale[dof])
                               : servo_gains(model, params, dof, 0.0);
    const double t = g.kp * (target_rad[dof] - position_rad[dof]) +
                     g.kd * (target_velocity_rad_s[dof] - velocity_rad_s[dof]) + feed_forward[dof];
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
