#include "engine/loop/snapshot.hpp"

#include <algorithm>

#include "engine/loop/recording_schema.hpp"

namespace graspd::engine {

PoseValues pose_values(const Pose& pose) {
  PoseValues v;
  for (int i = 0; i < 3; ++i) v.position_m[static_cast<std::size_t>(i)] = pose.translation_m[i];
  const Quat q(pose.rotation);
  v.quaternion_wxyz = {q.w(), q.x(), q.y(), q.z()};
  return v;
}

Snapshot make_snapshot(const Model& model) {
  Snapshot s;
  const auto pads = static_cast<std::size_t>(model.pad_count());
  s.columns.assign(recording_schema(model).size(), 0.0);
  s.theta_rad.assign(static_cast<std::size_t>(model.finger_dof_count()), 0.0);
  s.world_T_link.assign(model.robot.links.size(), PoseValues{});
  s.pad_touching.assign(pads, 0);
  s.pad_force_N.assign(pads, 0.0);
  return s;
}

void fill_snapshot(const Model& model, const SessionData& d, Snapshot& s, std::span<const double> recorded_row) {
  if (s.params_version != d.params_version) {
    s.params_version = d.params_version;
    s.params = d.params;
    s.scenario.fill('\0');
    std::copy_n(d.setup.scenario.begin(), std::min(d.setup.scenario.size(), s.scenario.size() - 1), s.scenario.begin());
  }
  s.t_s = d.t_s;
  s.tick = d.tick;
  s.paused = d.control.paused;
  s.time_scale = d.control.time_scale;
  if (recorded_row.size() == s.columns.size()) std::copy(recorded_row.begin(), recorded_row.end(), s.columns.begin());
  else write_recording_row(model, d, s.columns);
  const auto pads = std::min<std::size_t>(s.pad_touching.size(), static_cast<std::size_t>(model.pad_count()));
  s.pads_provided = d.tactile.size() >= pads && pads > 0;
  for (std::size_t k = 0; k < pads; ++k) {
    s.pad_touching[k] = s.pads_provided && d.tactile[k].touching ? 1 : 0;
    s.pad_force_N[k] = s.pads_provided ? d.tactile[k].force_N : 0.0;
  }
  for (std::size_t i = 0; i < s.theta_rad.size() && static_cast<Eigen::Index>(i) < d.hand.theta_rad.size(); ++i)
    s.theta_rad[i] = d.hand.theta_rad[static_cast<Eigen::Index>(i)];
  s.world_T_palm = pose_values(d.hand.world_T_palm);
  s.world_T_object_true = pose_values(d.world_T_object_true);
  s.world_T_object_estimate = pose_values(d.world_T_object_belief);
  s.grasp_target = pose_values(d.grasp_target);
  const auto& links = displayed_kinematics(d).world_T_link;
  for (std::size_t i = 0; i < s.world_T_link.size() && i < links.size(); ++i) s.world_T_link[i] = pose_values(links[i]);
  s.drag_active = d.drag.active;
  for (int i = 0; i < 3; ++i) {
    const auto u = static_cast<std::size_t>(i);
    s.drag_target_world_m[u] = d.drag.target_world_m[i];
    s.drag_force_N[u] = d.drag.applied_force_N[i];
    s.disturbance_force_N[u] = d.disturbance_force_N[i];
  }
  s.disturbance_count = d.disturbance_count;
  s.driver_present = d.physics != nullptr;
  s.driver_hardware = d.hardware();
  s.safety_state = d.safety.state;
  s.safety_fault = d.safety.fault;
  s.safety_trips = d.safety.trips;
  s.limit_hits = d.safety.limit_hits;
  s.watchdog_bad_cycles = d.safety.bad_cycles;
  s.driver_state_age_s = d.safety.state_age_s;
  s.stage_last_s = d.timing.last_s;
  s.stage_total_s = d.timing.total_s;
  s.events_dropped = d.events_dropped;
}

}  // namespace graspd::engine
