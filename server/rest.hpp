// REST under /api/v1: health, scenarios, params, sessions (create, list, inspect, delete),
// commands and the telemetry export. Errors are {"error": {"code", "message"}}.
#pragma once

#include <boost/beast/http.hpp>

#include "server/context.hpp"

namespace graspd::server {

using StringResponse = boost::beast::http::response<boost::beast::http::string_body>;
using StringRequest = boost::beast::http::request<boost::beast::http::string_body>;

/// A JSON error response.
StringResponse error_response(const StringRequest& req, unsigned status, const std::string& code,
                              const std::string& message);

/// Handles any request whose target starts with /api/.
StringResponse handle_rest(ServerContext& ctx, const StringRequest& req);

/// The bearer token of a request (Authorization: Bearer T), and whether one was given.
std::pair<std::string, bool> bearer_token(const StringRequest& req);

}  // namespace graspd::server
