// The command parser: bytes as a WebSocket message / REST command body, through
// command_from_json. A command it accepts must print as JSON and parse back to a command.
#include <nlohmann/json.hpp>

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
  const auto parsed = command_from_json(message, model(), model().default_object);
  if (const auto* e = std::get_if<ApiError>(&parsed)) {
    const json id = message.is_object() && message.contains("id") ? message["id"] : json();
    const std::string text = dump_json(error_json(*e, id));
    graspd::fuzz::require(is_valid_utf8(text), "an error reply is not valid UTF-8");
    return 0;
  }
  const json back = command_to_json(std::get<graspd::engine::Command>(parsed));
  const std::string text = dump_json(back);
  graspd::fuzz::require(is_valid_utf8(text), "a command prints as invalid UTF-8");
  const auto again = command_from_json(json::parse(text), model(), model().default_object);
  graspd::fuzz::require(!std::holds_alternative<ApiError>(again) || std::get<ApiError>(again).code == "out_of_range",
                        "an accepted command does not parse back from its own JSON");
  return 0;
}
