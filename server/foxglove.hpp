// The Foxglove WebSocket protocol (subprotocol `foxglove.websocket.v1`,
// https://github.com/foxglove/ws-protocol/blob/main/docs/spec.md) on a session's WebSocket
// endpoint: Foxglove and Lichtblick connect to a live session and plot it with no code of ours.
//   channels (JSON encoding, JSON Schema): /graspd/state (the recording's columns),
//   /graspd/evaluation (eps and its components), /joint_states, /scene (foxglove.SceneUpdate:
//   robot links, object (true and estimated), pads with their normals and forces, table),
//   /graspd/events;
//   capabilities: time (binary time messages on the session's clock), parameters and
//   parametersSubscribe (the session's graspd parameters; setting them needs the token).
// The state and evaluation channels go at the rate asked in the URL (`?rate_hz=N`, 1..1000,
// default 50; 1000: every tick); joint states at up to 50 Hz, the scene at up to 20 Hz. A slow
// client loses its oldest data frames first, with a warning status.
#pragma once

#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <deque>
#include <map>
#include <memory>
#include <set>
#include <string>

#include "server/context.hpp"

namespace graspd::server {

class FoxgloveSession : public std::enable_shared_from_this<FoxgloveSession> {
 public:
  /// `control`: the token was given (setParameters allowed). `rate_hz`: the state channels' rate.
  FoxgloveSession(boost::asio::ip::tcp::socket&& socket, ServerContext& ctx, std::shared_ptr<ServerSession> session,
                  bool control, double rate_hz);
  ~FoxgloveSession();

  /// Accepts the upgrade (answering foxglove.websocket.v1), sends serverInfo and advertise.
  void run(boost::beast::http::request<boost::beast::http::string_body> request);

  static constexpr const char* kSubprotocol = "foxglove.websocket.v1";

 private:
  struct Out {
    std::shared_ptr<const std::string> bytes;
    bool binary = false;
    bool data = false;  // droppable (message data), else control
  };
  void on_accept(boost::beast::error_code ec);
  void do_read();
  void on_read(boost::beast::error_code ec, std::size_t bytes);
  void handle_text(const std::string& text);
  void subscribe(const nlohmann::json& m);
  void unsubscribe(const nlohmann::json& m);
  void get_parameters(const nlohmann::json& m);
  void set_parameters(const nlohmann::json& m);
  void send_parameters(const std::vector<std::string>& names, const nlohmann::json& id);
  void status(int level, const std::string& message);
  void send_json(const nlohmann::json& j);
  void send_data(std::uint32_t channel, std::uint64_t t_ns, const std::string& payload);
  void enqueue(Out out);
  void maybe_write();
  void schedule();
  void tick();
  void publish_rows();
  void publish_snapshot(bool joints, bool scene);
  std::uint64_t stamp_ns(double t_s) const;
  void close();

  boost::beast::websocket::stream<boost::beast::tcp_stream> ws_;
  boost::asio::steady_timer timer_;
  ServerContext& ctx_;
  std::shared_ptr<ServerSession> session_;
  const bool control_;
  const double rate_hz_;
  std::string http_base_;  // http://host:port, for mesh URLs
  boost::beast::flat_buffer buffer_;
  std::deque<Out> queue_;
  bool writing_ = false, closed_ = false;
  std::map<std::uint32_t, std::uint32_t> subscriptions_;  // subscription id -> channel id
  std::set<std::string> param_subscriptions_;
  bool all_params_subscribed_ = false;
  engine::Params last_params_;
  std::uint64_t rows_seen_ = 0, events_seen_ = 0;
  std::uint64_t dropped_ = 0, dropped_reported_ = 0;
  std::uint64_t time_base_ns_ = 0;
  int ticks_ = 0;
  std::vector<double> rows_;
};

/// The foxglove.SceneUpdate of a snapshot (JSON): links, object, pads, table, all in "world".
nlohmann::json foxglove_scene_update(const engine::Model& model, int object, const engine::Snapshot& snapshot,
                                     std::uint64_t t_ns, const std::string& http_base);

}  // namespace graspd::server
