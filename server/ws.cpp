#include "server/ws.hpp"

#include "server/safe_text.hpp"

#include <boost/asio/post.hpp>
#include <cmath>
#include <cstdio>
#include <spdlog/spdlog.h>

namespace graspd::server {

using nlohmann::json;

WsSession::WsSession(tcp::socket&& socket, ServerContext& ctx, std::shared_ptr<ServerSession> session, bool control,
                     std::string subprotocol)
    : ws_(std::move(socket)),
      ctx_(ctx),
      session_(std::move(session)),
      control_(control),
      subprotocol_(std::move(subprotocol)),
      tokens_(ctx.config.command_burst),
      last_refill_(std::chrono::steady_clock::now()) {
  ++ctx_.connections;
}

WsSession::~WsSession() { --ctx_.connections; }

void WsSession::run(http::request<http::string_body> request) {
  auto timeouts = websocket::stream_base::timeout::suggested(beast::role_type::server);
  timeouts.idle_timeout = std::chrono::seconds(30);  // pings keep a healthy client alive
  ws_.set_option(timeouts);
  ws_.read_message_max(ctx_.config.max_message_bytes);
  const std::string proto = subprotocol_;
  ws_.set_option(websocket::stream_base::decorator([proto](websocket::response_type& res) {
    res.set(http::field::server, "graspd");
    if (!proto.empty()) res.set(http::field::sec_websocket_protocol, proto);
  }));
  beast::get_lowest_layer(ws_).expires_never();
  ws_.async_accept(request, beast::bind_front_handler(&WsSession::on_accept, shared_from_this()));
}

void WsSession::on_accept(beast::error_code ec) {
  if (ec) return detach();
  accepted_ = true;
  if (!session_->add_client(shared_from_this(), ctx_.config.manager.max_clients_per_session)) {
    close_reason_ = "too many clients on this session (at most " +
                    std::to_string(ctx_.config.manager.max_clients_per_session) + ")";
    closing_ = true;
    maybe_write();
    return;
  }
  session_->pump();
  json hello;
  try {
  hello = {{"op", "hello"},
                {"protocol", "graspd.v1"},
                {"session", session_->summary()},
                {"role", control_ ? "control" : "watch"},
                {"scene", scene_json(*session_->model, session_->object)},
                {"params", params_json(session_->params())},
                {"topics", {"telemetry", "events", "timing"}},
                {"max_rate_hz", ctx_.config.max_client_rate_hz},
                {"max_message_bytes", ctx_.config.max_message_bytes},
                {"history", session_->history(10.0, 20)},
                {"recent_events", session_->recent_events(100)}};
  } catch (const std::exception& e) {
    spdlog::error("ws {}: hello failed: {}", session_->id, e.what());
    return fail("internal error");
  }
  enqueue_reliable(std::make_shared<const std::string>(dump_json(hello)));
  do_read();
}

void WsSession::do_read() { ws_.async_read(buffer_, beast::bind_front_handler(&WsSession::on_read, shared_from_this())); }

void WsSession::on_read(beast::error_code ec, std::size_t) {
  if (ec) return detach();  // closed, timed out, or too big (Beast closes with 1009)
  if (!ws_.got_text()) {
    buffer_.consume(buffer_.size());
    reply_error(nullptr, "bad_request", "binary frames are not accepted: send JSON text");
  } else {
    const std::string text = beast::buffers_to_string(buffer_.data());
    buffer_.consume(buffer_.size());
    try {
      handle_text(text);
    } catch (const std::exception& e) {  // the io boundary: an answer and a log line, never a terminate
      spdlog::error("ws {}: message handling failed: {}", session_->id, e.what());
      reply_error(nullptr, "internal", "the server could not handle this message");
    }
  }
  if (!closing_) do_read();
}

void WsSession::handle_text(const std::string& text) {
  const json m = json::parse(text, nullptr, false);
  if (m.is_discarded()) return reply_error(nullptr, "malformed_json", "the message is not valid JSON");
  if (!m.is_object()) return reply_error(nullptr, "bad_request", "the message must be a JSON object");
  if (auto problem = engine::envelope_id_problem(m)) return reply_error(nullptr, problem->code, problem->message);
  const json id = m.contains("id") ? m["id"] : json(nullptr);
  if (!m.contains("op") || !m["op"].is_string()) return reply_error(id, "bad_request", "op: missing or not a string");
  const std::string op = m["op"].get<std::string>();
  session_->touch();

  if (op == "ping") {
    for (const auto& [k, v] : m.items())
      if (k != "op" && k != "id") return reply_error(id, "unknown_field", "field '" + k + "' is not known for op 'ping'");
    json r = {{"op", "pong"}};
    if (!id.is_null()) r["id"] = id;
    return reply(r);
  }
  if (op == "subscribe" || op == "unsubscribe") {
    for (const auto& [k, v] : m.items())
      if (k != "op" && k != "id" && k != "topics" && k != "rate_hz")
        return reply_error(id, "unknown_field", "field '" + k + "' is not known for op '" + op + "'");
    if (!m.contains("topics") || !m["topics"].is_array() || m["topics"].empty())
      return reply_error(id, "bad_request", "topics: must be a non-empty array of topic names");
    double rate = 30;
    if (m.contains("rate_hz")) {
      if (!m["rate_hz"].is_number()) return reply_error(id, "bad_request", "rate_hz: must be a number");
      rate = m["rate_hz"].get<double>();
      if (!std::isfinite(rate) || rate <= 0 || rate > ctx_.config.max_client_rate_hz)
        return reply_error(id, "out_of_range", "rate_hz: must be in (0, 120]");
    }
    for (const json& t : m["topics"]) {
      if (!t.is_string()) return reply_error(id, "bad_request", "topics: every topic must be a string");
      const std::string name = t.get<std::string>();
      if (name != "telemetry" && name != "events" && name != "timing")
        return reply_error(id, "unknown_topic", "topic '" + name + "' does not exist (telemetry, events, timing)");
    }
    const bool on = op == "subscribe";
    for (const json& t : m["topics"]) {
      const std::string name = t.get<std::string>();
      if (name == "telemetry") telemetry_rate_hz = on ? rate : 0.0;
      if (name == "timing") timing_rate_hz = on ? rate : 0.0;
      if (name == "events") events_subscribed = on;
    }
    json r = {{"op", on ? "subscribed" : "unsubscribed"}, {"topics", m["topics"]}};
    if (on) r["rate_hz"] = rate;
    if (!id.is_null()) r["id"] = id;
    return reply(r);
  }
  if (!engine::is_command_op(op))
    return reply_error(id, "unknown_op", "op '" + op + "' is not known (commands, subscribe, unsubscribe, ping)");
  if (!control_)
    return reply_error(id, "forbidden", "this connection is read-only: connect with the token to send commands");
  // Token bucket per connection.
  const auto now = std::chrono::steady_clock::now();
  tokens_ = std::min(ctx_.config.command_burst,
                     tokens_ + std::chrono::duration<double>(now - last_refill_).count() * ctx_.config.command_rate_hz);
  last_refill_ = now;
  if (tokens_ < 1.0) return reply_error(id, "rate_limited", "too many commands: at most 200 per second per connection");
  tokens_ -= 1.0;
  auto outcome = session_->submit(m);  // the one rule of REST and the WebSocket
  if (auto* e = std::get_if<ApiError>(&outcome)) return reply_error(id, e->code, e->message);
  reply(std::get<json>(std::move(outcome)));
}

void WsSession::reply(json message) { enqueue_reliable(std::make_shared<const std::string>(dump_json(message))); }

void WsSession::reply_error(const json& id, const std::string& code, const std::string& message) {
  json r = error_json({code, message}, id);
  r["op"] = "error";
  reply(r);
}

void WsSession::offer_telemetry(Frame frame, std::int64_t wall_ns, std::int64_t pickup_ns) {
  net::post(ws_.get_executor(), [self = shared_from_this(), frame = std::move(frame), wall_ns, pickup_ns]() mutable {
    self->enqueue_telemetry(std::move(frame), wall_ns, pickup_ns);
  });
}

void WsSession::offer_timing(Frame frame) {
  net::post(ws_.get_executor(), [self = shared_from_this(), f = std::move(frame)]() mutable {
    if (self->closing_ || !self->accepted_) return;
    self->timing_ = std::move(f);
    self->maybe_write();
  });
}

void WsSession::offer_reliable(Frame message) {
  net::post(ws_.get_executor(), [self = shared_from_this(), m = std::move(message)]() mutable {
    self->enqueue_reliable(std::move(m));
  });
}

void WsSession::close_with(std::string reason) {
  net::post(ws_.get_executor(), [self = shared_from_this(), r = std::move(reason)]() mutable { self->fail(std::move(r)); });
}

void WsSession::enqueue_reliable(Frame message) {
  if (closing_ || !accepted_) return;
  if (reliable_.size() >= ctx_.config.max_reliable_queue)
    return fail("the client does not keep up with events: more than " + std::to_string(ctx_.config.max_reliable_queue) +
                " messages queued");
  reliable_.push_back(std::move(message));
  maybe_write();
}

void WsSession::enqueue_telemetry(Frame frame, std::int64_t wall_ns, std::int64_t pickup_ns) {
  if (closing_ || !accepted_) return;
  if (telemetry_) ++telemetry_dropped;  // newest only
  telemetry_ = std::move(frame);
  telemetry_wall_ns_ = wall_ns;
  telemetry_pickup_ns_ = pickup_ns;
  maybe_write();
}

void WsSession::fail(std::string reason) {
  if (closing_) return;
  closing_ = true;
  close_reason_ = std::move(reason);
  reliable_.clear();
  telemetry_.reset();
  timing_.reset();
  if (writing_) {
    // A write is stuck in flight: the reason cannot be sent, so drop the connection.
    beast::error_code ignored;
    beast::get_lowest_layer(ws_).socket().close(ignored);
    return;
  }
  maybe_write();
}

void WsSession::maybe_write() {
  if (writing_ || detached_) return;
  if (closing_) {
    writing_ = true;
    websocket::close_reason cr(websocket::close_code::policy_error);
    cr.reason = printable(close_reason_, 120);
    ws_.async_close(cr, [self = shared_from_this()](beast::error_code) {
      self->writing_ = false;
      self->detach();
    });
    return;
  }
  if (!reliable_.empty()) {
    writing_frame_ = std::move(reliable_.front());
    reliable_.pop_front();
    writing_is_telemetry_ = false;
  } else if (timing_) {
    writing_frame_ = std::move(timing_);
    timing_.reset();
    writing_is_telemetry_ = false;
  } else if (telemetry_) {
    writing_frame_ = std::move(telemetry_);
    telemetry_.reset();
    writing_is_telemetry_ = true;
    writing_wall_ns_ = telemetry_wall_ns_;
    writing_pickup_ns_ = telemetry_pickup_ns_;
  } else {
    return;
  }
  writing_ = true;
  ws_.text(true);
  ws_.async_write(net::buffer(*writing_frame_), beast::bind_front_handler(&WsSession::on_write, shared_from_this()));
}

void WsSession::on_write(beast::error_code ec, std::size_t) {
  writing_ = false;
  if (ec) return detach();
  if (writing_is_telemetry_) {
    ++telemetry_sent;
    const std::int64_t now = ServerSession::now_ns();
    session_->publish_latency.add_us(static_cast<double>(now - writing_wall_ns_) * 1e-3);
    if (writing_pickup_ns_ > 0) session_->pickup_latency.add_us(static_cast<double>(now - writing_pickup_ns_) * 1e-3);
  }
  writing_frame_.reset();
  maybe_write();
}

void WsSession::detach() {
  if (detached_) return;
  detached_ = true;
  closing_ = true;
  reliable_.clear();
  telemetry_.reset();
  session_->remove_client(this);
}

}  // namespace graspd::server
