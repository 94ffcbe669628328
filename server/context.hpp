// What every part of the server shares: the configuration and the sessions.
#pragma once

#include <atomic>
#include <chrono>
#include <string>
#include <vector>

#include "server/session_manager.hpp"

namespace graspd::server {

struct ServerConfig {
  std::string host = "127.0.0.1";
  unsigned short port = 8080;
  std::string token;                      ///< empty: no token (loopback only)
  std::string web_dir;                    ///< served at /, empty: none
  std::vector<std::string> allowed_origins;  ///< empty: the server's own http://host:port origins
  std::size_t max_message_bytes = 64 * 1024;
  std::size_t max_body_bytes = 64 * 1024;
  double command_rate_hz = 200;           ///< per connection, token bucket
  double command_burst = 200;
  std::size_t max_connections = 256;      ///< beyond: 503 with Retry-After
  double header_timeout_s = 10;            ///< a request's header must arrive within this (idle sockets are closed)
  std::size_t max_reliable_queue = 1024;  ///< events and replies per client before a disconnect
  double publish_rate_hz = 240;           ///< the publisher's tick; client rates are up to 120 Hz
  double max_client_rate_hz = 120;
  int io_threads = 2;
  /// > 0: the io threads run SCHED_FIFO at this priority (below the loops' 80), so that the
  /// publisher and the socket writes are not queued behind the machine's ordinary processes.
  int io_realtime_priority = 0;
  ManagerOptions manager;
};

struct ServerContext {
  ServerConfig config;
  SessionManager sessions;
  std::atomic<std::size_t> connections{0};
  std::atomic<int> refusing{0};  ///< connections beyond the cap being answered 503
  std::atomic<int> exports{0};   ///< telemetry exports streaming (telemetry_export.hpp)
  std::chrono::steady_clock::time_point started = std::chrono::steady_clock::now();

  ServerContext(ServerConfig c, std::shared_ptr<const engine::Model> model)
      : config(std::move(c)), sessions(std::move(model), config.manager) {}

  /// True when `origin` may open a WebSocket or mutate over REST.
  bool origin_allowed(const std::string& origin) const;
  /// Token check: 1 valid, 0 absent, -1 wrong. With no token configured, always 1.
  int check_token(const std::string& presented, bool present) const;
};

}  // namespace graspd::server
