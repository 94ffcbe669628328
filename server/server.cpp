#include "server/server.hpp"

#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <cstring>
#include <iostream>
#include <pthread.h>
#include <sched.h>
#include <thread>

#include "engine/model/model.hpp"
#include "server/foxglove.hpp"
#include "server/rest.hpp"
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

// One HTTP connection: reads requests, answers them, or hands the socket to a WsSession.
class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket&& socket, ServerContext& ctx) : stream_(std::move(socket)), ctx_(ctx) { ++ctx_.connections; }
  ~HttpSession() { --ctx_.connections; }
  void run() {
    net::dispatch(stream_.get_executor(), beast::bind_front_handler(&HttpSession::do_read, shared_from_this()));
  }

 private:
  void do_read() {
    parser_.emplace();
    parser_->body_limit(ctx_.config.max_body_bytes);
    parser_->header_limit(16 * 1024);
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buffer_, *parser_, beast::bind_front_handler(&HttpSession::on_read, shared_from_this()));
  }

  void on_read(beast::error_code ec, std::size_t) {
    if (ec == http::error::end_of_stream) return close();
    if (ec == http::error::body_limit) {
      StringRequest req;
      req.version(11);
      req.keep_alive(false);
      return send(error_response(req, 413, "too_large", "the body is larger than 65536 bytes"));
    }
    if (ec) return close();
    StringRequest req = parser_->release();
    if (websocket::is_upgrade(req)) return upgrade(std::move(req));
    send(handle(req));
  }

  StringResponse handle(const StringRequest& req) {
    const std::string target(req.target());
    if (target.rfind("/api/", 0) == 0 || target == "/api") {
      try {
        return handle_rest(ctx_, req);
      } catch (const std::exception& e) {
        return error_response(req, 500, "internal", e.what());
      }
    }
    if (req.method() != http::verb::get && req.method() != http::verb::head)
      return error_response(req, 405, "method_not_allowed", "static files: use GET");
    if (ctx_.config.web_dir.empty()) {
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
    StaticResult r = serve_static(ctx_.config.web_dir, target);
    StringResponse res{static_cast<http::status>(r.status), req.version()};
    res.set(http::field::server, "graspd");
    res.set(http::field::content_type, r.content_type);
    res.set("X-Content-Type-Options", "nosniff");
    res.keep_alive(req.keep_alive());
    if (req.method() != http::verb::head) res.body() = std::move(r.body);
    res.prepare_payload();
    return res;
  }

  void upgrade(StringRequest req) {
    const std::string target(req.target());
    const std::string path = target.substr(0, target.find('?'));
    // Origin allow-list.
    const auto origin = req.find(http::field::origin);
    if (origin != req.end() && !ctx_.origin_allowed(std::string(origin->value())))
      return reject(req, 403, "forbidden_origin", "Origin '" + std::string(origin->value()) + "' is not allowed");
    static const std::string pre = "/api/v1/sessions/", post = "/ws";
    if (path.rfind(pre, 0) != 0 || path.size() <= pre.size() + post.size() ||
        path.compare(path.size() - post.size(), post.size(), post) != 0)
      return reject(req, 404, "not_found", "WebSocket endpoint is /api/v1/sessions/{id}/ws");
    const std::string id = path.substr(pre.size(), path.size() - pre.size() - post.size());
    auto session = ctx_.sessions.find(id);
    if (!session) return reject(req, 404, "unknown_session", "session '" + id.substr(0, 40) + "' does not exist");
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

  void send(StringResponse res) {
    auto sp = std::make_shared<StringResponse>(std::move(res));
    const bool close_after = !sp->keep_alive();
    http::async_write(stream_, *sp, [self = shared_from_this(), sp, close_after](beast::error_code ec, std::size_t) {
      if (ec || close_after) return self->close();
      self->do_read();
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
        beast::error_code ignored;
        socket.close(ignored);
      } else {
        std::make_shared<HttpSession>(std::move(socket), ctx_)->run();
      }
    }
    if (acceptor_.is_open()) do_accept();
  }
  net::io_context& ioc_;
  tcp::acceptor acceptor_;
  ServerContext& ctx_;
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
    std::cerr << "graspd serve: refusing to listen on " << c.host
              << " without a token: pass --token T or set GRASPD_TOKEN (or bind 127.0.0.1)\n";
    return 2;
  }
  auto model = engine::load_model(o.scene_config.empty() ? engine::default_config_path() : o.scene_config);
  for (const auto& w : model->warnings) std::cerr << "warning: " << w << '\n';

  configure_admission(*model, o.capacity_file, c.manager);

  // The context outlives the io_context: handlers destroyed with the io_context still use it.
  auto ctx = std::make_unique<ServerContext>(c, model);
  net::io_context ioc(c.io_threads);
  beast::error_code ec;
  const auto address = net::ip::make_address(c.host == "localhost" ? "127.0.0.1" : c.host, ec);
  if (ec) {
    std::cerr << "graspd serve: --host " << c.host << " is not an IP address\n";
    return 2;
  }
  std::shared_ptr<Listener> listener;
  try {
    listener = std::make_shared<Listener>(ioc, tcp::endpoint(address, c.port), *ctx);
  } catch (const std::exception& e) {
    std::cerr << "graspd serve: cannot listen on " << c.host << ":" << c.port << ": " << e.what() << '\n';
    return 1;
  }
  ctx->config.port = listener->port();  // port 0: the chosen one (the Origin default uses it)
  listener->run();
  auto publisher = std::make_shared<Publisher>(ioc, *ctx);
  publisher->run();

  net::signal_set signals(ioc, SIGINT, SIGTERM);
  signals.async_wait([&](beast::error_code, int sig) {
    std::cout << "graspd serve: signal " << sig << ", shutting down" << std::endl;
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
        std::cerr << "warning: SCHED_FIFO for the io threads not granted (" << std::strerror(err)
                  << "); they run with ordinary scheduling\n";
    }
    ioc.run();
  };
  std::vector<std::thread> threads;
  for (int i = 1; i < c.io_threads; ++i) threads.emplace_back(run_io);
  run_io();
  for (auto& t : threads) t.join();
  ctx->sessions.stop_all();
  std::cout << "graspd serve: stopped" << std::endl;
  return 0;
}

}  // namespace graspd::server
