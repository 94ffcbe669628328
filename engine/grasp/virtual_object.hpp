// The virtual object model, Section 5.3 and Eqn (29): far from the object, the planner grasps a
// virtual copy placed in the hand and moved to the (estimated) real object, so that approach and
// pre-shaping happen together; the copy merges into the real object on arrival.
#pragma once

#include "engine/model/model.hpp"

namespace graspd::engine {

struct VirtualObject {
  bool active = false;
  Vec3 start_offset_m = Vec3::Zero();  ///< virtual minus real position at the start
  double start_time_s = 0.0;
  double duration_s = 0.0;
};

/// Places the virtual copy at the hand's grasp centre (the real object's orientation) and plans
/// its way to the real object: duration max(min_duration, distance / approach speed).
void start_virtual_approach(const Model& model, const Params& params, const Pose& world_T_palm,
                            const Pose& world_T_real, double t_s, VirtualObject& virtual_object);

/// Minimum-jerk progress s(u) = 10u^3 - 15u^4 + 6u^5 for u in [0, 1].
double minimum_jerk(double u);

/// The pose the planner grasps at time t: the virtual copy (real pose plus the shrinking offset)
/// while active, else the real pose. Deactivates the copy once it has arrived (merge).
Pose grasp_target_pose(const Pose& world_T_real, double t_s, VirtualObject& virtual_object);

}  // namespace graspd::engine
