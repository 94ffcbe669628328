// The safety layer between the planner and every driver (simulation or robot). It owns the
// driver's life-cycle state (UNCONFIGURED, INACTIVE, ACTIVE, FAULT) and, every tick:
//   read:  the driver's state; a watchdog trips on a stale state (older than max_state_age_s)
//          or `watchdog_cycles` cycles in a row without a fresh state (or, for robots, with a
//          missed loop deadline) -> safe stop and FAULT.
//   write: ACTIVE: the planner's command, low-pass filtered, rate (velocity) and acceleration
//          limited, clamped to the joint position and torque limits of the model; the first
//          command after activation is the measured state. FAULT: the safe stop (hold the
//          position measured at the trip, zero velocity). INACTIVE: nothing (commands are off).
// An e-stop trips at once; recovery goes FAULT -> INACTIVE, then ACTIVE at the next fresh state.
// Every state change and trip is a notice the loop turns into an event; limit hits are
// aggregated: the first time a dof's limit binds in a report period (limit_report_period_s) is a
// notice at once, the further times of that period one notice with their count at its end.
// After a recovery the robot goes back to the planner's command at recover_velocity_scale of its
// velocity limits (ramped in), and the ordinary limits apply once it is there. Allocation-free
// after init_safety.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "engine/driver/driver.hpp"
#include "engine/model/model.hpp"

namespace graspd::engine {

enum class SafetyState : std::uint8_t { Unconfigured = 0, Inactive = 1, Active = 2, Fault = 3 };
const char* safety_state_name(SafetyState state);  ///< "UNCONFIGURED", "INACTIVE", "ACTIVE", "FAULT"

/// Why the layer is in FAULT.
enum class SafetyFault : std::uint8_t {
  None = 0,
  EStop = 1,         ///< the emergency-stop command
  StaleState = 2,    ///< the latest state is older than max_state_age_s
  MissedCycles = 3,  ///< watchdog_cycles cycles in a row without a fresh state (or with missed deadlines)
  ReadError = 4,     ///< the driver's read failed
  WriteError = 5,    ///< the driver's write failed
  ActivateError = 6, ///< the driver's activate failed
  NonFinite = 7,     ///< the planner's command had a NaN or infinity
};
const char* safety_fault_name(SafetyFault fault);  ///< "estop", "stale_state", ...

enum class LimitKind : std::uint8_t { Position = 0, Velocity = 1, Acceleration = 2, Torque = 3 };
inline constexpr int kLimitKindCount = 4;
const char* limit_kind_name(LimitKind kind);  ///< "position", "velocity", "acceleration", "torque"

/// The configuration (the "safety" object of a driver configuration; every key optional).
struct SafetyConfig {
  int watchdog_cycles = 20;          ///< bad cycles in a row that trip the watchdog
  double max_state_age_s = 0.05;     ///< a state older than this (host clock) is stale
  bool count_missed_deadlines = true;  ///< a missed loop deadline is a bad cycle (robots; the simulation waits)
  double velocity_scale = 1.0;       ///< share of the URDF velocity limit, (0, 1]
  double acceleration_limit_scale = 0.0;  ///< acceleration limit = this x velocity limit (1/s); 0: off
  double torque_scale = 1.0;         ///< share of the URDF effort limit, (0, 1]
  double position_margin_rad = 0.0;  ///< kept off the URDF position limits (rad or m)
  double lowpass_cutoff_hz = 0.0;    ///< first-order low pass on position targets; 0: off
  CommandMode mode = CommandMode::Position;  ///< how every joint is commanded
  double limit_report_period_s = 1.0;  ///< limit hits of one dof and kind: one notice per period, with a count
  double recover_velocity_scale = 0.25;  ///< share of the velocity limits on the way back after a recovery, (0, 1]
};

/// Parses the "safety" object of a driver configuration (a JSON object text; no "safety" key:
/// the defaults `base`). Unknown keys, wrong types and out-of-range values throw
/// std::invalid_argument naming the key and the range.
SafetyConfig safety_config_from_json(const std::string& driver_config_json, const SafetyConfig& base = {});

/// One joint's limits (rad, rad/s, rad/s^2, N m; m and N for prismatic joints).
struct JointLimit {
  double lower = 0.0, upper = 0.0;
  double velocity = 0.0;      ///< <= 0: unlimited
  double acceleration = 0.0;  ///< <= 0: unlimited
  double effort = 0.0;        ///< <= 0: unlimited
};

/// Something the loop reports as an event.
struct SafetyNotice {
  enum class Type : std::uint8_t { StateChanged, LimitHit, WatchdogTrip, EStop };
  Type type = Type::StateChanged;
  double t_s = 0.0;
  SafetyState state = SafetyState::Unconfigured;  ///< StateChanged: the new state
  SafetyFault fault = SafetyFault::None;          ///< StateChanged to FAULT, WatchdogTrip: why
  int dof = -1;                                   ///< LimitHit
  LimitKind kind = LimitKind::Position;           ///< LimitHit
  double value = 0.0;   ///< LimitHit: the requested value (the farthest of the period); WatchdogTrip: bad cycles in a row
  double limit = 0.0;   ///< LimitHit: the limit; WatchdogTrip: the state's age (s)
  std::int64_t count = 1;  ///< LimitHit: times the limit started to bind (1 for the period's first notice)
};
inline constexpr std::size_t kMaxSafetyNotices = 128;

/// Limit hits of one dof and kind not yet reported in the current report period.
struct PendingLimitHits {
  std::int64_t count = 0;   ///< binding starts after the period's first notice
  double value = 0.0;       ///< the farthest requested value among them
  double limit = 0.0;
  bool reported = false;    ///< the period's first notice went out
};

struct SafetyData {
  SafetyConfig config;
  std::vector<JointLimit> limits;  ///< one per dof
  double dt_s = 0.001;
  SafetyState state = SafetyState::Unconfigured;
  SafetyFault fault = SafetyFault::None;
  bool activation_requested = false;  ///< INACTIVE: activate at the next fresh state
  int bad_cycles = 0;                 ///< in a row
  std::uint64_t last_sequence = 0;
  bool fresh = false;                 ///< the last read brought a new state
  double state_age_s = 0.0;           ///< of the latest state, at the last read
  std::int64_t trips = 0;             ///< watchdog trips, errors and e-stops since init
  std::array<std::int64_t, kLimitKindCount> limit_hits{};  ///< joint-ticks where a limit bound, by kind
  std::vector<std::uint8_t> binding;  ///< per dof: bit k set while LimitKind k binds
  std::vector<std::array<PendingLimitHits, kLimitKindCount>> pending_hits;  ///< per dof and kind
  double report_period_start_s = 0.0;  ///< session time the current limit report period began
  bool recover_requested = false;      ///< the next activation follows a recovery
  bool recovering = false;             ///< on the way back to the command after a recovery
  DriverCommand out;                  ///< the last command written (or to be written)
  DriverCommand hold;                 ///< the safe stop
  Eigen::VectorXd previous_position_rad, previous_velocity_rad_s, filtered_position_rad;
  std::array<SafetyNotice, kMaxSafetyNotices> notices{};
  std::size_t notice_count = 0;
  std::int64_t notices_dropped = 0;
  std::string last_error;  ///< the driver's message at the last driver failure (set off the hot path)
};

/// Limits per dof from the model's URDF limits and the configuration.
std::vector<JointLimit> joint_limits_from_model(const Model& model, const SafetyConfig& config);

/// Sizes everything for `info`; state UNCONFIGURED.
void init_safety(const Model& model, const DriverInfo& info, const SafetyConfig& config, double dt_s, SafetyData& s);

/// UNCONFIGURED -> INACTIVE through driver.configure(); false (and the driver's message in
/// s.last_error) when it fails.
bool safety_configure(Driver& driver, double t_s, SafetyData& s);

/// INACTIVE -> ACTIVE with `measured` as the first command (driver.activate, then a write of it).
/// False (FAULT, ActivateError or WriteError) when the driver fails.
bool safety_activate(Driver& driver, double now_s, double t_s, const DriverState& measured, SafetyData& s);

/// Reads the driver into `state` and runs the watchdog. `now_s` is the driver clock (host
/// steady clock; the simulation's time for the simulation), `t_s` the session time (notices).
void safety_read(Driver& driver, double now_s, double t_s, std::int64_t missed_deadlines_in_row, DriverState& state,
                 SafetyData& s);

/// Writes this tick's command: see the header comment. `desired` has the planner's targets.
void safety_write(Driver& driver, double now_s, double t_s, const DriverCommand& desired, const DriverState& measured,
                  SafetyData& s);

/// Safe stop and FAULT (no-op when already in FAULT or UNCONFIGURED): hold `measured`'s
/// positions (the last command's when there is no state), zero velocity; calls driver.on_error().
void safety_trip(Driver& driver, double t_s, SafetyFault why, const DriverState& measured, SafetyData& s);

/// The emergency stop: safety_trip with EStop, from any state but UNCONFIGURED.
void safety_estop(Driver& driver, double t_s, const DriverState& measured, SafetyData& s);

/// The robot was placed at `measured` (a simulation reset): ACTIVE starts the rate limits from
/// there and writes it as the command; FAULT holds there. No state change, no notice.
void safety_rearm(Driver& driver, double now_s, const DriverState& measured, SafetyData& s);

/// Ends the limit report period when `t_s` is past it: one LimitHit notice per dof and kind
/// with the hits the period's first notice did not report. safety_write calls it every tick.
void flush_limit_reports(double t_s, SafetyData& s);

/// Copies the notices into `sink(const SafetyNotice&)` and forgets them.
template <class F>
void drain_safety_notices(SafetyData& s, F&& sink) {
  for (std::size_t i = 0; i < s.notice_count; ++i) sink(s.notices[i]);
  s.notice_count = 0;
}

/// FAULT -> INACTIVE (driver.deactivate), activation requested (ACTIVE at the next fresh state,
/// from which the robot returns to the planner's command at recover_velocity_scale of its velocity
/// limits). False when not in FAULT.
bool safety_recover(Driver& driver, double t_s, SafetyData& s);

}  // namespace graspd::engine
