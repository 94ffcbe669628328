#include "engine/loop/commands.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "engine/model/params.hpp"
#include "engine/scenario/scenario.hpp"

namespace graspd::engine {
namespace {

constexpr const char* kNames[kCommandTypeCount] = {"pause",    "resume",     "step",       "reset",
                                                   "set_params", "drag_start", "drag_move", "drag_end",
                                                   "disturb",  "move_object", "time_scale",
                                                   "estop",    "recover"};

Vec3 vec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

std::optional<std::string> check_vector(const std::array<double, 3>& v, const char* field, double limit,
                                        const char* unit) {
  for (std::size_t i = 0; i < 3; ++i)
    if (!std::isfinite(v[i])) return std::string(field) + "[" + std::to_string(i) + "] must be a finite number";
  const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (n > limit) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s has magnitude %g %s, more than the limit %g %s", field, n, unit, limit, unit);
    return std::string(buf);
  }
  return std::nullopt;
}

std::optional<std::string> check_params(const Command& c) {
  if (c.param_count > kMaxParamAssignments)
    return "params: at most " + std::to_string(kMaxParamAssignments) + " keys per command";
  for (std::uint32_t i = 0; i < c.param_count; ++i) {
    const std::string key(fixed_view(c.params[i].key));
    try {
      Params scratch;
      set_param(scratch, key, c.params[i].value);
    } catch (const std::exception& e) {
      return std::string("params.") + key + ": " + e.what();
    }
  }
  return std::nullopt;
}

bool known_scenario(std::string_view name) {
  for (const ScenarioInfo& s : scenarios())
    if (name == s.name) return true;
  return false;
}

std::string scenario_list() {
  std::string names;
  for (const ScenarioInfo& s : scenarios()) names += (names.empty() ? "" : ", ") + std::string(s.name);
  return names;
}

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

}  // namespace

const char* command_name(CommandType type) {
  const int i = static_cast<int>(type);
  return i >= 0 && i < kCommandTypeCount ? kNames[i] : "unknown";
}

std::optional<CommandType> command_type_from_name(std::string_view name) {
  for (int i = 0; i < kCommandTypeCount; ++i)
    if (name == kNames[i]) return static_cast<CommandType>(i);
  return std::nullopt;
}

bool add_param(Command& c, std::string_view key, double value) {
  if (c.param_count >= kMaxParamAssignments) return false;
  ParamAssignment& a = c.params[c.param_count];
  if (!copy_fixed(a.key, key)) return false;
  a.value = value;
  ++c.param_count;
  return true;
}

std::optional<std::string> validate_command(const Model& model, const Command& c) {
  (void)model;
  switch (c.type) {
    case CommandType::Pause:
    case CommandType::Resume:
    case CommandType::DragEnd:
      return std::nullopt;
    case CommandType::Step:
      if (c.steps < 1 || c.steps > kMaxStepsPerCommand)
        return "steps must be an integer in [1, " + std::to_string(kMaxStepsPerCommand) + "]";
      return std::nullopt;
    case CommandType::Reset: {
      const std::string_view s = fixed_view(c.scenario);
      if (!s.empty() && !known_scenario(s))
        return "scenario: unknown scenario '" + std::string(s) + "' (known: " + scenario_list() + ")";
      return check_params(c);
    }
    case CommandType::SetParams:
      if (c.param_count == 0) return "params: give at least one key";
      return check_params(c);
    case CommandType::DragStart:
      if (auto e = check_vector(c.point_world_m, "point_world_m", kMaxWorkspace_m, "m")) return e;
      return check_vector(c.target_world_m, "target_world_m", kMaxWorkspace_m, "m");
    case CommandType::DragMove:
      return check_vector(c.target_world_m, "target_world_m", kMaxWorkspace_m, "m");
    case CommandType::Disturb: {
      if (auto e = check_vector(c.point_world_m, "point_world_m", kMaxWorkspace_m, "m")) return e;
      if (c.impulse) return check_vector(c.vector, "vector", kMaxImpulse_Ns, "N s");
      if (auto e = check_vector(c.vector, "vector", kMaxForce_N, "N")) return e;
      if (!std::isfinite(c.duration_s) || c.duration_s <= 0.0 || c.duration_s > kMaxDisturbDuration_s)
        return "duration_s must be in (0, " + std::to_string(static_cast<int>(kMaxDisturbDuration_s)) + "] s for a force";
      return std::nullopt;
    }
    case CommandType::MoveObject:
      if (auto e = check_vector(c.position_m, "position_m", kMaxWorkspace_m, "m")) return e;
      if (c.has_rotation) return check_vector(c.rpy_rad, "rpy_rad", 100.0, "rad");
      return std::nullopt;
    case CommandType::TimeScale:
      if (!std::isfinite(c.time_scale) || c.time_scale < kMinTimeScale || c.time_scale > kMaxTimeScale)
        return "scale must be a number in [0.01, 1]";
      return std::nullopt;
    case CommandType::EStop:
    case CommandType::Recover:
      return std::nullopt;
  }
  return "unknown command type";
}

namespace {
bool simulation_only(CommandType t) {
  switch (t) {
    case CommandType::Pause:
    case CommandType::Step:
    case CommandType::TimeScale:
    case CommandType::MoveObject:
    case CommandType::DragStart:
    case CommandType::DragMove:
    case CommandType::DragEnd:
    case CommandType::Disturb:
      return true;
    default:
      return false;
  }
}
}  // namespace

std::optional<std::string> validate_for_driver(const Command& c, bool physical, bool hardware) {
  if (hardware && simulation_only(c.type))
    return std::string(command_name(c.type)) +
           " is refused on a hardware driver: pause, step, time scaling, moving the object, drag and disturbances "
           "exist only in simulation";
  if (!physical && (c.type == CommandType::EStop || c.type == CommandType::Recover))
    return std::string(command_name(c.type)) + " needs a physical session (physics ode): without physics there is no driver";
  return std::nullopt;
}

std::optional<std::string> validate_command(const Model& model, const SessionData& data, const Command& c) {
  (void)data;
  return validate_command(model, c);
}

void apply_command(const Model& model, SessionData& d, const Command& c) {
  if (validate_for_driver(c, d.physics != nullptr, d.hardware())) return;  // the server refused it already
  switch (c.type) {
    case CommandType::EStop:
      if (Driver* driver = session_driver(d)) safety_estop(*driver, d.t_s, d.driver_state, d.safety);
      publish_safety_notices(d);
      return;
    case CommandType::Recover:
      if (Driver* driver = session_driver(d)) safety_recover(*driver, d.t_s, d.safety);
      publish_safety_notices(d);
      return;
    case CommandType::Pause:
      d.control.paused = true;
      d.control.steps_requested = 0;
      log_event(d, EventType::Paused);
      return;
    case CommandType::Resume:
      d.control.paused = false;
      d.control.steps_requested = 0;
      log_event(d, EventType::Resumed);
      return;
    case CommandType::Step:
      if (!d.control.paused) log_event(d, EventType::Paused);
      d.control.paused = true;
      d.control.steps_requested = std::min<std::int64_t>(d.control.steps_requested + c.steps, kMaxStepsPerCommand);
      return;
    case CommandType::Reset: {
      const std::string_view name = fixed_view(c.scenario);
      try {
        if (!name.empty() || c.param_count > 0) {
          // A new setup: rare, so allowed to allocate.
          Params p = d.setup.params;
          for (std::uint32_t i = 0; i < c.param_count; ++i) set_param(p, fixed_view(c.params[i].key), c.params[i].value);
          const std::string scenario = name.empty() ? d.setup.scenario : std::string(name);
          d.setup = make_setup(model, scenario, p, d.setup.object, d.setup.seed, d.setup.duration_s, d.setup.physics);
        }
      } catch (const std::exception&) {
        log_event(d, EventType::LimitHit);  // validated before; keep the old setup
      }
      d.drag = DragState{};
      d.disturbance_count = 0;
      reset_session(model, d);
      return;
    }
    case CommandType::SetParams:
      for (std::uint32_t i = 0; i < c.param_count && i < kMaxParamAssignments; ++i) {
        try {
          set_param(d.params, fixed_view(c.params[i].key), c.params[i].value);
        } catch (const std::exception&) {
          log_event(d, EventType::LimitHit);
        }
      }
      apply_live_params(model, d);  // the world's keys reach ODE at once
      log_event(d, EventType::ParamsChanged, Vec3(static_cast<double>(c.param_count), 0, 0));
      return;
    case CommandType::DragStart: {
      const Vec3 point = vec(c.point_world_m);
      d.drag.active = true;
      d.drag.grab_point_object_m = d.world_T_object_true.inverse() * point;
      d.drag.target_world_m = vec(c.target_world_m);
      d.drag.applied_force_N.setZero();
      log_event(d, EventType::DragStarted, d.drag.target_world_m, point);
      return;
    }
    case CommandType::DragMove:
      if (!d.drag.active) return;  // a move after the end is harmless
      d.drag.target_world_m = vec(c.target_world_m);
      return;
    case CommandType::DragEnd:
      if (!d.drag.active) return;
      log_event(d, EventType::DragEnded, d.drag.applied_force_N);
      d.drag.active = false;
      d.drag.applied_force_N.setZero();
      return;
    case CommandType::Disturb: {
      Disturbance x;
      x.impulse = c.impulse;
      x.vector = vec(c.vector);
      x.point_world_m = vec(c.point_world_m);
      x.until_s = c.impulse ? d.t_s : d.t_s + c.duration_s;
      add_disturbance(d, x);
      log_event(d, c.impulse ? EventType::Impulse : EventType::ForceStarted, x.vector, x.point_world_m);
      return;
    }
    case CommandType::MoveObject: {
      Pose pose = d.world_T_object_true;
      pose.translation_m = vec(c.position_m);
      if (c.has_rotation) pose.rotation = rotation_from_rpy(c.rpy_rad[0], c.rpy_rad[1], c.rpy_rad[2]);
      move_object(model, d, pose);  // a physical object's body too
      log_event(d, EventType::ObjectMoved, d.world_T_object_true.translation_m);
      return;
    }
    case CommandType::TimeScale:
      d.control.time_scale = std::clamp(c.time_scale, kMinTimeScale, kMaxTimeScale);
      return;
  }
}

}  // namespace graspd::engine
