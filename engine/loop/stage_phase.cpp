// Stage 3b (timed with estimate), phase: touch and release events and the grasp controller's
// phase machine with the scenario's hooks (a drag path starts when the hand holds the object,
// a held motion such as the lift after it); the truth of where the object sits in the hand.
#include "engine/loop/stages.hpp"

namespace graspd::engine {
namespace {

void log_phase_transition(SessionData& d, PhaseTransition transition, const Vec3& object_world_m) {
  const GraspHooks& hooks = d.setup.hooks;
  if (transition == PhaseTransition::Held && hooks.drag_path.active()) {
    d.drag.active = true;
    d.drag.grab_point_object_m.setZero();
    d.drag.target_world_m = object_world_m;
    log_event(d, EventType::DragStarted, d.drag.target_world_m);
  } else if (transition == PhaseTransition::MotionStarted) {
    log_event(d, EventType::LiftStarted, hooks.held_motion.displacement_m);
  }
}

/// Where the object sits in the hand since the held motion ended (truth, for telemetry and the summary).
void update_in_hand_truth(const Model& model, SessionData& d, const PhysicsData& phys) {
  const Pose palm_T_object = phys.true_kin.world_T_link[model.hand.palm_link].inverse() * d.world_T_object_true;
  const bool carrying = d.grasp.phase == GraspPhase::Carrying;
  if (carrying && d.t_s - d.grasp.phase_since_s < 0.5 * d.params.dt_s) d.palm_T_object_lifted = palm_T_object;
  d.in_hand_drift_m = carrying ? (palm_T_object.translation_m - d.palm_T_object_lifted.translation_m).norm() : 0.0;
  if (carrying && d.object_on_table) d.touched_table_after_lift = true;
}

}  // namespace

void update_phase(const Model& model, SessionData& d) {
  PhysicsData* phys = d.physics.get();
  if (!phys || d.grasp_refused) return;  // a refused object is not attempted: no phases
  int touching = 0;
  const int changed = update_touch_state(d.params, d.t_s, d.tactile, d.grasp, d.pad_changes, touching);
  for (int i = 0; i < changed; ++i) {
    const PadChange& change = d.pad_changes[static_cast<std::size_t>(i)];
    log_event(d, change.touching ? EventType::Touch : EventType::Release,
              Vec3(change.pad, d.tactile[static_cast<std::size_t>(change.pad)].force_N, 0));
  }
  const Vec3 object_world_m = phys->state.world_T_object.translation_m;
  log_phase_transition(d, update_grasp_phase(d.setup.hooks, d.t_s, d.virtual_object.active, object_world_m, d.grasp),
                       object_world_m);
  update_in_hand_truth(model, d, *phys);
  // Off the table and out of the hand (no pad touching it): lost, once.
  const ObjectLoss loss = object_lost(model, d.setup.object, phys->state.world_T_object, touching > 0);
  if (loss != ObjectLoss::None && !d.object_lost) {
    d.object_lost = true;
    log_event(d, EventType::ObjectLost, Vec3(static_cast<double>(loss), 0, 0));
  }
}

}  // namespace graspd::engine
