#include "engine/loop/snapshot.hpp"

#include <algorithm>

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
  s.contact_distance_m.assign(pads, 0.0);
  s.contact_distance_true_m.assign(pads, 0.0);
  s.theta_rad.assign(static_cast<std::size_t>(model.finger_dof_count()), 0.0);
  s.world_T_link.assign(model.robot.links.size(), PoseValues{});
  s.pad_touching.assign(pads, 0);
  s.pad_force_N.assign(pads, 0.0);
  return s;
}

void fill_snapshot(const Model& model, const SessionData& d, Snapshot& s) {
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
  const Evaluation& e = d.planner.evaluation;
  s.eps_grasp = e.grasp;
  s.eps_contact = e.contact;
  s.eps_contact_true = d.eps_contact_true;
  for (std::size_t i = 0; i < 8; ++i) s.eps_components[i] = e.components[i];
  s.joint_limit_barrier = e.joint_limit_barrier;
  s.self_collision_barrier = e.self_collision_barrier;
  s.pad_alignment = e.pad_alignment;
  s.grip_balance = e.grip_balance;
  s.equilibrium = e.equilibrium;
  s.net_wrench_residual = e.net_wrench_residual;
  s.approach_active = d.virtual_object.active;
  const auto pads = std::min<std::size_t>(s.contact_distance_m.size(), static_cast<std::size_t>(model.pad_count()));
  for (std::size_t k = 0; k < pads; ++k) {
    const auto i = static_cast<Eigen::Index>(k);
    s.contact_distance_m[k] = i < d.planner.contacts.distance_m.size() ? d.planner.contacts.distance_m[i] : 0.0;
    s.contact_distance_true_m[k] = i < d.truth_contacts.distance_m.size() ? d.truth_contacts.distance_m[i] : 0.0;
  }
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
