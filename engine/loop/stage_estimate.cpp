// Stage 3, estimate: the object pose the planner acts on. Kinematic sessions believe the truth
// plus the scripted belief offset; physical ones run the estimator: a prediction (constant
// velocity, or carried by the palm while the hand holds the object), the camera's frames (gated
// while held) and the tactile correction.
#include "engine/loop/stages.hpp"

namespace graspd::engine {
namespace {

/// A frame of this tick, if one came: from a robot's driver (taken as exposed now: the robot's
/// clock is not the session's), or from the simulated camera's delay line.
bool take_frame(SessionData& d, PhysicsData& phys) {
  if (!d.hardware()) return vision_receive(d.t_s, phys.vision, phys.frame);
  if (!d.driver_state.vision_valid) return false;
  d.driver_state.vision_valid = false;
  phys.frame = d.driver_state.vision;
  phys.frame.exposure_time_s = d.t_s;
  phys.frame.arrival_time_s = d.t_s;
  return true;
}

}  // namespace

void estimate(const Model& model, SessionData& d) {
  PhysicsData* phys = d.physics.get();
  if (!phys) {
    d.world_T_object_belief = d.world_T_object_true;
    d.world_T_object_belief.translation_m += d.belief_offset_m;
    return;
  }
  const Params& p = d.params;
  ObjectEstimate& e = phys->estimate;
  const Pose& palm_now = phys->measured_kin.world_T_link[model.hand.palm_link];
  phys->palm_motion = twist_between(phys->measured_palm_previous, palm_now);
  const bool held = carried(d.grasp);
  if (held && e.initialised) estimator_predict_carried(p.dt_s, phys->measured_palm_previous, palm_now, phys->palm_motion, e);
  else estimator_predict_free(p, d.t_s, e);
  phys->measured_palm_previous = palm_now;
  if (take_frame(d, *phys)) {
    if (estimator_frame_is_outlier(p, held, phys->frame, e)) ++d.vision_rejected;
    else if (estimator_vision_update(p, phys->frame, d.t_s, e)) ++d.vision_frames;
  }
  estimator_tactile_update(model, p, session_object(model, d), d.tactile, phys->measured_kin, e, phys->tactile_scratch);
  d.world_T_object_belief = e.initialised ? e.world_T_object : phys->prior_world_T_object;
}

}  // namespace graspd::engine
