#include "engine/loop/session.hpp"

#include <chrono>
#include <cmath>

#include "engine/control/control.hpp"

namespace graspd::engine {
namespace {

using Clock = std::chrono::steady_clock;

constexpr std::size_t kEventCapacity = 4096;

bool all_finite(const HandConfiguration& q) { return q.world_T_palm.all_finite() && q.theta_rad.allFinite(); }

void apply_setup(const Model& model, SessionData& d) {
  const SessionSetup& s = d.setup;
  d.params = s.params;
  d.t_s = 0.0;
  d.tick = 0;
  d.hand.world_T_palm = s.world_T_palm;
  d.hand.theta_rad = s.theta_rad;
  d.world_T_object_true = s.world_T_object;
  d.belief_offset_m.setZero();
  d.world_T_object_belief = s.world_T_object;
  d.previous_belief = s.world_T_object;
  d.planner.pending_object_twist.setZero();
  d.virtual_object = VirtualObject{};
  d.drag = DragState{};
  d.disturbance_count = 0;
  d.object_velocity_m_s.setZero();
  d.next_action = 0;
  if (s.virtual_approach) {
    start_virtual_approach(model, d.params, d.hand.world_T_palm, d.world_T_object_belief, 0.0, d.virtual_object);
    log_event(d, EventType::ApproachStarted, d.virtual_object.start_offset_m);
  }
  d.grasp_target = grasp_target_pose(d.world_T_object_belief, 0.0, d.virtual_object);
}

/// Runs one stage and books its duration.
template <class F>
void timed(SessionData& d, int stage, F&& f) {
  const auto start = Clock::now();
  f();
  const double s = std::chrono::duration<double>(Clock::now() - start).count();
  d.timing.last_s[stage] = s;
  d.timing.total_s[stage] += s;
}

/// Without physics, disturbances move the object as a point mass with strong damping (10 1/s),
/// and the drag spring pulls it like in the world; the hand does not push it.
void step_object_without_physics(const ObjectModel& object, const Params& p, SessionData& d) {
  const double dt = p.dt_s;
  Vec3 force = Vec3::Zero();
  d.disturbance_force_N.setZero();
  for (std::size_t i = 0; i < d.disturbance_count;) {
    Disturbance& dist = d.disturbances[i];
    if (dist.impulse) {
      d.object_velocity_m_s += dist.vector / object.mass_kg;
      d.disturbance_force_N += dist.vector / dt;
    } else if (d.t_s < dist.until_s) {
      force += dist.vector;
      d.disturbance_force_N += dist.vector;
    }
    if (dist.impulse || d.t_s >= dist.until_s) d.disturbances[i] = d.disturbances[--d.disturbance_count];
    else ++i;
  }
  if (d.drag.active) {
    const Vec3 grab = d.world_T_object_true * d.drag.grab_point_object_m;
    d.drag.applied_force_N = drag_force(p, object.mass_kg, grab, d.object_velocity_m_s, d.drag.target_world_m);
    force += d.drag.applied_force_N;
  } else {
    d.drag.applied_force_N.setZero();
  }
  const bool moving = force.squaredNorm() > 0.0 || d.object_velocity_m_s.squaredNorm() > 1e-18;
  if (!moving) return;
  d.object_velocity_m_s += force / object.mass_kg * dt;
  d.object_velocity_m_s *= std::max(0.0, 1.0 - 10.0 * dt);
  d.world_T_object_true.translation_m += d.object_velocity_m_s * dt;
}

}  // namespace

const char* event_name(EventType type) {
  switch (type) {
    case EventType::ApproachStarted: return "approach_started";
    case EventType::ApproachMerged: return "approach_merged";
    case EventType::ObjectJump: return "object_jump";
    case EventType::BeliefShift: return "belief_shift";
    case EventType::NumericalFault: return "numerical_fault";
    case EventType::Reset: return "reset";
    case EventType::DragStarted: return "drag_started";
    case EventType::DragEnded: return "drag_ended";
    case EventType::Impulse: return "impulse";
    case EventType::ForceStarted: return "force_started";
    case EventType::ObjectMoved: return "object_moved";
    case EventType::ParamsChanged: return "params_changed";
    case EventType::Paused: return "paused";
    case EventType::Resumed: return "resumed";
    case EventType::LimitHit: return "limit_hit";
    case EventType::Touch: return "touch";
    case EventType::Release: return "release";
    case EventType::LiftStarted: return "lift_started";
    case EventType::PushApplied: return "push_applied";
  }
  return "unknown";
}

const char* stage_name(int stage) {
  static constexpr const char* names[kStageCount] = {"script", "sense", "estimate", "plan", "command", "step", "publish"};
  return stage >= 0 && stage < kStageCount ? names[stage] : "unknown";
}

void log_event(SessionData& d, EventType type, const Vec3& v, const Vec3& w) {
  if (d.events.size() >= d.events.capacity()) {
    ++d.events_dropped;
    return;
  }
  Event e;
  e.t_s = d.t_s;
  e.type = type;
  e.values = {v.x(), v.y(), v.z(), w.x(), w.y(), w.z()};
  d.events.push_back(e);
}

std::vector<std::string> recording_columns(const Model& model) {
  std::vector<std::string> c = {"t", "eps_grasp", "eps_contact"};
  for (const char* name : kEvaluationNames) c.emplace_back(name);
  for (const PadModel& pad : model.hand.pads) c.push_back("l_" + pad.name);
  for (int dof : model.hand.finger_dofs) c.push_back("q_" + model.robot.joints[model.robot.dof_joints[dof]].name);
  for (const char* name : {"palm_x", "palm_y", "palm_z", "obj_x", "obj_y", "obj_z", "est_x", "est_y", "est_z",
                           "target_x", "target_y", "target_z", "eps_contact_true", "approach",
                           "barrier_joint_limit", "barrier_self_collision", "pad_alignment"})
    c.emplace_back(name);
  return c;
}

std::unique_ptr<SessionData> make_session(const Model& model, const SessionSetup& setup, std::size_t recording_rows) {
  auto d = std::make_unique<SessionData>();
  d->setup = setup;
  resize_planner(model, d->planner);
  resize_contacts(model, d->truth_contacts);
  d->events.reserve(kEventCapacity);
  if (recording_rows == 0)
    recording_rows = static_cast<std::size_t>(std::ceil(setup.duration_s / setup.params.dt_s)) + 2;
  d->recording = Recording(recording_columns(model), recording_rows);
  d->row_scratch.resize(d->recording.column_count());
  apply_setup(model, *d);
  return d;
}

void reset_session(const Model& model, SessionData& d) {
  log_event(d, EventType::Reset);
  apply_setup(model, d);
}

void step_session(const Model& model, SessionData& d) {
  const ObjectModel& object = model.objects[static_cast<std::size_t>(d.setup.object)];
  const Params& p = d.params;

  timed(d, kStageScript, [&] {
    const auto& script = d.setup.script;
    while (d.next_action < script.size() && script[d.next_action].t_s <= d.t_s + 0.5 * p.dt_s) {
      const ScriptedAction& a = script[d.next_action++];
      if (a.type == EventType::ObjectJump) d.world_T_object_true.translation_m += a.vector_m;
      else if (a.type == EventType::BeliefShift) d.belief_offset_m += a.vector_m;
      log_event(d, a.type, a.vector_m);
    }
  });
  timed(d, kStageSense, [&] {
    // Without physics or sensor models, the measurement is the true pose.
  });
  timed(d, kStageEstimate, [&] {
    d.previous_belief = d.world_T_object_belief;
    d.world_T_object_belief = d.world_T_object_true;
    d.world_T_object_belief.translation_m += d.belief_offset_m;
  });
  double* row = d.row_scratch.data();
  timed(d, kStagePlan, [&] {
    const bool was_approaching = d.virtual_object.active;
    const Pose target = grasp_target_pose(d.world_T_object_belief, d.t_s, d.virtual_object);
    if (was_approaching && !d.virtual_object.active) log_event(d, EventType::ApproachMerged);
    const Vec6 dc = twist_between(d.grasp_target, target);  // dc_real + dc_virtual, Eqn (29)
    d.grasp_target = target;
    // The state this tick reports is the one the planner evaluated, before its step.
    const Vec3 palm = d.hand.world_T_palm.translation_m;
    const int m_c = model.pad_count(), m_theta = model.finger_dof_count();
    for (int i = 0; i < m_theta; ++i) row[11 + m_c + i] = d.hand.theta_rad[i];
    for (int i = 0; i < 3; ++i) row[11 + m_c + m_theta + i] = palm[i];
    d.last_step = plan_step(model, p, object, target, dc, d.hand, d.planner);
  });
  timed(d, kStageCommand, [&] {
    // The free-floating hand follows the plan exactly; the truth contacts are for telemetry.
    compute_contacts(model, d.planner.kin, object, d.world_T_object_true, d.truth_contacts);
    d.eps_contact_true = contact_evaluation(d.truth_contacts.distance_m, p.contact_weight);
  });
  bool fault = false;
  timed(d, kStageStep, [&] {
    step_object_without_physics(object, p, d);
    fault = !all_finite(d.hand) || !std::isfinite(d.planner.evaluation.grasp) ||
            !std::isfinite(d.planner.evaluation.contact) || !d.world_T_object_true.all_finite();
    d.t_s += p.dt_s;
    ++d.tick;
  });
  timed(d, kStagePublish, [&] {
    const Evaluation& e = d.planner.evaluation;
    const int m_c = model.pad_count(), m_theta = model.finger_dof_count();
    row[0] = d.t_s - p.dt_s;
    row[1] = e.grasp;
    row[2] = e.contact;
    for (int i = 0; i < 8; ++i) row[3 + i] = e.components[i];
    for (int k = 0; k < m_c; ++k) row[11 + k] = d.planner.contacts.distance_m[k];
    double* tail = row + 11 + m_c + m_theta + 3;
    for (int i = 0; i < 3; ++i) {
      tail[i] = d.world_T_object_true.translation_m[i];
      tail[3 + i] = d.world_T_object_belief.translation_m[i];
      tail[6 + i] = d.grasp_target.translation_m[i];
    }
    tail[9] = d.eps_contact_true;
    tail[10] = d.virtual_object.active ? 1.0 : 0.0;
    tail[11] = e.joint_limit_barrier;
    tail[12] = e.self_collision_barrier;
    tail[13] = e.pad_alignment;
    const auto out = d.recording.append();
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = row[i];
  });
  if (fault) {
    log_event(d, EventType::NumericalFault);
    const double t = d.t_s;
    apply_setup(model, d);
    d.t_s = t;
  }
}

}  // namespace graspd::engine
