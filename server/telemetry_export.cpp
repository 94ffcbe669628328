#include "server/telemetry_export.hpp"

#include <charconv>
#include <cmath>
#include <regex>

#include "server/safe_text.hpp"

namespace graspd::server {

namespace http = boost::beast::http;

TelemetryExport::TelemetryExport(ServerContext& ctx, std::shared_ptr<ServerSession> session, bool json, double from_s,
                                 double to_s)
    : ctx_(ctx), session_(std::move(session)), json_(json), from_s_(from_s), to_s_(to_s) {
  // The slot was taken by match_telemetry_export.
  session_->pump();
  const auto [oldest, end] = session_->recording_span();
  next_row_ = oldest;
  end_row_ = end;  // the rows of the window now: a live session's later rows are not waited for
  const auto& columns = session_->recording_columns();
  for (std::size_t c = 0; c < columns.size(); ++c)
    if (columns[c] == "t") t_col_ = static_cast<int>(c);
}

TelemetryExport::~TelemetryExport() { --ctx_.exports; }

std::string TelemetryExport::header_chunk() const {
  const auto& columns = session_->recording_columns();
  std::string out;
  if (json_) {
    out = "{\"columns\":" + dump_json(columns) + ",\"rows\":[";
  } else {
    for (std::size_t c = 0; c < columns.size(); ++c) out += (c ? "," : "") + columns[c];
    out += '\n';
  }
  return out;
}

void TelemetryExport::format_rows(std::string& out) {
  const std::size_t cols = session_->recording_columns().size();
  constexpr std::size_t kMaxValueChars = 32;
  for (std::size_t r = 0; r < block_rows_; ++r) {
    const double* v = block_.data() + r * cols;
    if (t_col_ >= 0 && (v[t_col_] < from_s_ || v[t_col_] > to_s_)) continue;
    ++rows_sent_;
    if (json_) {
      nlohmann::json row = nlohmann::json::array();
      for (std::size_t c = 0; c < cols; ++c) row.push_back(std::isfinite(v[c]) ? nlohmann::json(v[c]) : nlohmann::json(nullptr));
      if (!first_row_) out += ',';
      out += row.dump();
    } else {
      // As Recording::write_csv: %.9g through std::to_chars.
      std::size_t at = out.size();
      out.resize(at + cols * (kMaxValueChars + 1) + 1);
      for (std::size_t c = 0; c < cols; ++c) {
        if (c) out[at++] = ',';
        const auto res = std::to_chars(out.data() + at, out.data() + at + kMaxValueChars, v[c], std::chars_format::general, 9);
        at = static_cast<std::size_t>(res.ptr - out.data());
      }
      out[at++] = '\n';
      out.resize(at);
    }
    first_row_ = false;
  }
}

std::optional<std::string> TelemetryExport::next_chunk() {
  if (finished_) return std::nullopt;
  std::string out;
  if (!started_) {
    started_ = true;
    out = header_chunk();
  }
  while (next_row_ < end_row_ && out.size() < kExportChunkBytes) {
    block_rows_ = session_->copy_recording_rows(next_row_, std::min<std::uint64_t>(kExportBlockRows, end_row_ - next_row_), block_);
    if (block_rows_ == 0) break;
    format_rows(out);
  }
  if (next_row_ >= end_row_ || block_rows_ == 0) {
    finished_ = true;
    if (json_) out += "]}";
  }
  if (out.empty()) return finished_ ? std::nullopt : std::optional<std::string>(std::string());
  return out;
}

namespace {

std::string query_param(const std::string& query, const std::string& key, bool& present) {
  present = false;
  std::size_t pos = 0;
  while (pos <= query.size()) {
    const std::size_t amp = query.find('&', pos);
    const std::string part = query.substr(pos, amp == std::string::npos ? std::string::npos : amp - pos);
    const std::size_t eq = part.find('=');
    if (part.substr(0, eq) == key) {
      present = true;
      return eq == std::string::npos ? std::string() : part.substr(eq + 1);
    }
    if (amp == std::string::npos) break;
    pos = amp + 1;
  }
  return {};
}

bool parse_time(const std::string& text, double& out) {
  if (text.empty() || text.size() > 32) return false;
  char* end = nullptr;
  out = std::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size() && std::isfinite(out);
}

}  // namespace

std::optional<std::variant<std::unique_ptr<TelemetryExport>, StringResponse>> match_telemetry_export(
    ServerContext& ctx, const StringRequest& req) {
  using Result = std::variant<std::unique_ptr<TelemetryExport>, StringResponse>;
  const std::string target(req.target());
  const std::size_t qpos = target.find('?');
  const std::string path = target.substr(0, qpos), query = qpos == std::string::npos ? "" : target.substr(qpos + 1);
  static const std::regex export_re(R"(^/api/v1/sessions/([^/]*)/telemetry$)");
  std::smatch m;
  if (req.method() != http::verb::get || !std::regex_match(path, m, export_re)) return std::nullopt;
  const std::string id = m[1].str();
  static const std::regex id_re("^s[0-9]{1,12}$");
  if (!std::regex_match(id, id_re))
    return Result(error_response(req, 400, "bad_id", "'" + printable(id, 40) + "' is not a session id (s<number>)"));
  auto session = ctx.sessions.find(id);
  if (!session) return Result(error_response(req, 404, "unknown_session", "session '" + id + "' does not exist"));
  bool has = false;
  const std::string format = query_param(query, "format", has);
  const std::string fmt = has ? format : "csv";
  if (fmt != "csv" && fmt != "json") return Result(error_response(req, 400, "bad_request", "format: must be csv or json"));
  double from = -1e300, to = 1e300;
  const std::string from_s = query_param(query, "from", has);
  if (has && !parse_time(from_s, from)) return Result(error_response(req, 400, "bad_request", "from: must be a finite number of seconds"));
  const std::string to_s = query_param(query, "to", has);
  if (has && !parse_time(to_s, to)) return Result(error_response(req, 400, "bad_request", "to: must be a finite number of seconds"));
  int running = ctx.exports.load();
  do {
    if (running >= kMaxConcurrentExports) {
      auto res = error_response(req, 503, "busy",
                                std::to_string(kMaxConcurrentExports) + " telemetry exports are running; retry shortly");
      res.set(http::field::retry_after, "1");
      return Result(std::move(res));
    }
  } while (!ctx.exports.compare_exchange_weak(running, running + 1));
  session->touch();
  try {
    return Result(std::make_unique<TelemetryExport>(ctx, std::move(session), fmt == "json", from, to));
  } catch (...) {
    --ctx.exports;
    throw;
  }
}

}  // namespace graspd::server
