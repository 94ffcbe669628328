// Stage 5, control: the command. Kinematic sessions: the free-floating hand follows the plan
// exactly. Physical ones: arm IK realises the planned palm, the fingers take the planned joints,
// gravity feed-forward, the grasp controller's grip-force loop, then the safety layer and the
// driver's write. Both: the contacts against the true object pose, for telemetry.
#include "engine/loop/stages.hpp"

#include <algorithm>
#include <cmath>
#include <span>

namespace graspd::engine {
namespace {

/// The command through the safety layer to the driver: position targets (the servo's, without
/// the force-controlled directions), their velocities and the feed-forward; in torque mode the
/// loop's own PD torques. The simulation driver servos them as a robot would.
void command_driver(const Model& model, SessionData& d, PhysicsData& phys) {
  d.driver_command.position_rad = phys.q_servo;
  d.driver_command.velocity_rad_s = phys.qd_target;
  if (d.safety.config.mode == CommandMode::Torque)
    servo_torques(model, d.params, phys.q_servo, phys.qd_target, d.joint_position_measured_rad,
                  d.driver_state.joint_velocity_rad_s, phys.gravity_ff, d.driver_command.torque_Nm);
  else
    d.driver_command.torque_Nm = phys.gravity_ff;
  d.safety.dt_s = d.params.dt_s;
  safety_write(*session_driver(d), d.hardware() ? driver_clock_s() : d.t_s, d.t_s, d.driver_command, d.driver_state,
               d.safety);
  d.joint_torque_Nm = d.hardware() ? d.driver_state.joint_torque_Nm : phys.sim_driver->applied_torque_Nm();
  publish_safety_notices(d);
}

/// Scales the step of the dofs `dofs` (the arm, or one finger) from `q_previous` to `q`, and
/// their velocities `qd`, so that none exceeds its joint's velocity limit (nor its acceleration
/// limit, when the configuration has one), and keeps each inside its position limits: the loop
/// respects the limits itself, in the step's direction, and the safety layer's clamp is for faults.
template <class Dofs>
void limit_group_step(std::span<const JointLimit> limits, double dt_s, const Dofs& dofs,
                      const Eigen::VectorXd& q_previous, const Eigen::VectorXd& v_previous, Eigen::VectorXd& q,
                      Eigen::VectorXd& qd) {
  constexpr double kShare = 0.999;  // just inside the limit: rounding is no limit hit
  double step_ratio = 1.0, velocity_ratio = 1.0;
  for (int dof : dofs) {
    const JointLimit& l = limits[static_cast<std::size_t>(dof)];
    if (!(l.velocity > 0)) continue;
    const double v_max = kShare * l.velocity;
    double step = q[dof] - q_previous[dof];
    if (l.acceleration > 0) {
      // The reachable velocities this tick: v_previous +- a dt, and within +-v_max.
      const double lo = std::max(-v_max, v_previous[dof] - kShare * l.acceleration * dt_s);
      const double hi = std::min(v_max, v_previous[dof] + kShare * l.acceleration * dt_s);
      step = std::clamp(step / dt_s, lo, hi) * dt_s;
      q[dof] = q_previous[dof] + step;
    }
    step_ratio = std::max(step_ratio, std::abs(q[dof] - q_previous[dof]) / (v_max * dt_s));
    velocity_ratio = std::max(velocity_ratio, std::abs(qd[dof]) / v_max);
  }
  for (int dof : dofs) {
    const JointLimit& l = limits[static_cast<std::size_t>(dof)];
    q[dof] = q_previous[dof] + (q[dof] - q_previous[dof]) / step_ratio;
    qd[dof] /= velocity_ratio;
    if (l.upper > l.lower) q[dof] = std::clamp(q[dof], l.lower, l.upper);
  }
}

/// The step of the command `q` (velocities `qd`) from `q_previous` within the joint limits: the
/// arm as one group, each finger as one (a fast finger does not slow the others).
void limit_command_step(const Model& model, const SessionData& d, const Eigen::VectorXd& q_previous,
                        Eigen::VectorXd& q, Eigen::VectorXd& qd) {
  const std::span<const JointLimit> limits = d.safety.limits;
  if (limits.size() != static_cast<std::size_t>(model.robot.dof_count())) return;
  const double dt = d.params.dt_s;
  const Eigen::VectorXd& v_previous = d.safety.previous_velocity_rad_s;
  limit_group_step(limits, dt, model.hand.arm_dofs, q_previous, v_previous, q, qd);
  for (const FingerModel& f : model.hand.fingers) limit_group_step(limits, dt, f.dofs, q_previous, v_previous, q, qd);
}

void control_physical(const Model& model, SessionData& d, PhysicsData& phys) {
  const Params& p = d.params;
  arm_ik_step(model, p, d.hand.world_T_palm, phys.q_target, phys.ik);
  for (int i = 0; i < model.finger_dof_count(); ++i)
    phys.q_target[model.hand.finger_dofs[static_cast<std::size_t>(i)]] = d.hand.theta_rad[i];
  phys.qd_target = (phys.q_target - phys.q_target_previous) / p.dt_s;
  // The plan's step within the joint limits, before the force loop takes its share of it.
  limit_command_step(model, d, phys.q_target_previous, phys.q_target, phys.qd_target);
  phys.q_target_previous = phys.q_target;
  gravity_torques(model, phys.measured_kin, Vec3(0, 0, -p.gravity_m_s2), phys.gravity_ff);
  phys.q_servo = phys.q_target;
  grip_force_control(model, p, d.tactile, phys.measured_kin, d.joint_position_measured_rad, d.grasp, phys.q_servo,
                     phys.qd_target, phys.gravity_ff);
  // And the servo command, from the one the safety layer passed last tick: the force loop's
  // hand-over is gradual (grip.force_blend_s), so this binds rarely, but it binds.
  limit_command_step(model, d, d.safety.previous_position_rad, phys.q_servo, phys.qd_target);
  command_driver(model, d, phys);
  compute_contacts(model, phys.true_kin, session_object(model, d), d.world_T_object_true, d.truth_contacts);
  d.palm_tracking_error_m =
      (phys.true_kin.world_T_link[model.hand.palm_link].translation_m - d.hand.world_T_palm.translation_m).norm();
}

}  // namespace

void control(const Model& model, SessionData& d) {
  set_patch_radii(model, d.params.normal_patch, d.truth_contacts);
  if (PhysicsData* phys = d.physics.get()) control_physical(model, d, *phys);
  else compute_contacts(model, d.planner.kin, session_object(model, d), d.world_T_object_true, d.truth_contacts);
  // The true distances against the same targets as the planner's eps_contact.
  d.eps_contact_true = contact_evaluation(d.truth_contacts.distance_m, d.planner.distance_target_m, d.params.contact_weight);
}

}  // namespace graspd::engine
