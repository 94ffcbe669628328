// The REST routes of recordings (server/recordings.hpp) and the served API specifications:
//   GET    /api/v1/recordings                  every recording of the data folder
//   GET    /api/v1/sessions/{id}/recordings    a session's
//   GET    /api/v1/recordings/{name}           download (application/x-mcap)
//   DELETE /api/v1/recordings/{name}           delete a finished one (token)
//   GET    /api/v1/openapi.yaml, /api/v1/asyncapi.yaml
#pragma once

#include <optional>
#include <string>

#include "server/rest.hpp"

namespace graspd::server {

/// The response when `p` (the path after /api/v1) is one of these routes, else nullopt.
/// Token and Origin checks of mutating calls happen before (handle_rest).
std::optional<StringResponse> handle_recording_routes(ServerContext& ctx, const StringRequest& req, const std::string& p);

}  // namespace graspd::server
