// One WebSocket client of one session: a read loop that turns messages into commands and
// subscriptions, and a write queue with one write in flight. Telemetry keeps only the newest
// frame (stale ones are dropped and counted); events and replies are reliable, in a bounded
// queue: a client that cannot keep up is disconnected with a reason.
#pragma once

#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <deque>
#include <memory>
#include <string>

#include "server/context.hpp"

namespace graspd::server {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

using Frame = std::shared_ptr<const std::string>;

class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket&& socket, ServerContext& ctx, std::shared_ptr<ServerSession> session, bool control,
            std::string subprotocol);
  ~WsSession();

  /// Accepts the upgrade request and starts reading.
  void run(http::request<http::string_body> request);

  // Called by the publisher from any thread; the work is posted to this client's strand.
  /// `pickup_ns`: when the publisher took the snapshot (steady clock), for the second latency figure.
  void offer_telemetry(Frame frame, std::int64_t snapshot_wall_ns, std::int64_t pickup_ns = 0);
  void offer_timing(Frame frame);  ///< newest-only, like telemetry
  void offer_reliable(Frame message);
  void close_with(std::string reason);

  // Subscriptions: written on the strand, read by the publisher.
  std::atomic<double> telemetry_rate_hz{0}, timing_rate_hz{0};
  std::atomic<bool> events_subscribed{false};
  // Publisher-only scheduling.
  double next_telemetry_s = 0, next_timing_s = 0, next_status_s = 0;
  std::atomic<std::uint64_t> telemetry_sent{0}, telemetry_dropped{0};

 private:
  void on_accept(beast::error_code ec);
  void do_read();
  void on_read(beast::error_code ec, std::size_t bytes);
  void handle_text(const std::string& text);
  void reply(nlohmann::json message);
  void reply_error(const nlohmann::json& id, const std::string& code, const std::string& message);
  void enqueue_reliable(Frame message);
  void enqueue_telemetry(Frame frame, std::int64_t wall_ns, std::int64_t pickup_ns);
  void maybe_write();
  void on_write(beast::error_code ec, std::size_t bytes);
  void fail(std::string reason);
  void detach();

  websocket::stream<beast::tcp_stream> ws_;
  ServerContext& ctx_;
  std::shared_ptr<ServerSession> session_;
  const bool control_;
  const std::string subprotocol_;
  beast::flat_buffer buffer_;
  std::deque<Frame> reliable_;
  Frame telemetry_, timing_;
  std::int64_t telemetry_wall_ns_ = 0, telemetry_pickup_ns_ = 0;
  Frame writing_frame_;
  bool writing_is_telemetry_ = false;
  std::int64_t writing_wall_ns_ = 0, writing_pickup_ns_ = 0;
  bool writing_ = false, closing_ = false, accepted_ = false, detached_ = false;
  std::string close_reason_;
  double tokens_;
  std::chrono::steady_clock::time_point last_refill_;
};

}  // namespace graspd::server
