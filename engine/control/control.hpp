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
/// The bound of a group's coupled damping mode (ServoBounds), below the one joint's: measured on
/// five_light held at home for 2 s (engine_driver_test), its fingers oscillate at the effort
/// limits with the coupled factor at 0.91 and hold within 0.001 rad at 0.83 (ODE's step is less
/// stable than the linear semi-implicit model's limit of 2 says); the arms of the test hands sit
/// at 0.73-0.83 and hold. 0.7 keeps a margin of 1.3 to the measured limit.
inline constexpr double kServoCoupledDampingDtMax = 0.7;

/// The reflected inertia of every robot dof at the posture `q` (kg m^2, kg for prismatic
/// joints): 1 / (M^-1)_jj of the joint-space inertia matrix M, the inertia the joint moves when
/// the other joints are free (its lightest mode: the one an explicit servo can destabilise).
/// Allocates; call it once (e.g. at the home posture) and keep the result.
void reflected_inertias(const Model& model, const Eigen::VectorXd& q, Eigen::VectorXd& inertia);

/// The servo gains of one dof: the nominal kp, kd (effort limit times the per-effort params),
/// reduced where the step would not be stable on `reflected_inertia` (see kServoOmegaDtMax), then
/// times `kp_scale`, `kd_scale` (its group's coupled bound, ServoBounds).
struct JointGains {
  double kp = 0.0;  ///< N m/rad (N/m)
  double kd = 0.0;  ///< N m s/rad (N s/m)
};
JointGains servo_gains(const Model& model, const Params& params, int dof, double reflected_inertia,
                       double kp_scale = 1.0, double kd_scale = 1.0);

/// What bounds each dof's servo gains: its reflected inertia (kg m^2 or kg), and a scale of its
/// gains from its group (the arm; each finger). A group is checked on its coupled modes: the
/// largest eigenvalue of dt^2 Kp^1/2 B Kp^1/2 (B the group's block of M^-1, Kp the per-joint
/// bounded gains) against kServoOmegaDtMax^2, of dt Kd^1/2 B Kd^1/2 against
/// kServoCoupledDampingDtMax. A group within both keeps its gains (scale 1: the default hand's and
/// pinch2's fingers); a group past either has each joint bounded on its inertia divided by the
/// group's coupling (the largest eigenvalue of B normalised to a unit diagonal: up to the joint
/// count when the joints move one mode), so a joint far below its own bound keeps its gains.
/// A finger whose joints each sit at their own bound drives its coupled mode past the step's
/// limit: five_light's light three-phalanx fingers oscillated 1.28 rad at the effort limits.
struct ServoBounds {
  Eigen::VectorXd inertia;   ///< per dof: 1 / (M^-1)_jj
  Eigen::VectorXd kp_scale;  ///< per dof, in (0, 1]
  Eigen::VectorXd kd_scale;
};
/// At the posture `q`, with the gains `params` gives (its per-effort gains and dt_s).
/// Allocates; call it once (e.g. at the home posture) and keep the result.
void servo_bounds(const Model& model, const Params& params, const Eigen::VectorXd& q, ServoBounds& bounds);

/// servo_torques with the gains bounded by `bounds` (servo_bounds): stable at params.dt_s for any
/// link masses. Allocation free.
void servo_torques(const Model& model, const Params& params, const ServoBounds& bounds, const Eigen::VectorXd& target_rad,
                   const Eigen::VectorXd& target_velocity_rad_s, const Eigen::VectorXd& position_rad,
                   const Eigen::VectorXd& velocity_rad_s, const Eigen::VectorXd& feed_forward, Eigen::VectorXd& torque);

/// The drag spring: critically damped, stiffness k = mass * drag_stiffness_per_kg, force
/// clamped to drag_max_force_N; applied at the grabbed point.
Vec3 drag_force(const Params& params, double mass_kg, const Vec3& grab_point_world_m,
                const Vec3& grab_point_velocity_m_s, const Vec3& target_world_m);

}  // namespace graspd::engine
