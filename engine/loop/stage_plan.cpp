// Stage 4, plan: Eqn (28). The grasp target (the virtual object until it merges, Eqn 29), its
// change dc this tick, the grasp controller's targets (closing schedule, the scenario's held
// motion and drag path), then the planner's step: from the commanded state (kinematic sessions,
// and the physical approach) or from the measured one (a physical hand closing or holding), whose
// command the controller keeps within a bounded lead of the measurement.
#include "engine/loop/stages.hpp"

namespace graspd::engine {
namespace {

/// The physical session's additions to dc and the controller's targets.
void physical_targets(const Model& model, SessionData& d, PhysicsData& phys, const Pose& target, Vec6& dc) {
  const Params& p = d.params;
  const GraspHooks& hooks = d.setup.hooks;
  if (carried(d.grasp)) {
    // The hand carries the object: only motion relative to the hand is the object's own.
    const Pose& palm_now = phys.measured_kin.world_T_link[model.hand.palm_link];
    Vec6 carried_twist = phys.palm_motion;
    carried_twist.head<3>() += phys.palm_motion.tail<3>().cross(target.translation_m - palm_now.translation_m);
    dc -= carried_twist;
  }
  if (d.grasp.phase == GraspPhase::Lifting)
    dc.head<3>() += held_motion_step(hooks.held_motion, d.grasp.motion_start_s, d.t_s, p.dt_s);
  if (d.drag.active && hooks.drag_path.active()) d.drag.target_world_m = drag_path_target(hooks.drag_path, d.grasp, d.t_s);
  closing_distance_targets(p, d.tactile, d.planner.contacts.distance_m, d.grasp, d.planner.distance_target_m);
}

/// Plans from the measured state (encoders), as a robot must: contact distances and link
/// clearances are then the ones the real hand has, whatever the servo lag, the arm's tracking
/// error or a blocked finger. The step moves the command, which stays within a bounded lead of
/// the measured state; in the hand the controller commands the palm.
void plan_from_measured(const Model& model, SessionData& d, PhysicsData& phys, const Pose& target, const Vec6& dc) {
  const Params& p = d.params;
  const bool holds = in_hand(d.grasp);
  HandConfiguration& q = phys.at_measured_palm;
  q.world_T_palm = phys.measured_kin.world_T_link[model.hand.palm_link];
  for (int i = 0; i < model.finger_dof_count(); ++i)
    q.theta_rad[i] = d.joint_position_measured_rad[model.hand.finger_dofs[static_cast<std::size_t>(i)]];
  const Pose measured_palm = q.world_T_palm;
  phys.theta_before = q.theta_rad;
  d.planner.null_space = !holds || p.grip_null_space_when_held > 0.5;
  d.last_step = plan_step(model, p, session_object(model, d), target, dc, q, d.planner);
  if (!holds) d.hand.world_T_palm = displace(d.hand.world_T_palm, twist_between(measured_palm, q.world_T_palm));
  else in_hand_palm_command(p, d.setup.hooks, d.t_s, target.translation_m, measured_palm, d.grasp, d.hand.world_T_palm);
  limit_command_lead(p, holds, measured_palm, phys.theta_before, q.theta_rad, d.hand.world_T_palm, d.hand.theta_rad);
}

}  // namespace

void plan(const Model& model, SessionData& d) {
  PhysicsData* phys = d.physics.get();
  if (phys && d.grasp_refused) {
    // A refused object is not attempted: the hand holds its start posture.
    d.hand_reported.world_T_palm = d.hand.world_T_palm;
    d.hand_reported.theta_rad = d.hand.theta_rad;
    return;
  }
  const bool was_approaching = d.virtual_object.active;
  const Pose target = grasp_target_pose(d.world_T_object_belief, d.t_s, d.virtual_object);
  if (was_approaching && !d.virtual_object.active) log_event(d, EventType::ApproachMerged);
  Vec6 dc = twist_between(d.grasp_target, target);  // dc_real + dc_virtual, Eqn (29)
  d.grasp_target = target;
  if (phys) physical_targets(model, d, *phys, target, dc);
  // While the copy comes down onto the real object, the hand keeps off the real one, until the
  // copy is within the approach clearance of it (then the clearance the pads keep from the copy
  // is about the one they keep from the real object, and the closing takes over). The paper's
  // approach (approach.clearance_m 0, --profile paper) grasps the copy alone.
  d.planner.approach_obstacle =
      phys && d.virtual_object.active && d.params.approach_clearance_m > 0.0 &&
      (target.translation_m - d.world_T_object_belief.translation_m).norm() > d.params.approach_clearance_m;
  d.planner.world_T_approach_obstacle = d.world_T_object_belief;
  // The state this tick reports is the one the planner evaluated, before its step.
  d.hand_reported.world_T_palm = d.hand.world_T_palm;
  d.hand_reported.theta_rad = d.hand.theta_rad;
  const bool from_measured = phys && (in_hand(d.grasp) || d.grasp.phase == GraspPhase::Closing);
  if (from_measured) plan_from_measured(model, d, *phys, target, dc);
  else d.last_step = plan_step(model, d.params, session_object(model, d), target, dc, d.hand, d.planner);
}

}  // namespace graspd::engine
