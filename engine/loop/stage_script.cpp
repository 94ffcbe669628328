// Stage 1, script: the scenario's scripted actions due this tick.
#include "engine/loop/stages.hpp"

namespace graspd::engine {

void run_script(const Model& model, SessionData& d) {
  (void)model;
  PhysicsData* phys = d.physics.get();
  const auto& script = d.setup.script;
  while (d.next_action < script.size() && script[d.next_action].t_s <= d.t_s + 0.5 * d.params.dt_s) {
    const ScriptedAction& a = script[d.next_action++];
    if (a.type == EventType::ObjectJump) {
      d.world_T_object_true.translation_m += a.vector_m;
      if (phys) phys->world->set_object_pose(d.world_T_object_true, Vec6::Zero());
    } else if (a.type == EventType::BeliefShift) {
      d.belief_offset_m += a.vector_m;
      if (phys) phys->estimate.world_T_object.translation_m += a.vector_m;
    } else if (a.type == EventType::PushApplied && phys) {
      phys->world->add_object_impulse(a.vector_m, d.world_T_object_true.translation_m);
    }
    log_event(d, a.type, a.vector_m);
  }
}

}  // namespace graspd::engine
