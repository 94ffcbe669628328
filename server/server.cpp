#include "server/server.hpp"

#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <array>
#include <cstring>
#include <iostream>
#include <pthread.h>
#include <sched.h>
#include <spdlog/spdlog.h>
#include <thread>

#include "engine/model/model.hpp"
#include "server/foxglove.hpp"
#include "server/http_request.hpp"
#include "server/rest.hpp"
#include "server/safe_text.hpp"
#include "server/telemetry_export.hpp"
#include "server/static_files.hpp"
#include "server/ws.hpp"

namespace graspd::server {

using nlohmann::json;

bool ServerContext::origin_allowed(const std::string& origin) const {
  if (!config.allowed_origins.empty()) {
    for (const auto& o : config.allowed_origins)
      if (o == "*" || o == origin) return true;
    return false;
  }
  const std::string port = std::to_string(config.port);
  return origin == "http://" + config.host + ":" + port || origin == "http://localhost:" + port ||
         origin == "http://127.0.0.1:" + port || origin == "http://[::1]:" + port;
}

int ServerContext::check_token(const std::string& presented, bool present) const {
  if (config.token.empty()) return 1;
  if (!present) return 0;
  // Constant-time comparison.
  unsigned diff = presented.size() == config.token.size() ? 0u : 1u;
  for (std::size_t i = 0; i < presented.size(); ++i)
    diff |= static_cast<unsigned>(presented[i] ^ config.token[i % config.token.size()]);
  return diff == 0 ? 1 : -1;
}

bool is_loopback(const std::string& host) {
  if (host == "localhost" || host == "::1") return true;
  beast::error_code ec;
  const auto a = net::ip::make_address(host, ec);
  return !ec && a.is_loopback();
}

namespace {

std::string query_value(const std::string& target, const std::string& key, bool& present) {
  present = false;
  const auto q = target.find('?');
  if (q == std::string::npos) return {};
  std::string query = target.substr(q + 1);
  std::size_t pos = 0;
  while (true) {
    const auto amp = query.find('&', pos);
    const std::string part = query.substr(pos, amp == std::string::npos ? std::string::npos : amp - pos);
    const auto eq = part.find('=');
    if (part.substr(0, eq) == key) {
      present = true;
      return eq == std::string::npos ? "" : part.substr(eq + 1);
    }
    if (amp == std::string::npos) return {};
    pos = amp + 1;
  }
}

// One HTTP connection: reads requests, answers them, or hands the socket to a WsSession. The
// header of each request must arrive within the header timeout (a few seconds: idle sockets do
// not hold connection slots), its body within 30 s. Whatever the parser refuses is answered
// (http_request.hpp) before the close; every answer is one access-log line.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket&& socket, ServerContext& ctx) : stream_(std::move(socket)), ctx_(ctx) {
    ++ctx_.connections;
    beast::error_code ec;
    const auto remote = stream_.socket().remote_endpoint(ec);
    remote_ = ec ? std::string("?") : remote.address().to_string() + ":" + std::to_string(remote.port());
  }
  ~HttpSession() { --ctx_.connections; }
  void run() {
    net::dispatch(stream_.get_executor(), beast::bind_front_handler(&HttpSession::do_read, shared_from_this()));
  }

 private:
  void do_read() {
    parser_.emplace();
    parser_->body_limit(ctx_.config.max_body_bytes);
    parser_->header_limit(kMaxHeaderBytes);
    // The first request's header within the header timeout (idle sockets do not hold slots);
    // a kept-alive connection waits for its next request as long as before (30 s), so that a
    // client reusing it (fetch pools connections for about 4 s) does not race the close.
    const double wait_s = requests_ == 0 ? ctx_.config.header_timeout_s : 30.0;
    ++requests_;
    stream_.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(wait_s)));
    http::async_read_header(stream_, buffer_, *parser_,
                            beast::bind_front_handler(&HttpSession::on_header, shared_from_this()));
  }

  void on_header(beast::error_code ec, std::size_t) {
    if (ec) return on_read_error(ec);
    started_ = std::chrono::steady_clock::now();
    if (auto refused = refuse_version(parser_->get())) return send_refusal(std::move(*refused));
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
  }

  void on_read_error(beast::error_code ec) {
    if (ec == http::error::end_of_stream || ec == net::error::eof || ec == net::error::connection_reset ||
        ec == net::error::operation_aborted)
      return close();
    // The header (or the body) did not arrive in time: the stream has closed the socket already.
    if (ec == beast::error::timeout) return close();
    const auto data = buffer_.data();
    const std::string_view buffered(static_cast<const char*>(data.data()), data.size());
    send_refusal(refusal_for_parse_error(ec, buffered, ctx_.config.max_body_bytes));
  }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec) return on_read_error(ec);
    StringRequest req = parser_->release();
    method_ = std::string(req.method_string());
    target_ = std::string(req.target());
    if (websocket::is_upgrade(req)) {
      try {
        return upgrade(std::move(req));
      } catch (const std::exception& e) {  // the io boundary: an answer and a log line
        spdlog::error("upgrade {}: {}", printable(target_), e.what());
        return send_refusal(error_response(refusal_request(), 500, "internal", "the upgrade failed (logged)"));
      }
    }
    try {
      if (auto exported = match_telemetry_export(ctx_, req)) {
        if (auto* res = std::get_if<StringResponse>(&*exported)) return send(std::move(*res));
        return stream_export(std::move(std::get<std::unique_ptr<TelemetryExport>>(*exported)), req);
      }
    } catch (const std::exception& e) {  // the io boundary: an answer and a log line
      spdlog::error("export {}: {}", printable(target_), e.what());
      return send(error_response(req, 500, "internal", "the export failed (logged)"));
    }
    send(answer_request(ctx_, req));
  }

  // A telemetry export: the header, then one HTTP chunk per block of rows, each written before
  // the next is formatted (telemetry_export.hpp).
  void stream_export(std::unique_ptr<TelemetryExport> exported, const StringRequest& req) {
    export_ = std::move(exported);
    export_keep_alive_ = req.keep_alive();
    export_bytes_ = 0;
    auto res = std::make_shared<http::response<http::empty_body>>(http::status::ok, req.version());
    res->set(http::field::server, "graspd");
    res->set(http::field::content_type, export_->content_type());
    res->set(http::field::cache_control, "no-store");
    res->chunked(true);
    res->keep_alive(req.keep_alive());
    auto sr = std::make_shared<http::response_serializer<http::empty_body>>(*res);
    stream_.expires_after(std::chrono::seconds(30));
    http::async_write_header(stream_, *sr, [self = shared_from_this(), res, sr](beast::error_code ec, std::size_t) {
      if (ec) return self->end_export(false);
      self->write_export_chunk();
    });
  }

  void write_export_chunk() {
    std::optional<std::string> piece;
    try {
      piece = export_->next_chunk();
    } catch (const std::exception& e) {  // mid-stream: the status is sent, so the connection is dropped
      spdlog::error("export {}: {}", printable(target_), e.what());
      return end_export(false);
    }
    stream_.expires_after(std::chrono::seconds(30));
    if (!piece) {
      return net::async_write(stream_, http::make_chunk_last(), [self = shared_from_this()](beast::error_code ec, std::size_t) {
        self->end_export(!ec);
      });
    }
    export_chunk_ = std::move(*piece);
    export_bytes_ += export_chunk_.size();
    if (export_chunk_.empty()) return net::post(stream_.get_executor(), beast::bind_front_handler(&HttpSession::write_export_chunk, shared_from_this()));
    net::async_write(stream_, http::make_chunk(net::buffer(export_chunk_)), [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return self->end_export(false);
      self->write_export_chunk();
    });
  }

  void end_export(bool complete) {
    log_access(complete ? 200 : 499, export_bytes_);
    export_.reset();
    export_chunk_.clear();
    export_chunk_.shrink_to_fit();
    if (!complete) return close();
    if (!export_keep_alive_) return linger_close();
    do_read();
  }

  static StringRequest refusal_request() {
    StringRequest req;
    req.version(11);
    req.keep_alive(false);
    return req;
  }

  void send_refusal(StringResponse res) {
    res.keep_alive(false);
    if (method_.empty() && parser_ && parser_->is_header_done()) {
      method_ = std::string(parser_->get().method_string());
      target_ = std::string(parser_->get().target());
    }
    send(std::move(res));
  }

  void upgrade(StringRequest req) {
    const std::string target(req.target());
    const std::string path = target.substr(0, target.find('?'));
    // Origin allow-list.
    const auto origin = req.find(http::field::origin);
    if (origin != req.end() && !ctx_.origin_allowed(std::string(origin->value())))
      return reject(req, 403, "forbidden_origin", "Origin '" + printable(origin->value(), 100) + "' is not allowed");
    static const std::string pre = "/api/v1/sessions/", post = "/ws";
    if (path.rfind(pre, 0) != 0 || path.size() <= pre.size() + post.size() ||
        path.compare(path.size() - post.size(), post.size(), post) != 0)
      return reject(req, 404, "not_found", "WebSocket endpoint is /api/v1/sessions/{id}/ws");
    const std::string id = path.substr(pre.size(), path.size() - pre.size() - post.size());
    auto session = ctx_.sessions.find(id);
    if (!session) return reject(req, 404, "unknown_session", "session '" + printable(id, 40) + "' does not exist");
    // Token: header, subprotocol graspd.token.T, or ?token=T.
    std::string token, subprotocol;
    bool present = false;
    if (auto [t, p] = bearer_token(req); p) token = t, present = true;
    const auto protos = req.find(http::field::sec_websocket_protocol);
    bool offers_v1 = false, offers_foxglove = false;
    if (protos != req.end()) {
      std::string list(protos->value());
      std::size_t pos = 0;
      while (pos < list.size()) {
        auto comma = list.find(',', pos);
        std::string item = list.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
        while (!item.empty() && item.front() == ' ') item.erase(0, 1);
        while (!item.empty() && item.back() == ' ') item.pop_back();
        if (item.rfind("graspd.token.", 0) == 0) {
          token = item.substr(13), present = true;
          subprotocol = item;
        }
        if (item == "graspd.v1") offers_v1 = true;
        if (item == FoxgloveSession::kSubprotocol) offers_foxglove = true;
        if (comma == std::string::npos) break;
        pos = comma + 1;
      }
    }
    if (offers_v1) subprotocol = "graspd.v1";
    bool qp = false;
    const std::string qt = query_value(target, "token", qp);
    if (qp) token = qt, present = true;
    const int ok = ctx_.check_token(token, present);
    if (ok < 0) return reject(req, 401, "unauthorized", "the token is wrong");
    if (ctx_.connections.load() > ctx_.config.max_connections)
      return reject(req, 503, "capacity", "too many connections");
    log_access(101, 0);
    if (offers_foxglove) {  // the Foxglove WebSocket protocol (server/foxglove.hpp); ?rate_hz=N for the state
      bool rp = false;
      const std::string rate = query_value(target, "rate_hz", rp);
      char* end = nullptr;
      const double rate_hz = rp ? std::strtod(rate.c_str(), &end) : 50.0;
      if (rp && (end == rate.c_str() || !(rate_hz >= 1 && rate_hz <= 1000)))
        return reject(req, 400, "out_of_range", "rate_hz must be a number in [1, 1000]");
      std::make_shared<FoxgloveSession>(stream_.release_socket(), ctx_, session, ok == 1, rate_hz)->run(std::move(req));
      return;
    }
    auto ws = std::make_shared<WsSession>(stream_.release_socket(), ctx_, session, ok == 1, subprotocol);
    ws->run(std::move(req));
  }

  void reject(const StringRequest& req, unsigned status, const std::string& code, const std::string& message) {
    auto res = error_response(req, status, code, message);
    res.keep_alive(false);
    send(std::move(res));
  }

  void log_access(unsigned status, std::size_t bytes) {
    const double ms = method_.empty() ? 0.0
                                      : std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started_).count();
    spdlog::info("access {} \"{} {}\" {} {} {:.1f}ms", remote_, method_.empty() ? "-" : printable(method_, 20),
                 target_.empty() ? "-" : printable(target_, 200), status, bytes, ms);
    method_.clear();
    target_.clear();
  }

  void send(StringResponse res) {
    auto sp = std::make_shared<StringResponse>(std::move(res));
    const bool close_after = !sp->keep_alive();
    log_access(sp->result_int(), sp->body().size());
    stream_.expires_after(std::chrono::seconds(30));
    http::async_write(stream_, *sp, [self = shared_from_this(), sp, close_after](beast::error_code ec, std::size_t) {
      if (ec) return self->close();
      if (close_after) return self->linger_close();
      self->do_read();
    });
  }

  // After an answer that closes: stop sending, then read and drop what the client still sends
  // for up to a second, so that the close does not reset the connection before the client has
  // read the answer.
  void linger_close() {
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    stream_.expires_after(std::chrono::seconds(1));
    drain();
  }
  void drain() {
    stream_.async_read_some(net::buffer(drain_buffer_), [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (!ec) self->drain();
    });
  }

  void close() {
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
  }

  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  ServerContext& ctx_;
  std::optional<http::request_parser<http::string_body>> parser_;
  std::string remote_, method_, target_;
  std::chrono::steady_clock::time_point started_;
  std::uint64_t requests_ = 0;  ///< requests read on this connection
  std::array<char, 4096> drain_buffer_{};
  std::unique_ptr<TelemetryExport> export_;
  std::string export_chunk_;
  std::size_t export_bytes_ = 0;
  bool export_keep_alive_ = false;
};

// Answers a connection beyond the cap with 503 and Retry-After instead of a silent close, then
// drops it (at most 1 s later). Holds no connection slot; beyond kMaxRefusing at once, extra
// sockets are closed at once (each holds a file descriptor).
class Refuser : public std::enable_shared_from_this<Refuser> {
 public:
  static constexpr int kMaxRefusing = 64;
  Refuser(tcp::socket&& socket, ServerContext& ctx) : stream_(std::move(socket)), ctx_(ctx) { ++ctx_.refusing; }
  ~Refuser() { --ctx_.refusing; }
  void run() {
    StringRequest req;
    req.version(11);
    req.keep_alive(false);
    res_ = error_response(req, 503, "capacity",
                          "the server has " + std::to_string(ctx_.config.max_connections) + " connections open; retry shortly");
    res_.set(http::field::retry_after, "1");
    res_.keep_alive(false);
    res_.prepare_payload();
    stream_.expires_after(std::chrono::seconds(1));
    http::async_write(stream_, res_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (ec) return;
      beast::error_code ignored;
      self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
      self->drain();
    });
  }

 private:
  void drain() {
    stream_.async_read_some(net::buffer(buf_), [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (!ec) self->drain();
    });
  }
  beast::tcp_stream stream_;
  ServerContext& ctx_;
  StringResponse res_;
  std::array<char, 2048> buf_{};
};

class Listener : public std::enable_shared_from_this<Listener> {
 public:
  Listener(net::io_context& ioc, tcp::endpoint endpoint, ServerContext& ctx)
      : ioc_(ioc), acceptor_(net::make_strand(ioc)), ctx_(ctx) {
    acceptor_.open(endpoint.protocol());
    acceptor_.set_option(net::socket_base::reuse_address(true));
    acceptor_.bind(endpoint);
    acceptor_.listen(net::socket_base::max_listen_connections);
  }
  unsigned short port() const { return acceptor_.local_endpoint().port(); }
  void run() { do_accept(); }
  void stop() {
    net::post(acceptor_.get_executor(), [self = shared_from_this()] {
      beast::error_code ec;
      self->acceptor_.close(ec);
    });
  }

 private:
  void do_accept() {
    acceptor_.async_accept(net::make_strand(ioc_), beast::bind_front_handler(&Listener::on_accept, shared_from_this()));
  }
  void on_accept(beast::error_code ec, tcp::socket socket) {
    if (ec == net::error::operation_aborted) return;
    if (!ec) {
      if (ctx_.connections.load() >= ctx_.config.max_connections) {
        if (ctx_.refusing.load() < Refuser::kMaxRefusing) {
          std::make_shared<Refuser>(std::move(socket), ctx_)->run();
        } else {
          beast::error_code ignored;
          socket.close(ignored);
        }
        if (!warned_full_) spdlog::warn("the connection cap ({}) is reached: new connections get 503", ctx_.config.max_connections);
        warned_full_ = true;
      } else {
        warned_full_ = false;
        std::make_shared<HttpSession>(std::move(socket), ctx_)->run();
      }
    }
    if (acceptor_.is_open()) do_accept();
  }
  net::io_context& ioc_;
  tcp::acceptor acceptor_;
  ServerContext& ctx_;
  bool warned_full_ = false;
};

// Moves loop output to the clients: every publish period, per session, drains the loop's rows
// and events, builds each frame once and offers it to the clients that are due.
class Publisher : public std::enable_shared_from_this<Publisher> {
 public:
  Publisher(net::io_context& ioc, ServerContext& ctx) : timer_(net::make_strand(ioc)), ctx_(ctx) {}
  void run() {
    next_ = std::chrono::steady_clock::now();
    schedule();
  }
  void stop() {
    net::post(timer_.get_executor(), [self = shared_from_this()] {
      self->stopped_ = true;
      self->timer_.cancel();
    });
  }

 private:
  void schedule() {
    next_ += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / ctx_.config.publish_rate_hz));
    const auto now = std::chrono::steady_clock::now();
    if (next_ < now) next_ = now;
    // Wake just after a loop tick of the session with the most telemetry clients has published
    // (its loop publishes every 1 ms from loop_phase_wall_ns_ on): its frames then carry a
    // snapshot a fraction of a millisecond old instead of up to a whole period.
    if (loop_phase_wall_ns_ > 0) {
      constexpr std::int64_t kLoopPeriodNs = 1000000, kAfterPublishNs = 150000;
      const std::int64_t at = std::chrono::duration_cast<std::chrono::nanoseconds>(next_.time_since_epoch()).count();
      const std::int64_t offset = ((at - loop_phase_wall_ns_ - kAfterPublishNs) % kLoopPeriodNs + kLoopPeriodNs) % kLoopPeriodNs;
      // To the nearest such instant (the mean publish rate stays), never into the past.
      if (offset > kLoopPeriodNs / 2 || next_ - std::chrono::nanoseconds(offset) < now)
        next_ += std::chrono::nanoseconds(kLoopPeriodNs - offset);
      else
        next_ -= std::chrono::nanoseconds(offset);
    }
    timer_.expires_at(next_);
    wait();
  }

  void wait() {
    timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
      if (ec || self->stopped_) return;
      if (self->defer_for_fresh_snapshot()) return;
      self->tick();
      self->schedule();
    });
  }

  // The phase above is that of an earlier tick; when this tick's loop step ran long, its snapshot
  // is not out yet at the wake-up and the frames would carry the previous one (up to 1.2 ms old).
  // Then wait once for the next one, due 1 ms after the newest (30 us of slack). A loop that is
  // paused still publishes every tick; one that is stalled (no snapshot for over 1 ms) is not
  // waited for.
  bool defer_for_fresh_snapshot() {
    if (deferred_) {
      deferred_ = false;
      return false;
    }
    const auto s = phase_session_.lock();
    if (!s) return false;
    const std::int64_t newest_ns = s->snapshot_wall_ns();
    if (newest_ns <= 0) return false;
    constexpr std::int64_t kFreshNs = 350000, kLoopPeriodNs = 1000000, kSlackNs = 30000;
    const std::int64_t now_ns = ServerSession::now_ns();
    const std::int64_t due_ns = newest_ns + kLoopPeriodNs + kSlackNs;
    if (now_ns - newest_ns <= kFreshNs || due_ns <= now_ns) return false;
    deferred_ = true;
    timer_.expires_at(std::chrono::steady_clock::time_point(
        std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::nanoseconds(due_ns))));
    wait();
    return true;
  }

  void tick() {
    const double now_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - ctx_.started).count();
    if (now_s >= next_expiry_s_) {
      next_expiry_s_ = now_s + 1.0;
      ctx_.sessions.expire_idle();
    }
    std::size_t phase_clients = 0;
    std::int64_t phase_wall_ns = 0;
    std::shared_ptr<ServerSession> phase_session;
    for (const auto& s : ctx_.sessions.list()) {
      const auto events = s->pump();
      const auto clients = s->clients();
      if (clients.empty()) continue;
      Frame telemetry, timing;
      std::int64_t wall_ns = 0, pickup_ns = 0;
      std::vector<Frame> event_frames;
      for (const auto& [seq, e] : events) {
        json j = event_json(e, seq);
        j["op"] = "event";
        event_frames.push_back(std::make_shared<const std::string>(j.dump()));
      }
      std::optional<engine::Snapshot> snap;
      for (const auto& c : clients) {
        if (c->events_subscribed.load())
          for (const auto& f : event_frames) c->offer_reliable(f);
        const double rate = c->telemetry_rate_hz.load();
        if (rate > 0 && now_s >= c->next_telemetry_s) {
          c->next_telemetry_s = std::max(c->next_telemetry_s + 1.0 / rate, now_s - 0.5 / rate);
          if (!telemetry) {
            if (!snap) snap = s->latest();
            pickup_ns = ServerSession::now_ns();
            telemetry = std::make_shared<const std::string>(telemetry_frame(*s->model, *snap, ++s->telemetry_seq));
            wall_ns = snap->wall_ns;
            if (clients.size() >= phase_clients) phase_clients = clients.size(), phase_wall_ns = wall_ns, phase_session = s;
          }
          c->offer_telemetry(telemetry, wall_ns, pickup_ns);
        }
        const double trate = c->timing_rate_hz.load();
        if (trate > 0 && now_s >= c->next_timing_s) {
          c->next_timing_s = std::max(c->next_timing_s + 1.0 / trate, now_s - 0.5 / trate);
          if (!timing) {
            if (!snap) snap = s->latest();
            timing = std::make_shared<const std::string>(timing_frame(*snap));
          }
          c->offer_timing(timing);
        }
        if (rate > 0 && now_s >= c->next_status_s) {
          c->next_status_s = now_s + 1.0;
          json st = {{"op", "status"},
                     {"telemetry_sent", c->telemetry_sent.load()},
                     {"telemetry_dropped", c->telemetry_dropped.load()}};
          c->offer_reliable(std::make_shared<const std::string>(st.dump()));
        }
      }
    }
    // Kept from the last tick that built a frame (the loop's phase is fixed by its deadlines);
    // dropped with the session.
    if (phase_session) {
      loop_phase_wall_ns_ = phase_wall_ns;
      phase_session_ = phase_session;
    } else if (phase_session_.expired()) {
      loop_phase_wall_ns_ = 0;
    }
  }

  net::steady_timer timer_;
  ServerContext& ctx_;
  std::chrono::steady_clock::time_point next_;
  double next_expiry_s_ = 0;
  bool stopped_ = false;
  bool deferred_ = false;                    ///< this wake-up already waited for a fresh snapshot
  std::weak_ptr<ServerSession> phase_session_;  ///< the session whose phase the wake-ups follow
  std::int64_t loop_phase_wall_ns_ = 0;  ///< wall_ns of a recent snapshot (steady clock), 0: none
};

}  // namespace

int serve(ServeOptions o) {
  ServerConfig& c = o.config;
  if (!is_loopback(c.host) && c.token.empty()) {
    spdlog::error("graspd serve: refusing to listen on {} without a token: pass --token T or set GRASPD_TOKEN (or bind 127.0.0.1)", c.host);
    return 2;
  }
  auto model = engine::load_model(o.scene_config.empty() ? engine::default_config_path() : o.scene_config, o.limits);
  for (const auto& w : model->warnings) spdlog::warn("{}", w);  // once per asset: the scene loads once

  configure_admission(*model, o.capacity_file, c.manager);

  // The context outlives the io_context: handlers destroyed with the io_context still use it.
  auto ctx = std::make_unique<ServerContext>(c, model);
  net::io_context ioc(c.io_threads);
  beast::error_code ec;
  const auto address = net::ip::make_address(c.host == "localhost" ? "127.0.0.1" : c.host, ec);
  if (ec) {
    spdlog::error("graspd serve: --host {} is not an IP address", c.host);
    return 2;
  }
  std::shared_ptr<Listener> listener;
  try {
    listener = std::make_shared<Listener>(ioc, tcp::endpoint(address, c.port), *ctx);
  } catch (const std::exception& e) {
    spdlog::error("graspd serve: cannot listen on {}:{}: {}", c.host, c.port, e.what());
    return 1;
  }
  ctx->config.port = listener->port();  // port 0: the chosen one (the Origin default uses it)
  listener->run();
  auto publisher = std::make_shared<Publisher>(ioc, *ctx);
  publisher->run();

  net::signal_set signals(ioc, SIGINT, SIGTERM);
  signals.async_wait([&](beast::error_code, int sig) {
    spdlog::info("graspd serve: signal {}, shutting down", sig);
    listener->stop();
    publisher->stop();
    for (const auto& s : ctx->sessions.list())
      for (const auto& cl : s->clients()) cl->close_with("the server is shutting down");
    ctx->sessions.stop_all();
    // Give the close frames a moment, then stop.
    auto t = std::make_shared<net::steady_timer>(ioc, std::chrono::milliseconds(200));
    t->async_wait([&ioc, t](beast::error_code) { ioc.stop(); });
  });

  const std::string shown = c.host.find(':') != std::string::npos ? "[" + c.host + "]" : c.host;
  std::cout << "graspd serve: listening on http://" << shown << ":" << ctx->config.port << "/ (API at /api/v1"
            << (c.token.empty() ? "" : ", token required for control") << ")" << std::endl;

  // --realtime-io: the io threads under SCHED_FIFO below the loops. Under ordinary scheduling the
  // publisher's wake-up and the 20 clients' socket writes waited behind the other processes for
  // milliseconds (telemetry p99 2-3 ms at load 2 on 2 cores; 0.6 ms with this).
  const int io_priority = c.io_realtime_priority;
  auto run_io = [&ioc, io_priority] {
    if (io_priority > 0) {
      sched_param sp{};
      sp.sched_priority = io_priority;
      if (const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp); err != 0)
        spdlog::warn("SCHED_FIFO for the io threads not granted ({}); they run with ordinary scheduling", std::strerror(err));
    }
    ioc.run();
  };
  std::vector<std::thread> threads;
  for (int i = 1; i < c.io_threads; ++i) threads.emplace_back(run_io);
  run_io();
  for (auto& t : threads) t.join();
  ctx->sessions.stop_all();
  spdlog::info("graspd serve: stopped");
  return 0;
}

}  // namespace graspd::server
