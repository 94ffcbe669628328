// graspd serve: HTTP and WebSocket on one port (Boost.Beast, the advanced_server pattern: a
// request that is an upgrade moves into a WebSocket session), an io_context with a few threads,
// and a publisher that moves loop snapshots to the clients.
#pragma once

#include <string>

#include "engine/model/loader.hpp"
#include "server/context.hpp"

namespace graspd::server {

struct ServeOptions {
  ServerConfig config;
  std::string scene_config;  ///< scene configuration file (default: assets/config/default.json)
  std::string capacity_file;  ///< a bench-rt --find-max JSON: its max_sessions caps admission
  engine::LoadLimits limits;  ///< bounds on the files the scene loads
};

/// Runs the server until SIGINT/SIGTERM. Returns the process exit code. Prints the URL.
int serve(ServeOptions options);

/// True for 127.0.0.0/8, ::1 and "localhost".
bool is_loopback(const std::string& host);

}  // namespace graspd::server
