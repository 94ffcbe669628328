// Commands on the loop thread: each op's effect on the session. The commands arrive validated
// (parse_command on the network side); nothing here parses, looks up a key or allocates, apart
// from a Reset that builds a new setup.
#include "engine/loop/commands.hpp"

#include <algorithm>

namespace graspd::engine {
namespace {

Vec3 vec(const Vec3Values& a) { return {a[0], a[1], a[2]}; }

void add_disturbance(SessionData& d, const Disturbance& dist) {
  // Forget finished forces first; impulses are consumed by step_session.
  std::size_t kept = 0;
  for (std::size_t i = 0; i < d.disturbance_count; ++i) {
    const Disturbance& x = d.disturbances[i];
    if (x.impulse || x.until_s > d.t_s) d.disturbances[kept++] = x;
  }
  d.disturbance_count = kept;
  if (d.disturbance_count >= kMaxDisturbances) {
    log_event(d, EventType::LimitHit, Vec3(static_cast<double>(kMaxDisturbances), 0, 0));
    return;
  }
  d.disturbances[d.disturbance_count++] = dist;
}

/// A bit per ParamGroup of the keys in `params`.
unsigned groups_of(const ParamList& params) {
  unsigned mask = 0;
  for (const ParamAssignment& a : params) mask |= 1u << static_cast<unsigned>(param_group(a.id));
  return mask;
}

/// Hands a live change to the part that owns each changed group. Every part but the ODE world
/// reads its parameters from `data.params` each tick, so for them the new values are in force at
/// the next tick; the world keeps its own copy and takes it now (apply_live_params).
void apply_param_groups(const Model& model, SessionData& d, unsigned changed) {
  if (changed & (1u << static_cast<unsigned>(ParamGroup::World))) apply_live_params(model, d);  // reaches ODE at once
}

void apply(const Model&, SessionData& d, const cmd::EStop&) {
  if (Driver* driver = session_driver(d)) safety_estop(*driver, d.t_s, d.driver_state, d.safety);
  publish_safety_notices(d);
}
void apply(const Model&, SessionData& d, const cmd::Recover&) {
  if (Driver* driver = session_driver(d)) safety_recover(*driver, d.t_s, d.safety);
  publish_safety_notices(d);
}
void apply(const Model&, SessionData& d, const cmd::Pause&) {
  d.control.paused = true;
  d.control.steps_requested = 0;
  log_event(d, EventType::Paused);
}
void apply(const Model&, SessionData& d, const cmd::Resume&) {
  d.control.paused = false;
  d.control.steps_requested = 0;
  log_event(d, EventType::Resumed);
}
void apply(const Model&, SessionData& d, const cmd::Step& c) {
  if (!d.control.paused) log_event(d, EventType::Paused);
  d.control.paused = true;
  d.control.steps_requested = std::min<std::int64_t>(d.control.steps_requested + c.n, kMaxStepsPerCommand);
}

void apply(const Model& model, SessionData& d, const cmd::Reset& c) {
  if (c.scenario || c.params.count > 0) {
    // A new setup: rare, so allowed to allocate.
    try {
      if (d.setup.remake == nullptr) throw std::logic_error("the setup cannot be remade");
      Params p = d.setup.params;
      for (const ParamAssignment& a : c.params) set_param(p, a.id, a.value);
      const std::string scenario = c.scenario ? std::string(c.scenario->view()) : d.setup.scenario;
      d.setup = d.setup.remake(model, scenario, p, d.setup.object, d.setup.seed, d.setup.duration_s, d.setup.physics);
    } catch (const std::exception&) {
      log_event(d, EventType::LimitHit);  // validated before; keep the old setup
    }
  }
  d.drag = DragState{};
  d.disturbance_count = 0;
  reset_session(model, d);
  ++d.params_version;  // the parameters are the setup's again
}

void apply(const Model& model, SessionData& d, const cmd::SetParams& c) {
  for (const ParamAssignment& a : c.params) {
    if (param_value_problem(a.id, a.value)) {  // validated before; never allocates on valid input
      log_event(d, EventType::LimitHit);
      continue;
    }
    d.params.*(param_spec(a.id).member) = a.value;
  }
  apply_param_groups(model, d, groups_of(c.params));
  ++d.params_version;
  log_event(d, EventType::ParamsChanged, Vec3(static_cast<double>(c.params.count), 0, 0));
}

void apply(const Model&, SessionData& d, const cmd::DragStart& c) {
  const Vec3 point = vec(c.point_world_m);
  d.drag.active = true;
  d.drag.grab_point_object_m = d.world_T_object_true.inverse() * point;
  d.drag.target_world_m = vec(c.target_world_m.value_or(c.point_world_m));
  d.drag.applied_force_N.setZero();
  log_event(d, EventType::DragStarted, d.drag.target_world_m, point);
}
void apply(const Model&, SessionData& d, const cmd::DragMove& c) {
  if (!d.drag.active) return;  // a move after the end is harmless
  d.drag.target_world_m = vec(c.target_world_m);
}
void apply(const Model&, SessionData& d, const cmd::DragEnd&) {
  if (!d.drag.active) return;
  log_event(d, EventType::DragEnded, d.drag.applied_force_N);
  d.drag.active = false;
  d.drag.applied_force_N.setZero();
}
void apply(const Model&, SessionData& d, const cmd::Disturb& c) {
  Disturbance x;
  x.impulse = c.kind == DisturbKind::Impulse;
  x.vector = vec(c.vector);
  x.point_world_m = vec(c.point_world_m);
  x.until_s = x.impulse ? d.t_s : d.t_s + c.duration_s.value_or(0.0);
  add_disturbance(d, x);
  log_event(d, x.impulse ? EventType::Impulse : EventType::ForceStarted, x.vector, x.point_world_m);
}
void apply(const Model& model, SessionData& d, const cmd::MoveObject& c) {
  Pose pose = d.world_T_object_true;
  pose.translation_m = vec(c.position_m);
  if (c.rpy_rad) pose.rotation = rotation_from_rpy((*c.rpy_rad)[0], (*c.rpy_rad)[1], (*c.rpy_rad)[2]);
  move_object(model, d, pose);  // a physical object's body too
  log_event(d, EventType::ObjectMoved, d.world_T_object_true.translation_m);
}
void apply(const Model&, SessionData& d, const cmd::TimeScale& c) {
  d.control.time_scale = std::clamp(c.scale, kMinTimeScale, kMaxTimeScale);
}

}  // namespace

void apply_command(const Model& model, SessionData& d, const Command& c) {
  if (validate_for_driver(c, d.physics != nullptr, d.hardware())) return;  // the server refused it already
  std::visit([&](const auto& x) { apply(model, d, x); }, c);
}

}  // namespace graspd::engine
