// Commands: the one parse-and-validate rule of REST and the WebSocket (parse_command), the writer,
// the generated schema and the effect of each command on the loop thread (apply_command).
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "engine/loop/commands.hpp"
#include "engine/scenario/scenario.hpp"
#include "support/test_support.hpp"

namespace graspd::engine {
namespace {

using nlohmann::json;

const Model& model() {
  static const auto m = load_model(test::default_config());
  return *m;
}

CommandContext context(bool physical = false, bool hardware = false) {
  CommandContext c;
  c.model = &model();
  c.object_name = "sphere";
  c.physical = physical;
  c.hardware = hardware;
  c.check_scenario = [](std::string_view name) -> std::optional<CommandProblem> {
    if (name == "fig12" || name == "hold") return std::nullopt;
    return CommandProblem{"unknown_scenario", "unknown scenario '" + std::string(name) + "'"};
  };
  return c;
}

/// The refusal of `message`, or a failure when it was accepted.
CommandProblem refusal(const json& message, const CommandContext& ctx = context()) {
  auto r = parse_command(message, ctx);
  if (auto* p = std::get_if<CommandProblem>(&r)) return *p;
  ADD_FAILURE() << "accepted: " << message.dump();
  return {};
}

Command accepted(const json& message, const CommandContext& ctx = context()) {
  auto r = parse_command(message, ctx);
  if (auto* p = std::get_if<CommandProblem>(&r)) {
    ADD_FAILURE() << message.dump() << " refused: " << p->code << " " << p->message;
    return cmd::Pause{};
  }
  return std::get<Command>(r);
}

void expect_refused(const json& message, const std::string& code, const std::string& names) {
  const CommandProblem p = refusal(message);
  EXPECT_EQ(p.code, code) << message.dump() << ": " << p.message;
  EXPECT_NE(p.message.find(names), std::string::npos) << message.dump() << ": '" << p.message << "' does not name " << names;
}

TEST(Commands, AreFixedSizePlainData) {
  static_assert(std::is_trivially_copyable_v<Command>);
  EXPECT_LE(sizeof(Command), 320u) << "the mailbox holds 256 of them per session";
}

TEST(Commands, EveryOpRoundTripsThroughItsJson) {
  const std::vector<json> messages = {
      {{"op", "pause"}},
      {{"op", "resume"}},
      {{"op", "step"}, {"n", 25}},
      {{"op", "reset"}, {"scenario", "hold"}, {"params", {{"planner.gamma_c", 30.0}}}},
      {{"op", "set_params"}, {"params", {{"grip.force_N", 4.0}, {"world.friction", 0.5}}}},
      {{"op", "drag_start"}, {"object", "sphere"}, {"point_world_m", {0.5, 0.0, 0.7}}, {"target_world_m", {0.5, 0.1, 0.7}}},
      {{"op", "drag_move"}, {"target_world_m", {0.5, 0.2, 0.7}}},
      {{"op", "drag_end"}},
      {{"op", "disturb"}, {"kind", "force"}, {"vector", {1.0, 0.0, 0.0}}, {"point_world_m", {0.5, 0.0, 0.7}}, {"duration_s", 0.5}},
      {{"op", "disturb"}, {"kind", "impulse"}, {"vector", {0.0, 0.2, 0.0}}, {"point_world_m", {0.5, 0.0, 0.7}}},
      {{"op", "move_object"}, {"position_m", {0.5, 0.0, 0.7}}, {"rpy_rad", {0.0, 0.0, 1.0}}},
      {{"op", "time_scale"}, {"scale", 0.25}},
      {{"op", "estop"}},
      {{"op", "recover"}},
  };
  std::set<std::string> seen;
  for (const json& m : messages) {
    const Command c = accepted(m, context(true));
    EXPECT_EQ(command_to_json(c), m);
    seen.insert(command_name(c));
  }
  EXPECT_EQ(seen.size(), command_ops().size()) << "every op is covered";
}

TEST(Commands, AFieldTheStructDoesNotHaveIsRefusedForEveryOp) {
  for (const char* op : command_ops()) expect_refused({{"op", op}, {"colour", "red"}}, "unknown_field", "colour");
  // The envelope's id is allowed everywhere.
  for (const char* op : command_ops()) {
    const auto r = parse_command({{"op", op}, {"id", "x"}}, context(true));
    if (auto* p = std::get_if<CommandProblem>(&r)) {
      EXPECT_NE(p->code, "unknown_field") << op << ": " << p->message;
    }
  }
}

TEST(Commands, WrongTypesAreRefusedNamingTheField) {
  expect_refused({{"op", "step"}, {"n", "5"}}, "bad_request", "n");
  expect_refused({{"op", "step"}, {"n", 1.5}}, "bad_request", "n");
  expect_refused({{"op", "time_scale"}, {"scale", true}}, "bad_request", "scale");
  expect_refused({{"op", "drag_move"}, {"target_world_m", {1.0, 2.0}}}, "bad_request", "target_world_m");
  expect_refused({{"op", "drag_move"}, {"target_world_m", {1.0, "a", 2.0}}}, "bad_request", "target_world_m[1]");
  expect_refused({{"op", "disturb"}, {"kind", "shove"}, {"vector", {0, 0, 0}}, {"point_world_m", {0, 0, 0}}}, "bad_request", "kind");
  expect_refused({{"op", "reset"}, {"scenario", 5}}, "bad_request", "scenario");
  expect_refused({{"op", "set_params"}, {"params", {{"planner.gamma_c", "fast"}}}}, "bad_request", "params.planner.gamma_c");
  expect_refused({{"op", "set_params"}, {"params", json::array()}}, "bad_request", "params");
  expect_refused({{"op", 5}}, "bad_request", "op");
  expect_refused({{"id", 1}}, "bad_request", "op");
  expect_refused(json::array({1, 2}), "bad_request", "message");
  expect_refused({{"op", "juggle"}}, "unknown_op", "juggle");
}

TEST(Commands, TheIdIsAStringOrAnInteger) {
  expect_refused({{"op", "resume"}, {"id", {{"x", 1}}}}, "bad_request", "id");
  expect_refused({{"op", "resume"}, {"id", 1.5}}, "bad_request", "id");
  expect_refused({{"op", "resume"}, {"id", json::array()}}, "bad_request", "id");
  expect_refused({{"op", "resume"}, {"id", true}}, "bad_request", "id");
  accepted({{"op", "resume"}, {"id", "r1"}});
  accepted({{"op", "resume"}, {"id", -7}});
}

TEST(Commands, NonFiniteNumbersAreRefused) {
  const double nan = std::nan(""), inf = std::numeric_limits<double>::infinity();
  expect_refused({{"op", "time_scale"}, {"scale", nan}}, "bad_request", "scale");
  expect_refused({{"op", "drag_start"}, {"point_world_m", {0.0, nan, 0.0}}}, "bad_request", "point_world_m[1]");
  expect_refused({{"op", "move_object"}, {"position_m", {inf, 0.0, 0.0}}}, "bad_request", "position_m[0]");
  expect_refused({{"op", "set_params"}, {"params", {{"planner.gamma_c", inf}}}}, "bad_request", "params.planner.gamma_c");
}

TEST(Commands, OutOfRangeIsRefusedNamingTheFieldAndTheRange) {
  expect_refused({{"op", "step"}, {"n", 0}}, "out_of_range", "n: 0 is outside [1, 60000]");
  expect_refused({{"op", "step"}, {"n", 60001}}, "out_of_range", "n");
  expect_refused({{"op", "step"}, {"n", 18446744073709551615ull}}, "out_of_range", "n");
  expect_refused({{"op", "time_scale"}, {"scale", 3}}, "out_of_range", "scale: 3 is outside [0.01, 1]");
  expect_refused({{"op", "drag_move"}, {"target_world_m", {6.0, 0.0, 0.0}}}, "out_of_range", "target_world_m: has magnitude 6 m");
  expect_refused({{"op", "disturb"}, {"kind", "impulse"}, {"vector", {6.0, 0, 0}}, {"point_world_m", {0, 0, 0}}},
                 "out_of_range", "vector: has magnitude 6 N s");
  expect_refused({{"op", "disturb"}, {"kind", "force"}, {"vector", {60.0, 0, 0}}, {"point_world_m", {0, 0, 0}}, {"duration_s", 1}},
                 "out_of_range", "vector");
  expect_refused({{"op", "disturb"}, {"kind", "force"}, {"vector", {1.0, 0, 0}}, {"point_world_m", {0, 0, 0}}, {"duration_s", 0}},
                 "out_of_range", "duration_s: 0 is outside (0, 10]");
  expect_refused({{"op", "disturb"}, {"kind", "force"}, {"vector", {1.0, 0, 0}}, {"point_world_m", {0, 0, 0}}},
                 "bad_request", "duration_s: missing");
  expect_refused({{"op", "set_params"}, {"params", {{"planner.gamma_c", -1}}}}, "out_of_range", "params.planner.gamma_c");
  expect_refused({{"op", "set_params"}, {"params", {{"planner.nope", 1}}}}, "unknown_param", "params.planner.nope");
  expect_refused({{"op", "set_params"}, {"params", json::object()}}, "bad_request", "params");
  expect_refused({{"op", "set_params"}}, "bad_request", "params: missing");
  json many = json::object();
  for (std::size_t i = 0; i < 17; ++i) many[param_specs()[i].key] = param_specs()[i].min;
  expect_refused({{"op", "set_params"}, {"params", many}}, "bad_request", "at most 16");
}

TEST(Commands, TheSessionsObjectScenarioAndDriverAreChecked) {
  expect_refused({{"op", "drag_start"}, {"object", "box"}, {"point_world_m", {0, 0, 0}}}, "unknown_object", "is not in this session");
  expect_refused({{"op", "move_object"}, {"object", "teapot"}, {"position_m", {0, 0, 0}}}, "unknown_object", "does not exist");
  expect_refused({{"op", "reset"}, {"scenario", "juggle"}}, "unknown_scenario", "juggle");
  const CommandProblem estop = refusal({{"op", "estop"}}, context(false));
  EXPECT_EQ(estop.code, "refused");
  EXPECT_NE(estop.message.find("physical session"), std::string::npos);
  const CommandProblem drag = refusal({{"op", "drag_end"}}, context(true, true));
  EXPECT_EQ(drag.code, "refused");
  EXPECT_NE(drag.message.find("hardware driver"), std::string::npos);
  accepted({{"op", "estop"}}, context(true));
}

TEST(Commands, TheSchemaListsExactlyTheFieldsTheParserAccepts) {
  const json schemas = command_schemas();
  ASSERT_EQ(schemas.size(), command_ops().size());
  for (const json& s : schemas) {
    const std::string op = s["properties"]["op"]["const"];
    EXPECT_FALSE(s["additionalProperties"].get<bool>());
    for (const auto& [name, prop] : s["properties"].items()) {
      if (name == "op" || name == "id") continue;
      // A field of the schema is known to the parser: a wrong value is refused, but not as unknown.
      const CommandProblem p = refusal({{"op", op}, {name, json::object({{"wrong", true}})}}, context(true));
      EXPECT_NE(p.code, "unknown_field") << op << "." << name;
      EXPECT_NE(p.message.find(name), std::string::npos) << op << "." << name << ": " << p.message;
    }
    for (const json& r : s["required"]) {
      if (r == "op") continue;
      json m = {{"op", op}};
      const CommandProblem p = refusal(m, context(true));
      EXPECT_NE(p.message.find("missing"), std::string::npos) << op << " without a required field: " << p.message;
    }
  }
  EXPECT_EQ(schemas[2]["properties"]["n"], json({{"type", "integer"}, {"minimum", 1}, {"maximum", 60000}, {"description", "ticks to run"}}));
}

TEST(Commands, SetParamsChangesTheSessionAndCountsAVersion) {
  const SessionSetup setup = make_setup(model(), "fig12", model().defaults, model().object_index("sphere"), 1, 6.0);
  auto d = make_session(model(), setup);
  const std::uint64_t v0 = d->params_version;
  apply_command(model(), *d, accepted({{"op", "set_params"}, {"params", {{"planner.gamma_c", 30.0}, {"grip.force_N", 4.0}}}}));
  EXPECT_EQ(d->params.gamma_c_per_s, 30.0);
  EXPECT_EQ(d->params.grip_force_N, 4.0);
  EXPECT_EQ(d->params_version, v0 + 1);
}

TEST(Commands, ResetToAnotherScenarioRemakesTheSetupWithoutTheLoopKnowingScenarios) {
  const SessionSetup setup = make_setup(model(), "fig12", model().defaults, model().object_index("sphere"), 1, 6.0);
  auto d = make_session(model(), setup);
  for (int i = 0; i < 50; ++i) step_session(model(), *d);
  apply_command(model(), *d, accepted({{"op", "reset"}, {"scenario", "hold"}, {"params", {{"planner.gamma_c", 31.0}}}}));
  EXPECT_EQ(d->setup.scenario, "hold");
  EXPECT_EQ(d->params.gamma_c_per_s, 31.0);
  EXPECT_EQ(d->t_s, 0.0);
  EXPECT_EQ(d->params_version, 1u);
  EXPECT_TRUE(d->setup.script.empty()) << "hold has no script; fig12 has two actions";
}

TEST(Commands, DragAndMoveReachTheSession) {
  const SessionSetup setup = make_setup(model(), "fig12", model().defaults, model().object_index("sphere"), 1, 6.0);
  auto d = make_session(model(), setup);
  apply_command(model(), *d, accepted({{"op", "drag_start"}, {"point_world_m", {0.5, 0.0, 0.7}}}));
  EXPECT_TRUE(d->drag.active);
  EXPECT_EQ(d->drag.target_world_m, Vec3(0.5, 0.0, 0.7)) << "the target defaults to the grab point";
  apply_command(model(), *d, accepted({{"op", "move_object"}, {"position_m", {0.4, 0.1, 0.8}}}));
  EXPECT_EQ(d->world_T_object_true.translation_m, Vec3(0.4, 0.1, 0.8));
  apply_command(model(), *d, accepted({{"op", "step"}, {"n", 7}}));
  EXPECT_TRUE(d->control.paused);
  EXPECT_EQ(d->control.steps_requested, 7);
}

}  // namespace
}  // namespace graspd::engine

namespace graspd::engine {
namespace {

TEST(Commands, ALiveWorldKeyThroughSetParamsReachesTheSimulation) {
  auto d = make_session(model(), make_setup(model(), "lift", model().defaults, model().object_index("box"), 1, 1.0, true));
  step_session(model(), *d);
  const Vec3 lifted = d->world_T_object_true.translation_m + Vec3(0.0, 0.0, 0.10);
  apply_command(model(), *d, accepted({{"op", "move_object"}, {"position_m", {lifted.x(), lifted.y(), lifted.z()}}}, context(true)));
  apply_command(model(), *d, accepted({{"op", "set_params"}, {"params", {{"world.gravity_m_s2", 0.0}}}}, context(true)));
  for (int i = 0; i < 200; ++i) step_session(model(), *d);
  EXPECT_LT(lifted.z() - d->world_T_object_true.translation_m.z(), 1e-3)
      << "gravity 0 reached ODE through the command (the world group): the box floats";
}

}  // namespace
}  // namespace graspd::engine
