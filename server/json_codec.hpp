// JSON of the API: commands from clients (the same JSON on the WebSocket and in
// POST /sessions/{id}/commands), telemetry and timing frames from snapshots, events, the scene
// description and the hello message. Every parse error names the field and the problem.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <variant>

#include "engine/loop/commands.hpp"
#include "engine/loop/snapshot.hpp"

namespace graspd::server {

/// An API error: a stable code (bad_request, unknown_op, unknown_field, ...) and a message.
struct ApiError {
  std::string code;
  std::string message;
};

/// The ops a client may send besides commands.
inline constexpr const char* kControlOps[] = {"subscribe", "unsubscribe", "ping"};

/// Parses one command object ({"op": ..., fields}); the envelope's "id" is allowed and ignored.
/// `object_name` is the session's object: an "object" field naming another is an error.
std::variant<engine::Command, ApiError> command_from_json(const nlohmann::json& message, const engine::Model& model,
                                                          const std::string& object_name);

/// The command as JSON (for logs and round-trip tests).
nlohmann::json command_to_json(const engine::Command& command);

/// A telemetry frame ({"op": "telemetry", ...}), built once per publish and shared by all clients.
std::string telemetry_frame(const engine::Model& model, const engine::Snapshot& snapshot, std::uint64_t seq);
/// A timing frame: stage times and loop lateness.
std::string timing_frame(const engine::Snapshot& snapshot);
nlohmann::json event_json(const engine::Event& event, std::uint64_t seq);

/// The state snapshot as JSON (GET /sessions/{id}).
nlohmann::json snapshot_json(const engine::Model& model, const engine::Snapshot& snapshot);
/// The scene: links with visual geometry, joints, objects, table, camera, pads, units.
nlohmann::json scene_json(const engine::Model& model, int object);
/// Parameter specs with units and ranges; `values` gives each key's current value.
nlohmann::json params_json(const engine::Params& values);
nlohmann::json error_json(const ApiError& error, const nlohmann::json& id = nullptr);

}  // namespace graspd::server
