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
/// every robot dof: tau = kp (q* - q) + kd (dq* - dq) + ff, with kp, kd proportional to the limit
/// (nominal gains, not bounded for light links: see the overload with reflected inertias).
void servo_torques(const Model& model, const Params& params, const Eigen::VectorXd& target_rad,
                   const Eigen::VectorXd& target_velocity_rad_s, const Eigen::VectorXd& position_rad,
                   const Eigen::VectorXd& velocity_rad_s, const Eigen::VectorXd& feed_forward, Eigen::VectorXd& torque);

/// Bounds of the servo gains for an explicit torque at step dt, on each joint's reflected
/// inertia I: the servo's natural frequency omega = sqrt(kp / I) at most kServoOmegaDtMax / dt,
/// its damping kd at most kServoDampingDtMax * I / dt (semi-implicit Euler, which ODE's step is,
/// is stable up to omega dt = 2 and kd dt / I = 2 for one joint; a chain's coupled modes need
/// the margin).
inline constexpr double kServoOmegaDtMax = 0.7;
inline constexpr double kServoDampingDtMax = 1.0;

/// The reflected inertia of every robot dof at the posture `q` (kg m^2, kg for prismatic
/// joints): 1 / (M^-1)_jj of the joint-space inertia matrix M, the inertia the joint moves when
/// the other joints are free (its lightest mode: the one an explicit servo can destabilise).
/// Allocates; call it once (e.g. at the home posture) and keep the result.
void reflected_inertias(const Model& model, const Eigen::VectorXd& q, Eigen::VectorXd& inertia);

/// The inertia each dof's servo gains are bounded on: its reflected inertia divided by the
/// coupling of its group (the arm; each finger), the largest eigenvalue of the group's block of
/// M^-1 normalised to a unit diagonal (1: joints that move alone; up to the joint count when they
/// move one mode). Every joint of a finger damped at its own bound drives the finger's coupled
/// mode that many times past it: a light three-phalanx finger's explicit damping then oscillates
/// at its effort limits (five_light: coupling 2.3, 1.28 rad). So divided (stiffness and damping:
/// the damping's alone left 0.67 rad), the group stays stable.
/// Allocates; call it once.
void servo_inertias(const Model& model, const Eigen::VectorXd& q, Eigen::VectorXd& inertia);

/// The servo gains of one dof: the nominal kp, kd (effort limit times the per-effort params),
/// reduced where the step would not be stable on `reflected_inertia` (see kServoOmegaDtMax).
struct JointGains {
  double kp = 0.0;  ///< N m/rad (N/m)
  double kd = 0.0;  ///< N m s/rad (N s/m)
};
/// `damping_inertia` (servo_inertias) bounds kd when given (>= 0), else `reflected_inertia` does.
JointGains servo_gains(const Model& model, const Params& params, int dof, double reflected_inertia,
                       double damping_inertia = -1.0);

/// servo_torques with the gains bounded on each dof's reflected inertia (`reflected_inertia`,
/// from reflected_inertias): stable at params.dt_s for any link masses. Allocation free.
void servo_torques(const Model& model, const Params& params, const Eigen::VectorXd& reflected_inertia,
                   const Eigen::VectorXd& damping_inertia, const Eigen::VectorXd& target_rad, const Eigen::VectorXd& target_velocity_rad_s,
                   const Eigen::VectorXd& position_rad, const Eigen::VectorXd& velocity_rad_s,
                   const Eigen::VectorXd& feed_forward, Eigen::VectorXd& torque);

/// The drag spring: critically damped, stiffness k = mass * drag_stiffness_per_kg, force
/// clamped to drag_max_force_N; applied at the grabbed point.
Vec3 drag_force(const Params& params, double mass_kg, const Vec3& grab_point_world_m,
                const Vec3& grab_point_velocity_m_s, const Vec3& target_world_m);

}  // namespace graspd::engine
