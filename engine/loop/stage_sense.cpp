// Stage 2, sense: the driver's read through its safety layer (watchdog): the simulation's encoder
// and tactile models on the world, or a robot's sensors; in simulation also the truth (the
// simulated robot and object) and the camera's capture.
#include "engine/loop/stages.hpp"

#include <algorithm>

namespace graspd::engine {

void sense(const Model& model, SessionData& d) {
  PhysicsData* phys = d.physics.get();
  if (!phys) return;  // without physics the measurement is the true pose
  safety_read(*session_driver(d), d.hardware() ? driver_clock_s() : d.t_s, d.t_s, d.missed_deadlines_in_row,
              d.driver_state, d.safety);
  d.joint_position_measured_rad = d.driver_state.joint_position_rad;
  std::copy(d.driver_state.pads.begin(), d.driver_state.pads.end(), d.tactile.begin());
  if (!d.hardware()) {
    const WorldState& st = phys->state;  // what the simulation driver read: the truth
    d.world_T_object_true = st.world_T_object;
    d.object_on_table = st.object_on_table;
    forward_kinematics(model.robot, model.world_T_robot_base, st.joint_position_rad, phys->true_kin);
    vision_capture(model, d.params, phys->rng, d.t_s, st.world_T_object, phys->true_kin, phys->vision);
  }
  forward_kinematics(model.robot, model.world_T_robot_base, d.joint_position_measured_rad, phys->measured_kin);
  if (d.hardware()) phys->true_kin = phys->measured_kin;  // a robot has no other truth
  publish_safety_notices(d);
}

}  // namespace graspd::engine
