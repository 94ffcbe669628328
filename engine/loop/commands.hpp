// Commands a client sends to a running session: one plain struct per operation, together a
// std::variant. Every struct is trivially copyable and of fixed size, so the lock-free mailbox
// between the network threads and the loop thread holds the variant as it is.
//
// Each struct lists its fields (name, member, rule) in `fields()`: the JSON reader, the writer,
// the JSON Schema (GET /api/v1/schema/commands, checked against api/asyncapi.yaml by a test) and
// the refusal of unknown fields all come from that one list. `parse_command` is the one
// parse-and-validate function of REST and the WebSocket; `apply_command` runs on the loop thread.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <variant>

#include "engine/loop/session.hpp"
#include "engine/model/params.hpp"

namespace graspd::engine {

inline constexpr std::size_t kMaxParamAssignments = 16;
inline constexpr std::size_t kScenarioChars = 32;          ///< including the terminating NUL
inline constexpr std::size_t kObjectNameChars = 64;        ///< including the terminating NUL
inline constexpr std::int64_t kMaxStepsPerCommand = 60000;  ///< one minute of ticks
inline constexpr double kMinTimeScale = 0.01;
inline constexpr double kMaxTimeScale = 1.0;
inline constexpr double kMaxDisturbDuration_s = 10.0;
inline constexpr double kMaxImpulse_Ns = 5.0;
inline constexpr double kMaxForce_N = 50.0;
inline constexpr double kMaxWorkspace_m = 5.0;  ///< every point and target within |x| <= 5 m of the world origin
inline constexpr double kMaxRotation_rad = 100.0;

/// A NUL-terminated string in a fixed buffer (trivially copyable).
template <std::size_t N>
struct FixedString {
  std::array<char, N> chars{};
  /// Copies `text`; false when it does not fit (with its NUL).
  bool assign(std::string_view text) {
    if (text.size() + 1 > N) return false;
    chars.fill('\0');
    for (std::size_t i = 0; i < text.size(); ++i) chars[i] = text[i];
    return true;
  }
  std::string_view view() const {
    std::size_t n = 0;
    while (n < N && chars[n] != '\0') ++n;
    return {chars.data(), n};
  }
  static constexpr std::size_t capacity() { return N - 1; }
};

/// Three numbers: a point (m), a vector (N, N s) or roll-pitch-yaw angles (rad), world frame.
using Vec3Values = std::array<double, 3>;

struct ParamAssignment {
  ParamId id{};
  double value = 0.0;
};

/// Up to kMaxParamAssignments resolved key=value pairs, in the order given.
struct ParamList {
  std::uint32_t count = 0;
  std::array<ParamAssignment, kMaxParamAssignments> items{};
  /// False when full.
  bool add(ParamId id, double value) {
    if (count >= kMaxParamAssignments) return false;
    items[count++] = {id, value};
    return true;
  }
  const ParamAssignment* begin() const { return items.data(); }
  const ParamAssignment* end() const { return items.data() + count; }
};

enum class DisturbKind : std::uint8_t { Impulse, Force };

/// How a field is read and checked. The JSON type follows from the member's C++ type:
/// std::int64_t -> integer, double -> number, Vec3Values -> array of 3 numbers, FixedString ->
/// string, DisturbKind -> "impulse" | "force", ParamList -> object of key: number; std::optional
/// makes a field optional (else `required` says whether it must be given).
struct FieldRule {
  bool required = false;
  double min = -std::numeric_limits<double>::infinity();  ///< numbers; not used for vectors
  double max = std::numeric_limits<double>::infinity();   ///< numbers: the largest value; vectors: the largest magnitude
  bool exclusive_min = false;
  const char* unit = "";
  const char* help = "";
};

template <class S, class T>
struct Field {
  const char* name;
  T S::*member;
  FieldRule rule;
};
template <class S, class T>
constexpr Field<S, T> field(const char* name, T S::*member, FieldRule rule = {}) {
  return {name, member, rule};
}

using ObjectName = FixedString<kObjectNameChars>;
using ScenarioName = FixedString<kScenarioChars>;

namespace cmd {

struct Pause {
  static constexpr const char* kOp = "pause";
  static constexpr auto fields() { return std::tuple{}; }
};
struct Resume {
  static constexpr const char* kOp = "resume";
  static constexpr auto fields() { return std::tuple{}; }
};
/// Pause (if running) and run `n` ticks.
struct Step {
  static constexpr const char* kOp = "step";
  std::int64_t n = 1;
  static constexpr auto fields() {
    return std::tuple{field("n", &Step::n, {.min = 1, .max = static_cast<double>(kMaxStepsPerCommand), .help = "ticks to run"})};
  }
};
/// Back to the setup; optionally another scenario and parameters (a new setup).
struct Reset {
  static constexpr const char* kOp = "reset";
  std::optional<ScenarioName> scenario;
  ParamList params;
  static constexpr auto fields() {
    return std::tuple{field("scenario", &Reset::scenario, {.help = "GET /api/v1/scenarios lists them"}),
                      field("params", &Reset::params)};
  }
};
/// Changes parameters of the running session.
struct SetParams {
  static constexpr const char* kOp = "set_params";
  ParamList params;
  static constexpr auto fields() { return std::tuple{field("params", &SetParams::params, {.required = true})}; }
};
/// Grabs the object at `point_world_m` and pulls it towards `target_world_m` (default: the grab point).
struct DragStart {
  static constexpr const char* kOp = "drag_start";
  std::optional<ObjectName> object;
  Vec3Values point_world_m{};
  std::optional<Vec3Values> target_world_m;
  static constexpr auto fields() {
    return std::tuple{field("object", &DragStart::object, {.help = "must be the session's object"}),
                      field("point_world_m", &DragStart::point_world_m,
                            {.required = true, .max = kMaxWorkspace_m, .unit = "m", .help = "grab point, world"}),
                      field("target_world_m", &DragStart::target_world_m,
                            {.max = kMaxWorkspace_m, .unit = "m", .help = "spring target, world; default the grab point"})};
  }
};
struct DragMove {
  static constexpr const char* kOp = "drag_move";
  Vec3Values target_world_m{};
  static constexpr auto fields() {
    return std::tuple{field("target_world_m", &DragMove::target_world_m, {.required = true, .max = kMaxWorkspace_m, .unit = "m"})};
  }
};
struct DragEnd {
  static constexpr const char* kOp = "drag_end";
  static constexpr auto fields() { return std::tuple{}; }
};
/// An impulse (N s, |v| <= kMaxImpulse_Ns) or a force (N, for `duration_s`) at `point_world_m`.
struct Disturb {
  static constexpr const char* kOp = "disturb";
  std::optional<ObjectName> object;
  DisturbKind kind = DisturbKind::Impulse;
  Vec3Values vector{};
  Vec3Values point_world_m{};
  std::optional<double> duration_s;
  static constexpr auto fields() {
    return std::tuple{field("object", &Disturb::object, {.help = "must be the session's object"}),
                      field("kind", &Disturb::kind, {.required = true}),
                      field("vector", &Disturb::vector,
                            {.required = true, .max = kMaxForce_N, .unit = "N s or N",
                             .help = "impulse: N s, |v| <= 5; force: N, |v| <= 50; world"}),
                      field("point_world_m", &Disturb::point_world_m, {.required = true, .max = kMaxWorkspace_m, .unit = "m"}),
                      field("duration_s", &Disturb::duration_s,
                            {.min = 0, .max = kMaxDisturbDuration_s, .exclusive_min = true, .unit = "s", .help = "required for a force"})};
  }
};
/// Moves the object (kinematic) to `position_m`, and to `rpy_rad` when given.
struct MoveObject {
  static constexpr const char* kOp = "move_object";
  std::optional<ObjectName> object;
  Vec3Values position_m{};
  std::optional<Vec3Values> rpy_rad;
  static constexpr auto fields() {
    return std::tuple{field("object", &MoveObject::object, {.help = "must be the session's object"}),
                      field("position_m", &MoveObject::position_m, {.required = true, .max = kMaxWorkspace_m, .unit = "m"}),
                      field("rpy_rad", &MoveObject::rpy_rad, {.max = kMaxRotation_rad, .unit = "rad"})};
  }
};
/// Slow motion.
struct TimeScale {
  static constexpr const char* kOp = "time_scale";
  double scale = 1.0;
  static constexpr auto fields() {
    return std::tuple{field("scale", &TimeScale::scale, {.required = true, .min = kMinTimeScale, .max = kMaxTimeScale})};
  }
};
/// Emergency stop: the safety layer holds the robot and goes to FAULT.
struct EStop {
  static constexpr const char* kOp = "estop";
  static constexpr auto fields() { return std::tuple{}; }
};
/// After a FAULT: INACTIVE, then ACTIVE at the next fresh state.
struct Recover {
  static constexpr const char* kOp = "recover";
  static constexpr auto fields() { return std::tuple{}; }
};

}  // namespace cmd

using Command = std::variant<cmd::Pause, cmd::Resume, cmd::Step, cmd::Reset, cmd::SetParams, cmd::DragStart,
                             cmd::DragMove, cmd::DragEnd, cmd::Disturb, cmd::MoveObject, cmd::TimeScale, cmd::EStop,
                             cmd::Recover>;
static_assert(std::is_trivially_copyable_v<Command>, "the mailbox holds plain data");

/// The op name of a command ("pause", "drag_start", ...).
const char* command_name(const Command& command);
/// True when `op` names a command.
bool is_command_op(std::string_view op);
/// Every command op, in the variant's order.
std::span<const char* const> command_ops();

/// Why a command is refused: a stable code (bad_request, unknown_op, unknown_field, unknown_param,
/// unknown_object, out_of_range, refused) and a message that names the field and the problem.
struct CommandProblem {
  std::string code;
  std::string message;
};
/// Thrown by the from_json functions.
struct CommandError : std::invalid_argument {
  CommandError(std::string code_, const std::string& message) : std::invalid_argument(message), code(std::move(code_)) {}
  std::string code;
};

/// What the checks that need more than the message know: the session.
struct CommandContext {
  const Model* model = nullptr;  ///< for the message about an object that is not the session's
  std::string object_name;       ///< the session's object
  bool physical = false;         ///< the session has a driver (ODE or a robot)
  bool hardware = false;         ///< on a robot's driver
  /// A Reset's scenario: why it is refused (unknown_scenario, or conflict when its physics is not
  /// the session's); nullopt when fine. Empty function: any name.
  std::function<std::optional<CommandProblem>(std::string_view scenario)> check_scenario;
};

/// Parses and validates one command message ({"op": ..., "id": ..., fields}) for a session: the
/// envelope (op a string, id a string or an integer), the op's fields (unknown ones, types,
/// finite numbers, ranges, parameter keys and values), the cross-field rules, the session's
/// object and scenario, and what the session's driver refuses (code "refused"). The one rule of
/// REST and the WebSocket. Safe to call from any thread.
std::variant<Command, CommandProblem> parse_command(const nlohmann::json& message, const CommandContext& context);

/// Reads an object of key: number into `params` with the checks of a command's "params" (every key
/// known, every value a finite number within the key's range), but without the per-command key
/// limit (POST /sessions). The problem names "<field>.<key>"; nullopt when all were set.
std::optional<CommandProblem> params_from_json(const nlohmann::json& object, const std::string& field, Params& params);

/// Why the envelope's "id" is not acceptable (a string or an integer); nullopt when absent or fine.
std::optional<CommandProblem> envelope_id_problem(const nlohmann::json& message);

/// What a session's driver refuses: on a robot (`hardware`) pause, step, time scaling, moving
/// the object, drag and disturbances (they exist only in a simulation); without physics (no
/// driver) e-stop and recover. The message names the command and why; nullopt when allowed.
std::optional<std::string> validate_for_driver(const Command& command, bool physical, bool hardware);

/// The command as JSON ({"op": ..., fields}), the form parse_command reads.
nlohmann::json command_to_json(const Command& command);

/// JSON Schema (draft 2020-12) of every command, generated from the structs' fields: an array of
/// one object schema per op, {"op": {"const": ...}} first.
nlohmann::json command_schemas();

/// Carries out a valid command on the loop thread: sets the drag, disturbances, run control or
/// parameters (each change applied by the part that owns it; params_version counts them) and logs
/// an event. A Reset to a new scenario or with parameters builds the setup anew through
/// `setup.remake` (allocates; rare).
void apply_command(const Model& model, SessionData& data, const Command& command);

}  // namespace graspd::engine
