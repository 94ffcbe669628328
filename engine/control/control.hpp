// Commands from the plan to the joints: arm inverse kinematics for the planned palm pose,
// gravity compensation, joint servos, and the drag spring that pulls an object to a target.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "engine/kinematics/kinematics.hpp"

namespace graspd::engine {

/// Scratch of the arm IK, sized once by `resize_arm_ik`.
struct ArmIkData {
  KinematicsData kin;
  Eigen::MatrixXd jacobian;  ///< 6 x n_arm
  Eigen::MatrixXd JJt;       ///< 6 x 6
  Eigen::LLT<Eigen::MatrixXd> llt;
  Eigen::VectorXd dq, posture, tmp;
  Vec6 last_error = Vec6::Zero();  ///< palm pose error (m, rad) after the step
};

void resize_arm_ik(const Model& model, ArmIkData& data);

/// One damped-least-squares step of the arm towards `world_T_palm_target`, updating the arm part
/// of `q_robot` (all robot dofs) in place: dq = J^T (J J^T + lambda^2 I)^-1 e + (I - J^+ J) k (q_home - q) dt,
/// with per-joint velocity limits and joint limits. The seventh axis works in the null space for
/// posture and joint-limit avoidance. Returns the remaining pose error norm (m + rad).
double arm_ik_step(const Model& model, const Params& params, const Pose& world_T_palm_target,
                   Eigen::VectorXd& q_robot, ArmIkData& data);

/// Gravity torques (N m or N) of every robot dof at `kin` (after forward_kinematics): the
/// feed-forward that holds the robot still. `gravity_world` is the acceleration, e.g. (0, 0, -9.81).
void gravity_torques(const Model& model, const KinematicsData& kin, const Vec3& gravity_world,
                     Eigen::VectorXd& torque);

/// PD servo on position and velocity plus feed-forward, clamped to the URDF effort limits, for
/// every robot dof: tau = kp (q* - q) + kd (dq* - dq) + ff, with kp, kd proportional to the limit.
void servo_torques(const Model& model, const Params& params, const Eigen::VectorXd& target_rad,
                   const Eigen::VectorXd& target_velocity_rad_s, const Eigen::VectorXd& position_rad,
                   const Eigen::VectorXd& velocity_rad_s, const Eigen::VectorXd& feed_forward, Eigen::VectorXd& torque);

/// The drag spring: critically damped, stiffness k = mass * drag_stiffness_per_kg, force
/// clamped to drag_max_force_N; applied at the grabbed point.
Vec3 drag_force(const Params& params, double mass_kg, const Vec3& grab_point_world_m,
                const Vec3& grab_point_velocity_m_s, const Vec3& target_world_m);

}  // namespace graspd::engine
