// Commands a client sends to a running session, as plain data (trivially copyable, fixed size),
// so that the lock-free mailbox between the network threads and the loop thread holds PODs.
// `validate_command` runs on the network side; `apply_command` runs on the loop thread.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "engine/loop/session.hpp"

namespace graspd::engine {

enum class CommandType : std::uint8_t {
  Pause,
  Resume,
  Step,        ///< pause (if running) and run `steps` ticks
  Reset,       ///< back to the setup; optional new scenario and parameters
  SetParams,   ///< change parameters of the running session
  DragStart,   ///< grab the object at `point_world_m`, pull it towards `target_world_m`
  DragMove,    ///< move the drag target to `target_world_m`
  DragEnd,
  Disturb,     ///< an impulse (N s) or a force (N) for `duration_s` at `point_world_m`
  MoveObject,  ///< kinematic move of the object to `position_m` (and `rpy_rad` when `has_rotation`)
  TimeScale,   ///< slow motion: `time_scale` in [kMinTimeScale, kMaxTimeScale]
  EStop,       ///< emergency stop: the safety layer holds the robot and goes to FAULT
  Recover,     ///< after a FAULT: INACTIVE, then ACTIVE at the next fresh state
};
inline constexpr int kCommandTypeCount = 13;

/// The op name of a command type ("pause", "drag_start", ...).
const char* command_name(CommandType type);
/// The command type of an op name, or nullopt.
std::optional<CommandType> command_type_from_name(std::string_view name);

inline constexpr std::size_t kParamKeyChars = 48;      ///< including the terminating NUL
inline constexpr std::size_t kMaxParamAssignments = 16;
inline constexpr std::size_t kScenarioChars = 32;
inline constexpr std::int64_t kMaxStepsPerCommand = 60000;  ///< one minute of ticks
inline constexpr double kMinTimeScale = 0.01;
inline constexpr double kMaxTimeScale = 1.0;
inline constexpr double kMaxDisturbDuration_s = 10.0;
inline constexpr double kMaxImpulse_Ns = 5.0;
inline constexpr double kMaxForce_N = 50.0;
inline constexpr double kMaxWorkspace_m = 5.0;  ///< every point and target within |x| <= 5 m of the world origin

struct ParamAssignment {
  std::array<char, kParamKeyChars> key{};  ///< NUL-terminated
  double value = 0.0;
};

struct Command {
  CommandType type = CommandType::Pause;
  std::int64_t steps = 1;                      ///< Step
  std::array<char, kScenarioChars> scenario{};  ///< Reset: empty keeps the current scenario
  std::uint32_t param_count = 0;                ///< Reset, SetParams
  std::array<ParamAssignment, kMaxParamAssignments> params{};
  std::array<double, 3> point_world_m{};   ///< DragStart, Disturb (m, world)
  std::array<double, 3> target_world_m{};  ///< DragStart, DragMove (m, world)
  bool impulse = true;                     ///< Disturb: impulse (N s) or force (N)
  std::array<double, 3> vector{};          ///< Disturb: N s or N, world
  double duration_s = 0.0;                 ///< Disturb (force)
  std::array<double, 3> position_m{};      ///< MoveObject (m, world)
  std::array<double, 3> rpy_rad{};         ///< MoveObject
  bool has_rotation = false;               ///< MoveObject
  double time_scale = 1.0;                 ///< TimeScale
};

/// Copies `text` into a fixed buffer; false when it does not fit (with its NUL).
template <std::size_t N>
bool copy_fixed(std::array<char, N>& out, std::string_view text) {
  if (text.size() + 1 > N) return false;
  out.fill('\0');
  for (std::size_t i = 0; i < text.size(); ++i) out[i] = text[i];
  return true;
}
template <std::size_t N>
std::string_view fixed_view(const std::array<char, N>& buf) {
  std::size_t n = 0;
  while (n < N && buf[n] != '\0') ++n;
  return {buf.data(), n};
}

/// Adds key=value to a SetParams or Reset command; false when the command is full or the key too long.
bool add_param(Command& command, std::string_view key, double value);

/// Checks a command against the model alone (no session state): finite numbers, ranges, known
/// parameter keys and scenarios. The message names the field and the problem; nullopt when valid.
/// Safe to call from any thread.
std::optional<std::string> validate_command(const Model& model, const Command& command);

/// What a session's driver refuses: on a robot (`hardware`) pause, step, time scaling, moving
/// the object, drag and disturbances (they exist only in a simulation); without physics (no
/// driver) e-stop and recover. The message names the command and why; nullopt when allowed.
std::optional<std::string> validate_for_driver(const Command& command, bool physical, bool hardware);

/// The same checks; `data` is not read beyond what is immutable while the loop runs (see the
/// note in the report: network threads call the model-only overload).
std::optional<std::string> validate_command(const Model& model, const SessionData& data, const Command& command);

/// Carries out a valid command on the loop thread: sets the drag, disturbances, run control or
/// parameters and logs an event. A Reset to a new scenario builds the setup anew (allocates; rare).
void apply_command(const Model& model, SessionData& data, const Command& command);

}  // namespace graspd::engine
