// GET /api/v1/sessions/{id}/telemetry?format=csv|json&from=&to=, streamed: the rows of the
// session's recording window at the time of the request, copied from the window a block at a
// time (the session's lock is held only to copy one block, so its publisher and live clients are
// not held up), formatted and sent as one HTTP chunk per block. At most kMaxConcurrentExports run
// at once; beyond, 503 with Retry-After. No token: the rows are the telemetry any watcher of the
// session's WebSocket receives without one, and the cap bounds what exports can cost.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <variant>

#include "server/context.hpp"
#include "server/rest.hpp"

namespace graspd::server {

/// Exports that stream at once (each holds one block and one chunk in memory).
inline constexpr int kMaxConcurrentExports = 2;
/// Rows copied from the window per chunk (about 50 KB of CSV for the default scene).
inline constexpr std::size_t kExportBlockRows = 64;
/// A chunk is sent once it holds this much (bytes): the io thread formats no more at a time, so
/// the publisher's wake-ups wait for at most one chunk's formatting.
inline constexpr std::size_t kExportChunkBytes = 16 * 1024;

/// One export in progress: produces the chunks in order. Holds an export slot of the context
/// until destroyed.
class TelemetryExport {
 public:
  TelemetryExport(ServerContext& ctx, std::shared_ptr<ServerSession> session, bool json, double from_s, double to_s);
  ~TelemetryExport();
  TelemetryExport(const TelemetryExport&) = delete;
  TelemetryExport& operator=(const TelemetryExport&) = delete;

  const char* content_type() const { return json_ ? "application/json" : "text/csv; charset=utf-8"; }
  /// The next piece of the body (never empty), or nullopt when the body is complete.
  std::optional<std::string> next_chunk();
  std::uint64_t rows_sent() const { return rows_sent_; }

 private:
  std::string header_chunk() const;
  void format_rows(std::string& out);

  ServerContext& ctx_;
  std::shared_ptr<ServerSession> session_;
  const bool json_;
  const double from_s_, to_s_;
  std::uint64_t next_row_ = 0, end_row_ = 0;
  bool started_ = false, finished_ = false, first_row_ = true;
  std::vector<double> block_;
  std::size_t block_rows_ = 0;
  std::uint64_t rows_sent_ = 0;
  int t_col_ = -1;
};

/// When `req` is a telemetry export (GET .../sessions/{id}/telemetry): the export to stream, or
/// the error to answer (bad id or query, unknown session, 503 when kMaxConcurrentExports run).
/// nullopt for any other request.
std::optional<std::variant<std::unique_ptr<TelemetryExport>, StringResponse>> match_telemetry_export(
    ServerContext& ctx, const StringRequest& req);

}  // namespace graspd::server
