#include "server/http_request.hpp"

#include <boost/beast/http.hpp>
#include <spdlog/spdlog.h>

#include "server/safe_text.hpp"
#include "server/static_files.hpp"

namespace graspd::server {

namespace beast = boost::beast;
namespace http = beast::http;

namespace {

/// A request to answer a refusal with: HTTP/1.1, no keep-alive.
StringRequest closing_request() {
  StringRequest req;
  req.version(11);
  req.keep_alive(false);
  return req;
}

StringResponse closing_error(unsigned status, const std::string& code, const std::string& message) {
  auto res = error_response(closing_request(), status, code, message);
  res.keep_alive(false);
  return res;
}

/// True when what the parser left unconsumed is a request line without its end (the parser
/// consumes the request line, and complete fields, once it has them): its first delimiter is the
/// space after the method, where a header field's would be its colon.
bool unfinished_request_line(std::string_view buffered) {
  const auto delimiter = buffered.find_first_of(" :\n");
  return delimiter != std::string_view::npos && buffered[delimiter] == ' ' &&
         buffered.find('\n') == std::string_view::npos;
}

/// True when `buffered` holds a well-formed "HTTP/d.d" (or "HTTP/d") ended by CRLF: a version
/// the parser refuses because it is not 1.x, not a malformed line.
bool well_formed_other_version(std::string_view buffered) {
  for (auto at = buffered.find("HTTP/"); at != std::string_view::npos; at = buffered.find("HTTP/", at + 5)) {
    const std::string_view v = buffered.substr(at + 5);
    const auto digit = [&](std::size_t i) { return i < v.size() && v[i] >= '0' && v[i] <= '9'; };
    if (!digit(0)) continue;
    std::size_t end = 1;
    if (v.size() > 1 && v[1] == '.') {
      if (!digit(2)) continue;
      end = 3;
    }
    if (v.substr(end, 2) == "\r\n") return true;
  }
  return false;
}

StringResponse answer_static(ServerContext& ctx, const StringRequest& req, const std::string& target) {
  if (req.method() != http::verb::get && req.method() != http::verb::head)
    return error_response(req, 405, "method_not_allowed", "static files: use GET");
  if (ctx.config.web_dir.empty()) {
    if (target == "/" || target.rfind("/?", 0) == 0) {
      StringResponse res{http::status::ok, req.version()};
      res.set(http::field::content_type, "text/html; charset=utf-8");
      res.body() = "<!doctype html><title>graspd</title><p>graspd serves the API at <a href=\"/api/v1/health\">/api/v1</a>; "
                   "start with --web DIR to serve the web client.</p>";
      res.keep_alive(req.keep_alive());
      res.prepare_payload();
      return res;
    }
    return error_response(req, 404, "not_found", "no web client is served (start with --web DIR)");
  }
  StaticResult r = serve_static(ctx.config.web_dir, target);
  StringResponse res{static_cast<http::status>(r.status), req.version()};
  res.set(http::field::server, "graspd");
  res.set(http::field::content_type, r.content_type);
  res.set("X-Content-Type-Options", "nosniff");
  res.keep_alive(req.keep_alive());
  if (req.method() != http::verb::head) res.body() = std::move(r.body);
  res.prepare_payload();
  return res;
}

}  // namespace

StringResponse refusal_for_parse_error(const beast::error_code& ec, std::string_view buffered,
                                       std::size_t max_body_bytes) {
  const std::string what = ec.message();
  if (ec == http::error::body_limit)
    return closing_error(413, "too_large", "the body is larger than " + std::to_string(max_body_bytes) + " bytes");
  if (ec == http::error::header_limit || ec == http::error::buffer_overflow) {
    if (unfinished_request_line(buffered))
      return closing_error(414, "uri_too_long", "the request line is longer than " +
                                                     std::to_string(kMaxHeaderBytes) + " bytes");
    return closing_error(431, "headers_too_large", "the request line and header fields exceed " +
                                                       std::to_string(kMaxHeaderBytes) + " bytes");
  }
  if (ec == http::error::bad_version && well_formed_other_version(buffered))
    return closing_error(505, "http_version_not_supported", "only HTTP/1.0 and HTTP/1.1 are served");
  return closing_error(400, "bad_http", "the request is not valid HTTP/1.1: " + what);
}

std::optional<StringResponse> refuse_version(const StringRequest& req) {
  if (req.version() == 10 || req.version() == 11) return std::nullopt;
  return closing_error(505, "http_version_not_supported",
                       "HTTP/" + std::to_string(req.version() / 10) + "." + std::to_string(req.version() % 10) +
                           " is not supported: only HTTP/1.0 and HTTP/1.1 are served");
}

StringResponse answer_request(ServerContext& ctx, const StringRequest& req) {
  try {
    if (auto refused = refuse_version(req)) return *refused;
    const std::string target(req.target());
    if (target.rfind("/api/", 0) == 0 || target == "/api") return handle_rest(ctx, req);
    return answer_static(ctx, req, target);
  } catch (const std::exception& e) {
    spdlog::error("http: {} {}: {}", printable(req.method_string(), 20), printable(req.target()), e.what());
    return error_response(req, 500, "internal", "the server could not handle this request (logged)");
  } catch (...) {
    spdlog::error("http: {} {}: an unknown exception", printable(req.method_string(), 20), printable(req.target()));
    return error_response(req, 500, "internal", "the server could not handle this request (logged)");
  }
}

StringResponse answer_bytes(ServerContext& ctx, std::string_view bytes) {
  try {
    http::request_parser<http::string_body> parser;
    parser.body_limit(ctx.config.max_body_bytes);
    parser.header_limit(kMaxHeaderBytes);
    parser.eager(true);
    beast::error_code ec;
    std::size_t used = 0;
    while (!parser.is_done()) {
      const std::size_t n = parser.put(boost::asio::buffer(bytes.data() + used, bytes.size() - used), ec);
      used += n;
      if (ec == http::error::need_more) {
        // Every byte is given: the stream ends here, as a connection's read would see it.
        ec = {};
        parser.put_eof(ec);
        if (ec == http::error::partial_message) return closing_error(400, "bad_http", "the request is incomplete");
        if (ec) return refusal_for_parse_error(ec, bytes.substr(used), ctx.config.max_body_bytes);
        break;
      }
      if (ec) return refusal_for_parse_error(ec, bytes.substr(used), ctx.config.max_body_bytes);
      if (n == 0) break;
    }
    if (!parser.is_done()) return closing_error(400, "bad_http", "the request is incomplete");
    StringRequest req = parser.release();
    return answer_request(ctx, req);
  } catch (const std::exception& e) {
    spdlog::error("http: parsing failed: {}", e.what());
    return closing_error(500, "internal", "the server could not handle this request (logged)");
  }
}

}  // namespace graspd::server
