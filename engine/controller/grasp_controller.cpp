#include "engine/controller/grasp_controller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "engine/grasp/virtual_object.hpp"

namespace graspd::engine {

const char* phase_name(GraspPhase phase) {
  switch (phase) {
    case GraspPhase::Approach: return "approach";
    case GraspPhase::Closing: return "closing";
    case GraspPhase::Held: return "held";
    case GraspPhase::Lifting: return "lifting";
    case GraspPhase::Carrying: return "carrying";
  }
  return "unknown";
}

void resize_grasp_controller(const Model& model, GraspControllerData& c) {
  c.was_touching.assign(static_cast<std::size_t>(model.pad_count()), false);
  c.grip_force_command_N.setZero(model.pad_count());
  c.force_blend.setZero(model.pad_count());
  c.untouched_s.setConstant(model.pad_count(), std::numeric_limits<double>::infinity());
  c.pad_jacobian.setZero(3, model.finger_dof_count());
  c.finger_torque_Nm.setZero(model.finger_dof_count());
  c.pad_axis.setZero(model.finger_dof_count());
  c.pad_finger.clear();
  for (const PadModel& pad : model.hand.pads) c.pad_finger.push_back(pad.finger);
  c.finger_touching.assign(model.hand.fingers.size(), 0);
  c.fingers_with_pads = 0;
  std::vector<bool> has_pad(model.hand.fingers.size(), false);
  for (const PadModel& pad : model.hand.pads)
    if (pad.finger >= 0 && !has_pad[static_cast<std::size_t>(pad.finger)]) {
      has_pad[static_cast<std::size_t>(pad.finger)] = true;
      ++c.fingers_with_pads;
    }
}

namespace {

/// Every finger with pads touches with one of them at least (a model without fingers on its
/// pads: every pad touches).
bool every_finger_touching(std::span<const TactileReading> tactile, GraspControllerData& c) {
  const int pads = static_cast<int>(tactile.size());
  if (static_cast<int>(c.pad_finger.size()) != pads || c.fingers_with_pads == 0) {
    for (const TactileReading& r : tactile)
      if (!r.touching) return false;
    return true;
  }
  std::fill(c.finger_touching.begin(), c.finger_touching.end(), 0);
  int fingers = 0;
  for (int k = 0; k < pads; ++k) {
    const int f = c.pad_finger[static_cast<std::size_t>(k)];
    if (f < 0 || !tactile[static_cast<std::size_t>(k)].touching) continue;
    if (c.finger_touching[static_cast<std::size_t>(f)]++ == 0) ++fingers;
  }
  return fingers == c.fingers_with_pads;
}

}  // namespace

void reset_grasp_controller(const Params& params, GraspControllerData& c) {
  c.phase = GraspPhase::Approach;
  c.phase_since_s = 0.0;
  c.motion_start_s = -1.0;
  c.touching_since_s = -1.0;
  c.released_since_s = -1.0;
  c.closing_distance_m = params.approach_clearance_m;
  c.held_motion_offset_m.setZero();
  c.follow_m.setZero();
  c.hand_reference_set = false;
  c.squeezing = false;
  std::fill(c.was_touching.begin(), c.was_touching.end(), false);
  c.grip_force_command_N.setZero();
  c.force_blend.setZero();
  c.untouched_s.setConstant(std::numeric_limits<double>::infinity());
}

int update_touch_state(const Params& params, double t_s, std::span<const TactileReading> tactile,
                       GraspControllerData& c, std::span<PadChange> changes, int& touching) {
  const int pads = static_cast<int>(tactile.size());
  int changed = 0;
  touching = 0;
  for (int k = 0; k < pads; ++k) {
    const bool now = tactile[static_cast<std::size_t>(k)].touching;
    touching += now ? 1 : 0;
    if (now != c.was_touching[static_cast<std::size_t>(k)]) changes[static_cast<std::size_t>(changed++)] = {k, now};
    c.was_touching[static_cast<std::size_t>(k)] = now;
  }
  // Every pad touching, counted from when they all first did; a pad that lets go for less than
  // grip.touch_debounce_s (a flicker of the squeeze) does not restart the count.
  if (every_finger_touching(tactile, c)) {
    if (c.touching_since_s < 0) c.touching_since_s = t_s;
    c.released_since_s = -1.0;
  } else if (c.touching_since_s >= 0) {
    if (c.released_since_s < 0) c.released_since_s = t_s;
    if (t_s - c.released_since_s > params.grip_touch_debounce_s) c.touching_since_s = -1.0;
  }
  return changed;
}

PhaseTransition update_grasp_phase(const GraspHooks& hooks, double t_s, bool approach_active,
                                   const Vec3& object_world_m, GraspControllerData& c) {
  auto enter = [&](GraspPhase phase) {
    c.phase = phase;
    c.phase_since_s = t_s;
  };
  switch (c.phase) {
    case GraspPhase::Approach:
      if (approach_active) return PhaseTransition::None;
      enter(GraspPhase::Closing);
      return PhaseTransition::Closing;
    case GraspPhase::Closing:
      if (c.touching_since_s < 0 || t_s - c.touching_since_s < hooks.hold_before_s) return PhaseTransition::None;
      enter(GraspPhase::Held);
      if (hooks.drag_path.active()) c.drag_centre_m = object_world_m - Vec3(hooks.drag_path.radius_m, 0, 0);
      return PhaseTransition::Held;
    case GraspPhase::Held:
      if (!hooks.held_motion.active()) return PhaseTransition::None;
      enter(GraspPhase::Lifting);
      c.motion_start_s = t_s;
      return PhaseTransition::MotionStarted;
    case GraspPhase::Lifting:
      if (t_s - c.motion_start_s < hooks.held_motion.duration_s) return PhaseTransition::None;
      enter(GraspPhase::Carrying);
      return PhaseTransition::Carrying;
    case GraspPhase::Carrying:
      return PhaseTransition::None;
  }
  return PhaseTransition::None;
}

Vec3 held_motion_at(const HeldMotion& motion, double motion_start_s, double t_s) {
  return motion.displacement_m * minimum_jerk(std::min(1.0, (t_s - motion_start_s) / motion.duration_s));
}

Vec3 held_motion_step(const HeldMotion& motion, double motion_start_s, double t_s, double dt_s) {
  const double u0 = (t_s - motion_start_s) / motion.duration_s;
  const double u1 = (t_s + dt_s - motion_start_s) / motion.duration_s;
  return motion.displacement_m * (minimum_jerk(u1) - minimum_jerk(u0));
}

Vec3 drag_path_target(const DragPath& path, const GraspControllerData& c, double t_s) {
  const double phi = path.speed_m_s / path.radius_m * (t_s - c.phase_since_s);
  return c.drag_centre_m + path.radius_m * Vec3(std::cos(phi), std::sin(phi), 0);
}

void closing_distance_targets(const Params& p, std::span<const TactileReading> tactile,
                              const Eigen::VectorXd& distance_m, GraspControllerData& c,
                              Eigen::VectorXd& target_m) {
  // The target falls from the approach clearance at a bounded speed (no impact); a pad that
  // touches holds at the surface and presses with the force loop; one that does not yet touch
  // goes on closing slowly.
  if (c.phase == GraspPhase::Approach) c.closing_distance_m = p.approach_clearance_m;
  else c.closing_distance_m = std::max(c.closing_distance_m - p.grip_closing_speed_m_s * p.dt_s, -p.grip_search_depth_m);
  const bool holds = in_hand(c);
  for (Eigen::Index k = 0; k < target_m.size(); ++k) {
    // Once the hand holds the object a touching pad keeps its distance (the force loop presses
    // it): driving it on to the pad's own point would roll the finger on the object.
    const bool touching = tactile[static_cast<std::size_t>(k)].touching;
    target_m[k] = !touching ? c.closing_distance_m : (holds ? distance_m[k] : 0.0);
  }
}

void in_hand_palm_command(const Params& p, const GraspHooks& hooks, double t_s, const Vec3& object_world_m,
                          const Pose& measured_palm, GraspControllerData& c, Pose& command_palm) {
  // The palm does not close contact distances (the force-controlled fingers keep them) and does
  // not integrate the estimate's tick-to-tick changes (vision noise would make it a random walk of
  // about 0.25 mm per tick): it holds the pose at which it took the object, adds the held motion,
  // and follows the object's own motion relative to the palm (a drag, a slip).
  if (!c.hand_reference_set) {
    c.hand_reference_set = true;
    c.palm_at_hold = command_palm;
    c.object_from_palm_at_hold_m = object_world_m - measured_palm.translation_m;
    c.follow_m.setZero();
    c.yield_m.setZero();
    c.held_motion_offset_m.setZero();
  }
  if (c.phase == GraspPhase::Lifting)
    c.held_motion_offset_m = held_motion_at(hooks.held_motion, c.motion_start_s, t_s + p.dt_s);
  else if (c.phase == GraspPhase::Carrying && hooks.held_motion.active())
    c.held_motion_offset_m = hooks.held_motion.displacement_m;
  const Vec3 drift_m = object_world_m - measured_palm.translation_m - c.object_from_palm_at_hold_m;
  c.follow_m += p.grip_follow_gain_per_s * p.dt_s * (drift_m - p.grip_follow_leak * c.follow_m);
  if (c.phase == GraspPhase::Held && p.grip_yield_gain_per_s > 0.0) {
    // A compliant hold: the arm's tracking error (measured minus last commanded palm) is the push
    // of whatever drags the object; the command goes along with it, in the table's plane.
    Vec3 pushed_m = measured_palm.translation_m - command_palm.translation_m;
    pushed_m.z() = 0.0;
    c.yield_m += p.grip_yield_gain_per_s * p.dt_s * pushed_m;
  }
  command_palm.rotation = c.palm_at_hold.rotation;
  command_palm.translation_m = c.palm_at_hold.translation_m + c.held_motion_offset_m + c.follow_m + c.yield_m;
}

void limit_command_lead(const Params& p, bool hand_holds, const Pose& measured_palm,
                        const Eigen::VectorXd& theta_measured_rad, const Eigen::VectorXd& planned_theta_rad,
                        Pose& command_palm, Eigen::VectorXd& command_theta_rad) {
  Vec6 lead = twist_between(measured_palm, command_palm);
  const double lead_m = lead.head<3>().norm(), lead_rad = lead.tail<3>().norm();
  const double lead_limit_m = hand_holds ? p.grip_palm_lead_m : p.grip_closing_palm_lead_m;
  if (lead_m > lead_limit_m) lead.head<3>() *= lead_limit_m / lead_m;
  if (lead_rad > p.grip_palm_lead_rad) lead.tail<3>() *= p.grip_palm_lead_rad / lead_rad;
  command_palm = displace(measured_palm, lead);
  for (Eigen::Index i = 0; i < command_theta_rad.size(); ++i)
    command_theta_rad[i] = std::clamp(command_theta_rad[i] + planned_theta_rad[i] - theta_measured_rad[i],
                                      planned_theta_rad[i] - p.grip_finger_lead_rad,
                                      planned_theta_rad[i] + p.grip_finger_lead_rad);
}

namespace {

/// The force set point of the touching pads: grip.force_N once every finger has touched since the
/// approach (for good: dropping back whenever one pad flickers off let the others lose the
/// object), else grip.contact_force_N, so that the first finger to arrive does not shove the
/// object across the table.
double grip_set_point_N(const Params& p, std::span<const TactileReading> tactile, GraspControllerData& c) {
  const bool all_touching = c.phase >= GraspPhase::Held || every_finger_touching(tactile, c);
  if (c.phase == GraspPhase::Approach) c.squeezing = false;
  c.squeezing = c.squeezing || all_touching;
  return c.squeezing ? p.grip_force_N : std::min(p.grip_force_N, p.grip_contact_force_N);
}

/// Removes the share `blend` (0-1) of the servo's error and velocity along the force-controlled
/// direction `axis` (J^T n).
void project_out_along(const Model& model, const Eigen::VectorXd& axis, double axis_sq, double blend,
                       const Eigen::VectorXd& joint_position_measured_rad, Eigen::VectorXd& q_servo,
                       Eigen::VectorXd& qd_target) {
  const int m_theta = model.finger_dof_count();
  double error_along = 0.0, velocity_along = 0.0;
  for (int i = 0; i < m_theta; ++i) {
    const int dof = model.hand.finger_dofs[static_cast<std::size_t>(i)];
    error_along += axis[i] * (q_servo[dof] - joint_position_measured_rad[dof]);
    velocity_along += axis[i] * qd_target[dof];
  }
  for (int i = 0; i < m_theta; ++i) {
    const int dof = model.hand.finger_dofs[static_cast<std::size_t>(i)];
    q_servo[dof] -= blend * axis[i] * error_along / axis_sq;
    qd_target[dof] -= blend * axis[i] * velocity_along / axis_sq;
  }
}

}  // namespace

void grip_force_control(const Model& model, const Params& p, std::span<const TactileReading> tactile,
                        const KinematicsData& measured_kin, const Eigen::VectorXd& joint_position_measured_rad,
                        GraspControllerData& c, Eigen::VectorXd& q_servo, Eigen::VectorXd& qd_target,
                        Eigen::VectorXd& feed_forward_Nm) {
  c.finger_torque_Nm.setZero();
  const double set_point_N = grip_set_point_N(p, tactile, c);
  const double rate_N = p.grip_force_N * p.dt_s / std::max(p.grip_ramp_s, p.dt_s);  // per tick
  const double blend_rate = p.dt_s / std::max(p.grip_force_blend_s, p.dt_s);          // per tick
  for (int k = 0; k < model.pad_count(); ++k) {
    const TactileReading& r = tactile[static_cast<std::size_t>(k)];
    double& f = c.grip_force_command_N[k];
    // A pad that let go for at most grip.touch_debounce_s still presses: the force loop, not the
    // position servo, closes the gap of a contact that flickers from tick to tick.
    double& untouched_s = c.untouched_s[k];
    untouched_s = r.touching ? 0.0 : untouched_s + p.dt_s;
    const bool pressing = untouched_s <= p.grip_touch_debounce_s && c.phase != GraspPhase::Approach;
    if (pressing)
      f = std::clamp(f + std::clamp(p.grip_force_gain * (set_point_N - r.force_N) * p.dt_s, -rate_N, rate_N), 0.0,
                     p.grip_force_max_factor * p.grip_force_N);
    else
      f = std::max(0.0, f - rate_N);
    double& blend = c.force_blend[k];
    blend = std::clamp(blend + (pressing ? blend_rate : -blend_rate), 0.0, 1.0);
    if (!pressing && f <= 0.0 && blend <= 0.0) continue;
    // At the contact the pad's tactile sensor feels (it may lie off the pad's own point).
    if (r.touching && r.located) pad_jacobian_at(model, measured_kin, k, r.point_world_m, c.pad_jacobian, 0);
    else pad_jacobian(model, measured_kin, k, c.pad_jacobian, 0);
    c.pad_axis.noalias() = c.pad_jacobian.transpose() * pad_normal_world(model, measured_kin, k);
    c.finger_torque_Nm += c.pad_axis * f;
    const double axis_sq = c.pad_axis.squaredNorm();
    if (blend <= 0.0 || axis_sq < 1e-12) continue;
    project_out_along(model, c.pad_axis, axis_sq, blend, joint_position_measured_rad, q_servo, qd_target);
  }
  for (int i = 0; i < model.finger_dof_count(); ++i)
    feed_forward_Nm[model.hand.finger_dofs[static_cast<std::size_t>(i)]] += c.finger_torque_Nm[i];
}

}  // namespace graspd::engine
