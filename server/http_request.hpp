// One HTTP request from bytes to an answer, without a socket: what Beast's parser refuses gets
// the right status (400, 413, 414, 431, 505) and a JSON error; what it accepts goes to REST under
// /api or to the static client; any exception becomes a 500 and a log line. server.cpp runs this
// on the connections; the fuzzer (tests/fuzz/http_request) and the tests run it on raw bytes.
#pragma once

#include <boost/beast/core/error.hpp>
#include <optional>
#include <string_view>

#include "server/rest.hpp"

namespace graspd::server {

/// The request line and all header fields together at most this (bytes): more is 431, or 414
/// when the request line alone does not fit.
inline constexpr std::uint32_t kMaxHeaderBytes = 16 * 1024;

/// The answer to a request Beast's parser refused with `ec`; `buffered` is what had been read
/// (it tells a long request line, 414, from many or long header fields, 431). Closes after.
StringResponse refusal_for_parse_error(const boost::beast::error_code& ec, std::string_view buffered,
                                       std::size_t max_body_bytes);

/// 505 for a request that is not HTTP/1.0 or HTTP/1.1 (the parser takes any digit pair).
std::optional<StringResponse> refuse_version(const StringRequest& req);

/// Answers a parsed request that is not a WebSocket upgrade: REST under /api, else the static
/// client (or the API notice without --web). Never throws: an exception is a 500 with a generic
/// message, its text goes to the log.
StringResponse answer_request(ServerContext& ctx, const StringRequest& req);

/// Parses `bytes` as one request the way a connection does and answers it (no socket): what a
/// client sending exactly these bytes would get before the close (upgrades: the 426 a plain
/// request gets). Never throws.
StringResponse answer_bytes(ServerContext& ctx, std::string_view bytes);

}  // namespace graspd::server
