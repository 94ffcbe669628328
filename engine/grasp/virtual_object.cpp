#include "engine/grasp/virtual_object.hpp"

#include <algorithm>

namespace graspd::engine {

void start_virtual_approach(const Model& model, const Params& params, const Pose& world_T_palm,
                            const Pose& world_T_real, double t_s, VirtualObject& v) {
  const Vec3 grasp_centre = world_T_palm * model.hand.grasp_centre_palm_m;
  v.active = true;
  v.start_offset_m = grasp_centre - world_T_real.translation_m;
  v.start_time_s = t_s;
  v.duration_s = std::max(params.approach_min_duration_s, v.start_offset_m.norm() / params.approach_speed_m_s);
}

double minimum_jerk(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
}

Pose grasp_target_pose(const Pose& world_T_real, double t_s, VirtualObject& v) {
  if (!v.active) return world_T_real;
  const double u = v.duration_s > 0.0 ? (t_s - v.start_time_s) / v.duration_s : 1.0;
  const double remaining = 1.0 - minimum_jerk(u);
  if (u >= 1.0) {  // arrived: the copy coincides with the real object and merges
    v.active = false;
    return world_T_real;
  }
  Pose target = world_T_real;
  target.translation_m += remaining * v.start_offset_m;
  return target;
}

}  // namespace graspd::engine
