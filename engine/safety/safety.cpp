#include "engine/safety/safety.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <stdexcept>

namespace graspd::engine {

const char* safety_state_name(SafetyState state) {
  switch (state) {
    case SafetyState::Unconfigured: return "UNCONFIGURED";
    case SafetyState::Inactive: return "INACTIVE";
    case SafetyState::Active: return "ACTIVE";
    case SafetyState::Fault: return "FAULT";
  }
  return "UNKNOWN";
}

const char* safety_fault_name(SafetyFault fault) {
  switch (fault) {
    case SafetyFault::None: return "none";
    case SafetyFault::EStop: return "estop";
    case SafetyFault::StaleState: return "stale_state";
    case SafetyFault::MissedCycles: return "missed_cycles";
    case SafetyFault::ReadError: return "read_error";
    case SafetyFault::WriteError: return "write_error";
    case SafetyFault::ActivateError: return "activate_error";
    case SafetyFault::NonFinite: return "non_finite_command";
  }
  return "unknown";
}

const char* limit_kind_name(LimitKind kind) {
  switch (kind) {
    case LimitKind::Position: return "position";
    case LimitKind::Velocity: return "velocity";
    case LimitKind::Acceleration: return "acceleration";
    case LimitKind::Torque: return "torque";
  }
  return "unknown";
}

SafetyConfig safety_config_from_json(const std::string& text, const SafetyConfig& base) {
  const auto root = nlohmann::json::parse(text, nullptr, false);
  if (root.is_discarded() || !root.is_object()) throw std::invalid_argument("driver configuration: not a JSON object");
  SafetyConfig c = base;
  if (!root.contains("safety")) return c;
  const auto& j = root["safety"];
  if (!j.is_object()) throw std::invalid_argument("driver configuration: 'safety' must be an object");
  auto number = [&](const std::string& key, double lo, double hi) {
    const auto& v = j[key];
    if (!v.is_number()) throw std::invalid_argument("safety." + key + ": must be a number");
    const double x = v.get<double>();
    if (!std::isfinite(x) || x < lo || x > hi)
      throw std::invalid_argument("safety." + key + ": " + v.dump() + " is out of range [" + nlohmann::json(lo).dump() +
                                  ", " + nlohmann::json(hi).dump() + "]");
    return x;
  };
  for (const auto& [key, value] : j.items()) {
    if (key == "watchdog_cycles") {
      if (!value.is_number_integer()) throw std::invalid_argument("safety.watchdog_cycles: must be an integer");
      c.watchdog_cycles = static_cast<int>(number(key, 1, 10000));
    } else if (key == "max_state_age_s") {
      c.max_state_age_s = number(key, 0.001, 10.0);
    } else if (key == "count_missed_deadlines") {
      if (!value.is_boolean()) throw std::invalid_argument("safety.count_missed_deadlines: must be true or false");
      c.count_missed_deadlines = value.get<bool>();
    } else if (key == "velocity_scale") {
      c.velocity_scale = number(key, 0.001, 1.0);
    } else if (key == "acceleration_limit_scale") {
      c.acceleration_limit_scale = number(key, 0.0, 10000.0);
    } else if (key == "torque_scale") {
      c.torque_scale = number(key, 0.001, 1.0);
    } else if (key == "position_margin_rad") {
      c.position_margin_rad = number(key, 0.0, 0.5);
    } else if (key == "lowpass_cutoff_hz") {
      c.lowpass_cutoff_hz = number(key, 0.0, 500.0);
    } else if (key == "limit_report_period_s") {
      c.limit_report_period_s = number(key, 0.0, 3600.0);
    } else if (key == "recover_velocity_scale") {
      c.recover_velocity_scale = number(key, 0.001, 1.0);
    } else if (key == "mode") {
      const std::string m = value.is_string() ? value.get<std::string>() : "";
      if (m == "position") c.mode = CommandMode::Position;
      else if (m == "velocity") c.mode = CommandMode::Velocity;
      else if (m == "torque") c.mode = CommandMode::Torque;
      else throw std::invalid_argument("safety.mode: must be \"position\", \"velocity\" or \"torque\"");
    } else {
      throw std::invalid_argument("safety: unknown key '" + key +
                                  "' (known: watchdog_cycles, max_state_age_s, count_missed_deadlines, velocity_scale, "
                                  "acceleration_limit_scale, torque_scale, position_margin_rad, lowpass_cutoff_hz, mode, "
                                  "limit_report_period_s, recover_velocity_scale)");
    }
  }
  return c;
}

std::vector<JointLimit> joint_limits_from_model(const Model& model, const SafetyConfig& config) {
  std::vector<JointLimit> out;
  for (int dof = 0; dof < model.robot.dof_count(); ++dof) {
    const JointModel& j = model.robot.joints[static_cast<std::size_t>(model.robot.dof_joints[static_cast<std::size_t>(dof)])];
    JointLimit l;
    l.lower = j.lower_rad;
    l.upper = j.upper_rad;
    if (l.upper > l.lower + 2 * config.position_margin_rad) {
      l.lower += config.position_margin_rad;
      l.upper -= config.position_margin_rad;
    }
    l.velocity = j.velocity_limit > 0 ? j.velocity_limit * config.velocity_scale : 0.0;
    l.acceleration = l.velocity > 0 ? l.velocity * config.acceleration_limit_scale : 0.0;
    l.effort = j.effort_limit > 0 ? j.effort_limit * config.torque_scale : 0.0;
    out.push_back(l);
  }
  return out;
}

namespace {

void notify(SafetyData& s, const SafetyNotice& n) {
  if (s.notice_count >= s.notices.size()) {
    ++s.notices_dropped;
    return;
  }
  s.notices[s.notice_count++] = n;
}

void set_state(SafetyData& s, double t_s, SafetyState state, SafetyFault fault) {
  if (s.state == state && s.fault == fault) return;
  s.state = state;
  s.fault = fault;
  SafetyNotice n;
  n.type = SafetyNotice::Type::StateChanged;
  n.t_s = t_s;
  n.state = state;
  n.fault = fault;
  notify(s, n);
}

/// Books a limit that binds or clears its bit. A binding start is a notice when it is the first
/// of its dof and kind in the report period; later ones wait in pending_hits for the period's end.
void limit(SafetyData& s, double t_s, int dof, LimitKind kind, bool binds, double value, double bound) {
  std::uint8_t& bits = s.binding[static_cast<std::size_t>(dof)];
  const auto bit = static_cast<std::uint8_t>(1u << static_cast<unsigned>(kind));
  if (!binds) {
    bits = static_cast<std::uint8_t>(bits & ~bit);
    return;
  }
  ++s.limit_hits[static_cast<std::size_t>(kind)];
  if (bits & bit) return;
  bits = static_cast<std::uint8_t>(bits | bit);
  PendingLimitHits& p = s.pending_hits[static_cast<std::size_t>(dof)][static_cast<std::size_t>(kind)];
  if (p.reported) {
    if (p.count == 0 || std::abs(value) > std::abs(p.value)) p.value = value;
    p.limit = bound;
    ++p.count;
    return;
  }
  p.reported = true;
  SafetyNotice n;
  n.type = SafetyNotice::Type::LimitHit;
  n.t_s = t_s;
  n.dof = dof;
  n.kind = kind;
  n.value = value;
  n.limit = bound;
  notify(s, n);
}

/// |x| beyond `limit` by more than rounding (a planner that respects a limit exactly is not clamped).
bool beyond(double x_abs, double limit) { return x_abs > limit * (1.0 + 1e-9) + 1e-12; }
bool outside(double q, const JointLimit& l) {
  return l.upper > l.lower && (q < l.lower - 1e-9 * (1.0 + std::abs(l.lower)) || q > l.upper + 1e-9 * (1.0 + std::abs(l.upper)));
}

bool has_state(const DriverState& st) { return st.received_s >= 0.0 && st.sequence > 0; }

/// On the way back after a recovery: the velocity limit scaled by recover_velocity_scale, and
/// an acceleration limit that ramps it in over kRecoverRamp_s (the joint's own when tighter).
/// These bound on purpose, so they are not limit hits.
constexpr double kRecoverRamp_s = 0.1;

JointLimit recovery_limit(const SafetyData& s, const JointLimit& l) {
  JointLimit r = l;
  if (l.velocity > 0) {
    r.velocity = l.velocity * s.config.recover_velocity_scale;
    const double ramp = r.velocity / kRecoverRamp_s;
    r.acceleration = l.acceleration > 0 ? std::min(l.acceleration, ramp) : ramp;
  }
  return r;
}

/// On the way back: the velocity toward the command that can still stop there at the recovery's
/// acceleration (v <= sqrt(2 a |gap|)), so the joint arrives without overshoot.
double recovery_velocity(double v_to_command, const JointLimit& l, double dt) {
  if (!(l.acceleration > 0)) return v_to_command;
  const double gap = std::abs(v_to_command) * dt;
  const double v_stop = std::sqrt(2.0 * l.acceleration * gap);
  return std::abs(v_to_command) <= v_stop ? v_to_command : std::copysign(v_stop, v_to_command);
}

/// Recovery is over for a position-mode dof when the full limits can take the last step: the
/// remaining gap within one tick at the joint's velocity limit, the step's change of velocity
/// within its acceleration limit.
bool recovered_position(const SafetyData& s, int dof, const JointLimit& l) {
  const auto i = static_cast<Eigen::Index>(dof);
  const double step = s.filtered_position_rad[i] - s.out.position_rad[i];  // the next tick's, at q_des
  if (l.velocity > 0 && std::abs(step) > 0.5 * l.velocity * s.dt_s) return false;
  const double dv = std::abs(step / s.dt_s - s.previous_velocity_rad_s[i]);
  return !(l.acceleration > 0) || dv <= 0.5 * l.acceleration * s.dt_s;
}

/// The limited command for one position-mode dof.
void filter_position(SafetyData& s, double t_s, int dof, double q_des, double v_des, double tau, const JointLimit& limits) {
  const JointLimit l = s.recovering ? recovery_limit(s, limits) : limits;
  const auto i = static_cast<Eigen::Index>(dof);
  const double dt = s.dt_s;
  double q = q_des;
  if (s.config.lowpass_cutoff_hz > 0) {
    const double alpha = 1.0 - std::exp(-2.0 * std::numbers::pi * s.config.lowpass_cutoff_hz * dt);
    s.filtered_position_rad[i] += alpha * (q_des - s.filtered_position_rad[i]);
    q = s.filtered_position_rad[i];
  } else {
    s.filtered_position_rad[i] = q_des;
  }
  const double q_prev = s.previous_position_rad[i], v_prev = s.previous_velocity_rad_s[i];
  double v = (q - q_prev) / dt;
  bool moved = false;
  if (s.recovering) {
    const double v_approach = recovery_velocity(v, l, dt);
    moved = v_approach != v;
    v = v_approach;
  }
  const bool v_binds = l.velocity > 0 && beyond(std::abs(v), l.velocity);
  const bool report = !s.recovering;
  limit(s, t_s, dof, LimitKind::Velocity, report && (v_binds || (l.velocity > 0 && beyond(std::abs(v_des), l.velocity))), v,
        l.velocity);
  if (v_binds) {
    v = std::copysign(l.velocity, v);
    moved = true;
  }
  const bool a_binds = l.acceleration > 0 && beyond(std::abs(v - v_prev), l.acceleration * dt);
  limit(s, t_s, dof, LimitKind::Acceleration, report && a_binds, (v - v_prev) / dt, l.acceleration);
  if (a_binds) {
    v = v_prev + std::copysign(l.acceleration * dt, v - v_prev);
    moved = true;
  }
  if (moved) q = q_prev + v * dt;
  const bool p_binds = outside(q, l);
  limit(s, t_s, dof, LimitKind::Position, p_binds, q, q < l.lower ? l.lower : l.upper);
  if (p_binds) {
    q = std::clamp(q, l.lower, l.upper);
    v = (q - q_prev) / dt;
  }
  if (l.velocity > 0 && beyond(std::abs(v_des), l.velocity)) v_des = std::copysign(l.velocity, v_des);
  const bool t_binds = l.effort > 0 && beyond(std::abs(tau), l.effort);
  limit(s, t_s, dof, LimitKind::Torque, t_binds, tau, l.effort);
  if (t_binds) tau = std::copysign(l.effort, tau);
  s.out.position_rad[i] = q;
  s.out.velocity_rad_s[i] = v_des;
  s.out.torque_Nm[i] = tau;
  s.previous_position_rad[i] = q;
  s.previous_velocity_rad_s[i] = v;
}

/// The limited command for one velocity-mode dof: velocity and acceleration limits, and no
/// motion further past a position limit (judged on the integrated target).
void filter_velocity(SafetyData& s, double t_s, int dof, double v_des, double tau, const JointLimit& limits) {
  const JointLimit l = s.recovering ? recovery_limit(s, limits) : limits;
  const auto i = static_cast<Eigen::Index>(dof);
  const double dt = s.dt_s;
  double v = v_des;
  const double v_prev = s.previous_velocity_rad_s[i];
  const bool v_binds = l.velocity > 0 && beyond(std::abs(v), l.velocity);
  limit(s, t_s, dof, LimitKind::Velocity, v_binds && !s.recovering, v, l.velocity);
  if (v_binds) v = std::copysign(l.velocity, v);
  const bool a_binds = l.acceleration > 0 && beyond(std::abs(v - v_prev), l.acceleration * dt);
  limit(s, t_s, dof, LimitKind::Acceleration, a_binds && !s.recovering, (v - v_prev) / dt, l.acceleration);
  if (a_binds) v = v_prev + std::copysign(l.acceleration * dt, v - v_prev);
  double q = s.previous_position_rad[i] + v * dt;
  const bool p_binds = outside(q, l);
  limit(s, t_s, dof, LimitKind::Position, p_binds, q, q < l.lower ? l.lower : l.upper);
  if (p_binds) {
    q = std::clamp(q, l.lower, l.upper);
    v = 0.0;
  }
  const bool t_binds = l.effort > 0 && beyond(std::abs(tau), l.effort);
  limit(s, t_s, dof, LimitKind::Torque, t_binds, tau, l.effort);
  if (t_binds) tau = std::copysign(l.effort, tau);
  s.out.position_rad[i] = q;
  s.out.velocity_rad_s[i] = v;
  s.out.torque_Nm[i] = tau;
  s.previous_position_rad[i] = q;
  s.previous_velocity_rad_s[i] = v;
}

/// Torque mode: the torque limit, and no torque pushing a joint further past a position limit.
void filter_torque(SafetyData& s, double t_s, int dof, double tau, double q_measured, const JointLimit& l) {
  const auto i = static_cast<Eigen::Index>(dof);
  const bool t_binds = l.effort > 0 && beyond(std::abs(tau), l.effort);
  limit(s, t_s, dof, LimitKind::Torque, t_binds, tau, l.effort);
  if (t_binds) tau = std::copysign(l.effort, tau);
  const bool outward = outside(q_measured, l) && ((q_measured > l.upper && tau > 0) || (q_measured < l.lower && tau < 0));
  limit(s, t_s, dof, LimitKind::Position, outward, q_measured, q_measured > l.upper ? l.upper : l.lower);
  if (outward) tau = 0.0;
  s.out.position_rad[i] = q_measured;
  s.out.velocity_rad_s[i] = 0.0;
  s.out.torque_Nm[i] = tau;
  s.previous_position_rad[i] = q_measured;
  s.previous_velocity_rad_s[i] = 0.0;
}

}  // namespace

void init_safety(const Model& model, const DriverInfo& info, const SafetyConfig& config, double dt_s, SafetyData& s) {
  s.config = config;
  s.limits = joint_limits_from_model(model, config);
  if (s.limits.size() != info.joint_names.size())
    throw std::invalid_argument("safety: the driver has " + std::to_string(info.joint_names.size()) +
                                " joints, the model " + std::to_string(s.limits.size()));
  s.dt_s = dt_s;
  s.state = SafetyState::Unconfigured;
  s.fault = SafetyFault::None;
  s.activation_requested = false;
  s.bad_cycles = 0;
  s.last_sequence = 0;
  s.binding.assign(s.limits.size(), 0);
  s.pending_hits.assign(s.limits.size(), {});
  s.report_period_start_s = 0.0;
  s.recover_requested = false;
  s.recovering = false;
  resize_driver_command(info, s.out);
  resize_driver_command(info, s.hold);
  std::fill(s.out.mode.begin(), s.out.mode.end(), config.mode);
  const auto n = static_cast<Eigen::Index>(s.limits.size());
  s.previous_position_rad.setZero(n);
  s.previous_velocity_rad_s.setZero(n);
  s.filtered_position_rad.setZero(n);
  s.notice_count = 0;
  s.last_error.reserve(256);
}

bool safety_configure(Driver& driver, double t_s, SafetyData& s) {
  if (s.state != SafetyState::Unconfigured) return s.state != SafetyState::Fault;
  if (driver.configure() != DriverResult::Ok) {
    s.last_error = driver.last_error();
    return false;
  }
  set_state(s, t_s, SafetyState::Inactive, SafetyFault::None);
  return true;
}

bool safety_activate(Driver& driver, double now_s, double t_s, const DriverState& measured, SafetyData& s) {
  if (s.state != SafetyState::Inactive) return s.state == SafetyState::Active;
  // The first command is the measured state: the robot does not move when commands go live.
  s.out.position_rad = measured.joint_position_rad;
  s.out.velocity_rad_s.setZero();
  s.out.torque_Nm.setZero();
  std::fill(s.out.mode.begin(), s.out.mode.end(), s.config.mode);
  s.previous_position_rad = measured.joint_position_rad;
  s.previous_velocity_rad_s.setZero();
  s.filtered_position_rad = measured.joint_position_rad;
  std::fill(s.binding.begin(), s.binding.end(), 0);
  s.bad_cycles = 0;
  s.activation_requested = false;
  s.recovering = s.recover_requested;
  s.recover_requested = false;
  if (driver.activate() != DriverResult::Ok) {
    s.last_error = driver.last_error();
    safety_trip(driver, t_s, SafetyFault::ActivateError, measured, s);
    return false;
  }
  s.out.sequence++;
  s.out.stamp_s = now_s;
  if (driver.write(now_s, s.out) != DriverResult::Ok) {
    s.last_error = driver.last_error();
    safety_trip(driver, t_s, SafetyFault::WriteError, measured, s);
    return false;
  }
  set_state(s, t_s, SafetyState::Active, SafetyFault::None);
  return true;
}

void safety_trip(Driver& driver, double t_s, SafetyFault why, const DriverState& measured, SafetyData& s) {
  if (s.state == SafetyState::Fault || s.state == SafetyState::Unconfigured) return;
  // Safe stop: hold where the robot is, zero velocity, keep the last feed-forward (gravity).
  const bool known = has_state(measured) && measured.joint_position_rad.allFinite();
  s.hold.position_rad = known ? measured.joint_position_rad : s.out.position_rad;
  s.hold.velocity_rad_s.setZero();
  if (s.out.torque_Nm.allFinite() && s.config.mode != CommandMode::Torque) s.hold.torque_Nm = s.out.torque_Nm;
  else s.hold.torque_Nm.setZero();
  std::fill(s.hold.mode.begin(), s.hold.mode.end(), CommandMode::Position);
  ++s.trips;
  s.activation_requested = false;
  if (why == SafetyFault::StaleState || why == SafetyFault::MissedCycles) {
    SafetyNotice n;
    n.type = SafetyNotice::Type::WatchdogTrip;
    n.t_s = t_s;
    n.fault = why;
    n.value = s.bad_cycles;
    n.limit = s.state_age_s;
    notify(s, n);
  } else if (why == SafetyFault::EStop) {
    SafetyNotice n;
    n.type = SafetyNotice::Type::EStop;
    n.t_s = t_s;
    n.fault = why;
    notify(s, n);
  }
  set_state(s, t_s, SafetyState::Fault, why);
  if (driver.on_error() != DriverResult::Ok && s.last_error.empty()) s.last_error = driver.last_error();
}

void safety_estop(Driver& driver, double t_s, const DriverState& measured, SafetyData& s) {
  safety_trip(driver, t_s, SafetyFault::EStop, measured, s);
}

void safety_rearm(Driver& driver, double now_s, const DriverState& measured, SafetyData& s) {
  if (s.state == SafetyState::Fault) {
    s.hold.position_rad = measured.joint_position_rad;
    s.hold.velocity_rad_s.setZero();
    return;
  }
  if (s.state != SafetyState::Active) return;
  s.out.position_rad = measured.joint_position_rad;
  s.out.velocity_rad_s.setZero();
  s.out.torque_Nm.setZero();
  s.previous_position_rad = measured.joint_position_rad;
  s.previous_velocity_rad_s.setZero();
  s.filtered_position_rad = measured.joint_position_rad;
  std::fill(s.binding.begin(), s.binding.end(), 0);
  s.bad_cycles = 0;
  s.out.sequence++;
  s.out.stamp_s = now_s;
  driver.write(now_s, s.out);
}

bool safety_recover(Driver& driver, double t_s, SafetyData& s) {
  if (s.state != SafetyState::Fault) return false;
  driver.deactivate();
  s.bad_cycles = 0;
  set_state(s, t_s, SafetyState::Inactive, SafetyFault::None);
  s.activation_requested = true;
  s.recover_requested = true;
  return true;
}

void flush_limit_reports(double t_s, SafetyData& s) {
  if (t_s < s.report_period_start_s + s.config.limit_report_period_s) return;
  for (std::size_t dof = 0; dof < s.pending_hits.size(); ++dof) {
    for (std::size_t k = 0; k < kLimitKindCount; ++k) {
      PendingLimitHits& p = s.pending_hits[dof][k];
      if (p.count > 0) {
        SafetyNotice n;
        n.type = SafetyNotice::Type::LimitHit;
        n.t_s = t_s;
        n.dof = static_cast<int>(dof);
        n.kind = static_cast<LimitKind>(k);
        n.value = p.value;
        n.limit = p.limit;
        n.count = p.count;
        notify(s, n);
      }
      p = PendingLimitHits{};
    }
  }
  s.report_period_start_s = t_s;
}

void safety_read(Driver& driver, double now_s, double t_s, std::int64_t missed_deadlines_in_row, DriverState& st,
                 SafetyData& s) {
  if (s.state == SafetyState::Unconfigured) return;
  if (driver.read(now_s, st) != DriverResult::Ok) {
    s.last_error = driver.last_error();
    safety_trip(driver, t_s, SafetyFault::ReadError, st, s);
    return;
  }
  const bool fresh = st.sequence != s.last_sequence;
  s.fresh = fresh;
  s.last_sequence = st.sequence;
  s.state_age_s = has_state(st) ? now_s - st.received_s : 0.0;
  if (s.state != SafetyState::Active) return;
  const bool late = s.config.count_missed_deadlines && missed_deadlines_in_row > 0;
  s.bad_cycles = (!fresh || late) ? s.bad_cycles + 1 : 0;
  // A stalled loop is as stale as a silent robot (the watchdog's "stale" covers both): the robot
  // ran on an old command that long.
  const double command_gap_s = s.out.sequence > 0 ? now_s - s.out.stamp_s : 0.0;
  if ((has_state(st) && s.state_age_s > s.config.max_state_age_s) || command_gap_s > s.config.max_state_age_s)
    safety_trip(driver, t_s, SafetyFault::StaleState, st, s);
  else if (s.bad_cycles >= s.config.watchdog_cycles) safety_trip(driver, t_s, SafetyFault::MissedCycles, st, s);
}

void safety_write(Driver& driver, double now_s, double t_s, const DriverCommand& desired, const DriverState& measured,
                  SafetyData& s) {
  switch (s.state) {
    case SafetyState::Unconfigured: return;
    case SafetyState::Inactive:
      // Commands go live once the robot reports a fresh state (the first command is that state).
      if (s.activation_requested && s.fresh && has_state(measured) && s.state_age_s <= s.config.max_state_age_s)
        safety_activate(driver, now_s, t_s, measured, s);
      return;
    case SafetyState::Fault:
      s.hold.sequence = ++s.out.sequence;
      s.hold.stamp_s = now_s;
      driver.write(now_s, s.hold);  // best effort: the link may be what failed
      return;
    case SafetyState::Active: break;
  }
  flush_limit_reports(t_s, s);
  bool recovered = s.recovering;
  for (int dof = 0; dof < static_cast<int>(s.limits.size()); ++dof) {
    const auto i = static_cast<Eigen::Index>(dof);
    const double q = desired.position_rad[i], v = desired.velocity_rad_s[i], tau = desired.torque_Nm[i];
    if (!std::isfinite(q) || !std::isfinite(v) || !std::isfinite(tau)) {
      safety_trip(driver, t_s, SafetyFault::NonFinite, measured, s);
      safety_write(driver, now_s, t_s, desired, measured, s);  // the hold, this tick
      return;
    }
    const JointLimit& l = s.limits[static_cast<std::size_t>(dof)];
    switch (s.config.mode) {
      case CommandMode::Position: filter_position(s, t_s, dof, q, v, tau, l); break;
      case CommandMode::Velocity: filter_velocity(s, t_s, dof, v, tau, l); break;
      case CommandMode::Torque: filter_torque(s, t_s, dof, tau, measured.joint_position_rad[i], l); break;
    }
    // Back at the command: the full limits take the last step (velocity mode: the velocity as asked).
    if (s.config.mode == CommandMode::Position && !recovered_position(s, dof, l)) recovered = false;
    if (s.config.mode == CommandMode::Velocity && std::abs(s.out.velocity_rad_s[i] - v) > 1e-9) recovered = false;
  }
  if (recovered) s.recovering = false;
  s.out.sequence++;
  s.out.stamp_s = now_s;
  if (driver.write(now_s, s.out) != DriverResult::Ok) {
    s.last_error = driver.last_error();
    safety_trip(driver, t_s, SafetyFault::WriteError, measured, s);
  }
}

}  // namespace graspd::engine
