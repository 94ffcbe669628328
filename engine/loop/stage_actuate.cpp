// Stage 6, actuate: the disturbances and the drag spring act on the object, the world steps by
// one tick (a robot moves on its own: nothing to step; without physics the object moves as a
// damped point mass), the clock advances, and the state is checked for numerical faults.
#include "engine/loop/stages.hpp"

#include <algorithm>
#include <cmath>

namespace graspd::engine {
namespace {

/// Below this squared speed a kinematic object counts as at rest (a rounding floor, 1e-9 m/s).
constexpr double kAtRest_m2_per_s2 = 1e-18;

bool all_finite(const HandConfiguration& q) { return q.world_T_palm.all_finite() && q.theta_rad.allFinite(); }

/// Without physics, disturbances move the object as a point mass with strong damping
/// (kinematic.object_damping_per_s), and the drag spring pulls it like in the world; the hand
/// does not push it.
void step_object_without_physics(const ObjectModel& object, const Params& p, SessionData& d) {
  const double dt = p.dt_s;
  Vec3 force = Vec3::Zero();
  consume_disturbances(d, dt, [&](const Disturbance& dist) {
    if (dist.impulse) d.object_velocity_m_s += dist.vector / object.mass_kg;
    else force += dist.vector;
  });
  if (d.drag.active) {
    const Vec3 grab = d.world_T_object_true * d.drag.grab_point_object_m;
    d.drag.applied_force_N = drag_force(p, object.mass_kg, grab, d.object_velocity_m_s, d.drag.target_world_m);
    force += d.drag.applied_force_N;
  } else {
    d.drag.applied_force_N.setZero();
  }
  const bool moving = force.squaredNorm() > 0.0 || d.object_velocity_m_s.squaredNorm() > kAtRest_m2_per_s2;
  if (!moving) return;
  d.object_velocity_m_s += force / object.mass_kg * dt;
  d.object_velocity_m_s *= std::max(0.0, 1.0 - p.kinematic_object_damping_per_s * dt);
  d.world_T_object_true.translation_m += d.object_velocity_m_s * dt;
}

/// The disturbances and the drag spring as forces on the ODE object.
void apply_disturbances_to_world(const ObjectModel& object, const Params& p, SessionData& d) {
  World& world = *d.physics->world;
  const WorldState& st = d.physics->state;
  consume_disturbances(d, p.dt_s, [&](const Disturbance& dist) {
    if (dist.impulse) world.add_object_impulse(dist.vector, dist.point_world_m);
    else world.add_object_force(dist.vector, dist.point_world_m);
  });
  if (d.drag.active) {
    const Vec3 grab = st.world_T_object * d.drag.grab_point_object_m;
    const Vec3 grab_velocity = st.object_twist.head<3>() + st.object_twist.tail<3>().cross(grab - st.world_T_object.translation_m);
    d.drag.applied_force_N = drag_force(p, object.mass_kg, grab, grab_velocity, d.drag.target_world_m);
    world.add_object_force(d.drag.applied_force_N, grab);
  } else {
    d.drag.applied_force_N.setZero();
  }
}

}  // namespace

bool actuate(const Model& model, SessionData& d) {
  const Params& p = d.params;
  const ObjectModel& object = session_object(model, d);
  PhysicsData* phys = d.physics.get();
  bool fault = false;
  if (phys && !d.hardware()) {
    apply_disturbances_to_world(object, p, d);
    phys->world->step(p.dt_s);
    fault = !phys->world->finite();
  } else if (!phys) {
    step_object_without_physics(object, p, d);
  }
  d.fault_cause = (fault ? 1 : 0) | (all_finite(d.hand) ? 0 : 2) | (std::isfinite(d.planner.evaluation.grasp) ? 0 : 4) |
                  (std::isfinite(d.planner.evaluation.contact) ? 0 : 8) | (d.world_T_object_true.all_finite() ? 0 : 16);
  fault = d.fault_cause != 0;
  d.t_s += p.dt_s;
  ++d.tick;
  return fault;
}

}  // namespace graspd::engine
