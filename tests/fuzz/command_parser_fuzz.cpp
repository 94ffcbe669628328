// The command parser: bytes as a WebSocket message / REST command body, through
// engine::parse_command (the one rule of REST and the WebSocket). A command it accepts must print
// as JSON and parse back to a command; a refusal must print as valid UTF-8.
#include <nlohmann/json.hpp>

#include "engine/loop/commands.hpp"
#include "engine/model/model.hpp"
#include "server/json_codec.hpp"
#include "server/safe_text.hpp"
#include "tests/fuzz/fuzz_target.hpp"

namespace {
const graspd::engine::Model& model() {
  static const auto m = graspd::engine::load_model(GRASPD_FUZZ_SCENE);
  return *m;
}
}  // namespace

GRASPD_FUZZ_TARGET(command_parser) {
  using nlohmann::json;
  using namespace graspd::server;
  const json message = json::parse(data, data + size, nullptr, false);
  if (message.is_discarded()) return 0;
  graspd::engine::CommandContext context;
  context.model = &model();
  context.object_name = model().default_object;
  context.physical = true;
  const auto parsed = graspd::engine::parse_command(message, context);
  if (const auto* e = std::get_if<graspd::engine::CommandProblem>(&parsed)) {
    const bool echo_id = message.is_object() && message.contains("id") && !graspd::engine::envelope_id_problem(message);
    const std::string text = dump_json(error_json(ApiError{e->code, e->message}, echo_id ? message["id"] : json()));
    graspd::fuzz::require(is_valid_utf8(text), "an error reply is not valid UTF-8");
    return 0;
  }
  const json back = graspd::engine::command_to_json(std::get<graspd::engine::Command>(parsed));
  const std::string text = dump_json(back);
  graspd::fuzz::require(is_valid_utf8(text), "a command prints as invalid UTF-8");
  const auto again = graspd::engine::parse_command(json::parse(text), context);
  const auto* problem = std::get_if<graspd::engine::CommandProblem>(&again);
  graspd::fuzz::require(!problem || problem->code == "out_of_range",
                        "an accepted command does not parse back from its own JSON");
  return 0;
}
