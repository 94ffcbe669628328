// JSON of the API: telemetry and timing frames from snapshots (a hand-written writer), events,
// the scene description, parameter specs and errors. Commands are read by engine::parse_command
// (engine/loop/commands.hpp), the one rule of REST and the WebSocket.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "engine/loop/commands.hpp"
#include "engine/loop/snapshot.hpp"

namespace graspd::server {

/// An API error: a stable code (bad_request, unknown_op, unknown_field, ...) and a message.
struct ApiError {
  std::string code;
  std::string message;
};

/// The ops a client may send on the WebSocket besides commands.
inline constexpr const char* kControlOps[] = {"subscribe", "unsubscribe", "ping"};

/// A telemetry frame ({"op": "telemetry", ...}), built once per publish and shared by all clients.
/// Its members that mirror recording columns come from the recording schema (engine/loop/
/// recording_schema.hpp: ColumnGroup::telemetry), in its order.
std::string telemetry_frame(const engine::Model& model, const engine::Snapshot& snapshot, std::uint64_t seq);
/// A timing frame: stage times and loop lateness.
std::string timing_frame(const engine::Snapshot& snapshot);
nlohmann::json event_json(const engine::Event& event, std::uint64_t seq);

/// The state snapshot as JSON text (GET /sessions/{id}): the telemetry fields and "timing", from
/// the same writer as the frames (no JSON tree is built).
std::string snapshot_text(const engine::Model& model, const engine::Snapshot& snapshot);
/// `object` as JSON text with the member `key` whose value is the JSON text `raw_json` put first.
std::string with_raw_member(const nlohmann::json& object, std::string_view key, std::string_view raw_json);
/// The scene: links with visual geometry, joints, objects, table, camera, pads, units.
nlohmann::json scene_json(const engine::Model& model, int object);
/// Parameter specs with units and ranges; `values` gives each key's current value.
nlohmann::json params_json(const engine::Params& values);
nlohmann::json error_json(const ApiError& error, const nlohmann::json& id = nullptr);

}  // namespace graspd::server
