#include "server/foxglove.hpp"

#include "server/safe_text.hpp"

#include <boost/asio/post.hpp>
#include <cmath>
#include <cstdio>

#include "engine/kinematics/kinematics.hpp"
#include "engine/recording/session_mcap.hpp"

namespace graspd::server {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using nlohmann::json;
using namespace graspd::engine;

namespace {

// Channel ids (advertised once; the protocol lets ids be reused only for the same channel).
enum Channel : std::uint32_t { kState = 1, kEvaluation = 2, kJoints = 3, kScene = 4, kEvents = 5 };
constexpr std::size_t kMaxQueuedData = 256;     // data frames per client before the oldest go
constexpr std::size_t kMaxQueuedControl = 1024;  // control messages before a disconnect
constexpr double kTickHz = 50.0, kSceneHz = 20.0;

json vec3(const Vec3& v) { return {{"x", v.x()}, {"y", v.y()}, {"z", v.z()}}; }

json pose_of(const Pose& p) {
  const Eigen::Quaterniond q(p.rotation);
  return {{"position", vec3(p.translation_m)}, {"orientation", {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}}}};
}

Pose to_pose(const PoseValues& v) {
  const Eigen::Quaterniond q(v.quaternion_wxyz[0], v.quaternion_wxyz[1], v.quaternion_wxyz[2], v.quaternion_wxyz[3]);
  return {q.normalized().toRotationMatrix(), Vec3(v.position_m[0], v.position_m[1], v.position_m[2])};
}

json color(double r, double g, double b, double a = 1.0) { return {{"r", r}, {"g", g}, {"b", b}, {"a", a}}; }

json color_hex(const std::string& hex, double a) {
  if (hex.size() != 7 || hex[0] != '#') return color(0.8, 0.55, 0.24, a);
  auto c = [&](int i) { return std::stoi(hex.substr(static_cast<std::size_t>(i), 2), nullptr, 16) / 255.0; };
  return color(c(1), c(3), c(5), a);
}

json timestamp(std::uint64_t t_ns) { return {{"sec", t_ns / 1000000000ull}, {"nsec", t_ns % 1000000000ull}}; }

/// An entity with empty primitive lists (Foxglove expects every list).
json entity(const std::string& id, std::uint64_t t_ns) {
  json e = {{"timestamp", timestamp(t_ns)}, {"frame_id", "world"}, {"id", id},
            {"lifetime", {{"sec", 0}, {"nsec", 0}}}, {"frame_locked", false}, {"metadata", json::array()}};
  for (const char* k : {"arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"}) e[k] = json::array();
  return e;
}

/// Adds a shape placed at `world_T_shape` to `e` as primitives (hulls as triangle lists).
void add_shape(json& e, const Shape& shape, const Pose& world_T_shape, const json& c) {
  std::visit(
      [&](const auto& s) {
        using S = std::decay_t<decltype(s)>;
        const json pose = pose_of(world_T_shape);
        if constexpr (std::is_same_v<S, Sphere>) {
          e["spheres"].push_back({{"pose", pose}, {"size", vec3(Vec3::Constant(2 * s.radius_m))}, {"color", c}});
        } else if constexpr (std::is_same_v<S, Ellipsoid>) {
          e["spheres"].push_back({{"pose", pose}, {"size", vec3(2 * s.radii_m)}, {"color", c}});
        } else if constexpr (std::is_same_v<S, Box>) {
          e["cubes"].push_back({{"pose", pose}, {"size", vec3(2 * s.half_extents_m)}, {"color", c}});
        } else if constexpr (std::is_same_v<S, Cylinder> || std::is_same_v<S, Capsule>) {
          e["cylinders"].push_back({{"pose", pose}, {"size", vec3(Vec3(2 * s.radius_m, 2 * s.radius_m, 2 * s.half_length_m))},
                                    {"bottom_scale", 1}, {"top_scale", 1}, {"color", c}});
          if constexpr (std::is_same_v<S, Capsule>)
            for (double z : {-s.half_length_m, s.half_length_m})
              e["spheres"].push_back({{"pose", pose_of(world_T_shape * Pose::from_translation(Vec3(0, 0, z)))},
                                      {"size", vec3(Vec3::Constant(2 * s.radius_m))}, {"color", c}});
        } else if constexpr (std::is_same_v<S, ConvexHull>) {
          json points = json::array();
          for (const auto& t : s.triangles)
            for (int k = 0; k < 3; ++k) points.push_back(vec3(s.vertices_m[static_cast<std::size_t>(t[k])]));
          e["triangles"].push_back({{"pose", pose}, {"points", points}, {"color", c}, {"colors", json::array()},
                                    {"indices", json::array()}});
        }
      },
      shape);
}

/// A rotation taking +x (the arrow's axis in Foxglove) onto the unit vector `n`.
Mat3 x_onto(const Vec3& n) {
  return Eigen::Quaterniond::FromTwoVectors(Vec3::UnitX(), n.normalized()).toRotationMatrix();
}

json links_entity(const Model& model, const Snapshot& s, std::uint64_t t_ns, const std::string& http_base) {
  json e = entity("robot", t_ns);
  const json grey = color(0.7, 0.72, 0.75);
  for (std::size_t l = 0; l < model.robot.links.size() && l < s.world_T_link.size(); ++l) {
    const Pose world_T_link = to_pose(s.world_T_link[l]);
    const auto& visuals = model.robot.links[l].visuals;
    for (std::size_t v = 0; v < visuals.size(); ++v) {
      const Pose world_T_geometry = world_T_link * visuals[v].link_T_geometry;
      if (!visuals[v].mesh_path.empty() && !http_base.empty()) {
        e["models"].push_back({{"pose", pose_of(world_T_geometry)}, {"scale", vec3(visuals[v].mesh_scale)},
                               {"color", grey}, {"override_color", false},
                               {"url", http_base + "/api/v1/meshes/links/" + std::to_string(l) + "/" + std::to_string(v)},
                               {"media_type", ""}, {"data", ""}});
      } else {
        add_shape(e, visuals[v].shape, world_T_geometry, grey);
      }
    }
  }
  return e;
}

json pads_entity(const Model& model, const Snapshot& s, std::uint64_t t_ns) {
  json e = entity("pads", t_ns);
  for (std::size_t k = 0; k < model.hand.pads.size(); ++k) {
    const PadModel& pad = model.hand.pads[k];
    if (pad.link < 0 || static_cast<std::size_t>(pad.link) >= s.world_T_link.size()) continue;
    const Pose world_T_link = to_pose(s.world_T_link[static_cast<std::size_t>(pad.link)]);
    const Vec3 x = world_T_link * pad.position_link_m, n = world_T_link.rotation * pad.normal_link;
    const bool touching = k < s.pad_touching.size() && s.pad_touching[k] != 0;
    const double force = k < s.pad_force_N.size() ? s.pad_force_N[k] : 0.0;
    const json c = touching ? color(0.2, 0.85, 0.3) : color(0.3, 0.45, 0.9);
    e["spheres"].push_back({{"pose", pose_of(Pose{Mat3::Identity(), x})}, {"size", vec3(Vec3::Constant(2 * pad.radius_m))},
                            {"color", c}});
    // The pad's normal, 2 cm plus 1 cm per newton pressed.
    const double length = 0.02 + 0.01 * std::clamp(force, 0.0, 20.0);
    e["arrows"].push_back({{"pose", pose_of(Pose{x_onto(n), x})}, {"shaft_length", length * 0.8}, {"shaft_diameter", 0.002},
                           {"head_length", length * 0.2}, {"head_diameter", 0.005}, {"color", c}});
    e["texts"].push_back({{"pose", pose_of(Pose{Mat3::Identity(), x + 0.015 * n})}, {"billboard", true}, {"font_size", 12},
                          {"scale_invariant", true}, {"color", color(1, 1, 1)},
                          {"text", pad.name + (touching ? " " + std::to_string(static_cast<int>(std::lround(force * 10)) / 10.0).substr(0, 4) + " N" : "")}});
  }
  return e;
}

json object_entity(const Model& model, int object, const Snapshot& s, std::uint64_t t_ns, const std::string& http_base,
                   bool estimate) {
  const ObjectModel& o = model.objects[static_cast<std::size_t>(object)];
  json e = entity(estimate ? "object_estimate" : "object", t_ns);
  const Pose world_T_object = to_pose(estimate ? s.world_T_object_estimate : s.world_T_object_true);
  const json c = estimate ? color(0.3, 0.6, 1.0, 0.35) : color_hex(o.color, 1.0);
  if (!o.mesh_path.empty() && !http_base.empty() && !estimate)
    e["models"].push_back({{"pose", pose_of(world_T_object)}, {"scale", vec3(Vec3::Ones())}, {"color", c},
                           {"override_color", true}, {"url", http_base + "/api/v1/meshes/objects/" + o.name},
                           {"media_type", ""}, {"data", ""}});
  else
    add_shape(e, o.shape, world_T_object, c);
  return e;
}

json table_entity(const Model& model, std::uint64_t t_ns) {
  json e = entity("table", t_ns);
  const TableModel& t = model.table;
  const Vec3 centre(t.centre_xy_m.x(), t.centre_xy_m.y(), t.height_m - t.half_extents_m.z());
  add_shape(e, Box{t.half_extents_m}, Pose::from_translation(centre), color(0.55, 0.45, 0.35));
  return e;
}

std::string channel_schema(std::uint32_t id, const Model& model, const std::vector<std::string>& columns) {
  switch (id) {
    case kState: return state_json_schema(model, columns);
    case kEvaluation: {
      json props = {{"t", {{"type", "number"}}}, {"eps_grasp", {{"type", "number"}}}, {"eps_contact", {{"type", "number"}}}};
      for (const char* n : kEvaluationNames) props[n] = {{"type", "number"}};
      return json{{"title", "graspd.Evaluation"}, {"type", "object"}, {"properties", props}}.dump();
    }
    case kJoints:
      return json{{"title", "graspd.JointState"}, {"type", "object"},
                  {"properties", {{"t", {{"type", "number"}}},
                                  {"name", {{"type", "array"}, {"items", {{"type", "string"}}}}},
                                  {"position", {{"type", "array"}, {"items", {{"type", "number"}}}}}}}}
          .dump();
    case kScene:
      return json{{"title", "foxglove.SceneUpdate"}, {"type", "object"},
                  {"properties", {{"deletions", {{"type", "array"}}}, {"entities", {{"type", "array"}}}}}}
          .dump();
    default:
      return json{{"title", "graspd.Event"}, {"type", "object"},
                  {"properties", {{"seq", {{"type", "integer"}}}, {"t_s", {{"type", "number"}}}, {"type", {{"type", "string"}}}}}}
          .dump();
  }
}

}  // namespace

json foxglove_scene_update(const Model& model, int object, const Snapshot& s, std::uint64_t t_ns, const std::string& http_base) {
  json entities = json::array({links_entity(model, s, t_ns, http_base), pads_entity(model, s, t_ns),
                               object_entity(model, object, s, t_ns, http_base, false),
                               object_entity(model, object, s, t_ns, http_base, true), table_entity(model, t_ns)});
  return {{"deletions", json::array()}, {"entities", entities}};
}

FoxgloveSession::FoxgloveSession(net::ip::tcp::socket&& socket, ServerContext& ctx, std::shared_ptr<ServerSession> session,
                                 bool control, double rate_hz)
    : ws_(std::move(socket)),
      timer_(ws_.get_executor()),
      ctx_(ctx),
      session_(std::move(session)),
      control_(control),
      rate_hz_(std::clamp(rate_hz, 1.0, 1000.0)) {
  ++ctx_.connections;
  // The session's clock as Unix time: its start, then its own time.
  const auto age = std::chrono::steady_clock::now() - session_->created;
  time_base_ns_ = static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch() - age).count());
}

FoxgloveSession::~FoxgloveSession() { --ctx_.connections; }

void FoxgloveSession::run(http::request<http::string_body> request) {
  if (const auto host = request.find(http::field::host); host != request.end())
    http_base_ = "http://" + std::string(host->value());
  auto timeouts = websocket::stream_base::timeout::suggested(beast::role_type::server);
  ws_.set_option(timeouts);
  ws_.read_message_max(ctx_.config.max_message_bytes);
  ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
    res.set(http::field::server, "graspd");
    res.set(http::field::sec_websocket_protocol, kSubprotocol);
  }));
  beast::get_lowest_layer(ws_).expires_never();
  ws_.async_accept(request, beast::bind_front_handler(&FoxgloveSession::on_accept, shared_from_this()));
}

void FoxgloveSession::on_accept(beast::error_code ec) {
  if (ec) return;
  last_params_ = session_->params();
  send_json({{"op", "serverInfo"},
             {"name", "graspd " + session_->id},
             {"capabilities", {"time", "parameters", "parametersSubscribe"}},
             {"metadata", {{"session", session_->id}, {"scenario", session_->current_scenario()},
                           {"object", session_->object_name}, {"state_rate_hz", std::to_string(rate_hz_)},
                           {"control", control_ ? "true" : "false"}}},
             {"sessionId", session_->id + "-" + std::to_string(time_base_ns_)}});
  json channels = json::array();
  const std::vector<std::pair<std::uint32_t, const char*>> topics = {
      {kState, "/graspd/state"}, {kEvaluation, "/graspd/evaluation"}, {kJoints, "/joint_states"},
      {kScene, "/scene"}, {kEvents, "/graspd/events"}};
  for (const auto& [id, topic] : topics) {
    const std::string schema = channel_schema(id, *session_->model, session_->columns());
    const std::string name = json::parse(schema).value("title", "graspd");
    channels.push_back({{"id", id}, {"topic", topic}, {"encoding", "json"}, {"schemaName", name},
                        {"schema", schema}, {"schemaEncoding", "jsonschema"}});
  }
  send_json({{"op", "advertise"}, {"channels", channels}});
  rows_seen_ = session_->rows_since(UINT64_MAX, 1, rows_);  // from now on
  rows_.clear();
  const json recent = session_->recent_events(1);
  events_seen_ = recent.empty() ? 0 : recent.back().value("seq", std::uint64_t{0});
  do_read();
  schedule();
}

void FoxgloveSession::do_read() {
  ws_.async_read(buffer_, beast::bind_front_handler(&FoxgloveSession::on_read, shared_from_this()));
}

void FoxgloveSession::on_read(beast::error_code ec, std::size_t) {
  if (ec) return close();
  const bool text = ws_.got_text();
  const std::string message = beast::buffers_to_string(buffer_.data());
  buffer_.consume(buffer_.size());
  if (text) handle_text(message);
  else status(1, "graspd does not accept client publishing (binary messages are ignored)");
  if (!closed_) do_read();
}

void FoxgloveSession::handle_text(const std::string& text) {
  const json m = json::parse(text, nullptr, false);
  if (m.is_discarded() || !m.is_object() || !m.contains("op") || !m["op"].is_string())
    return status(2, "a message must be a JSON object with a string op");
  session_->touch();
  const std::string op = m["op"].get<std::string>();
  try {
    if (op == "subscribe") return subscribe(m);
    if (op == "unsubscribe") return unsubscribe(m);
    if (op == "getParameters") return get_parameters(m);
    if (op == "setParameters") return set_parameters(m);
    if (op == "subscribeParameterUpdates" || op == "unsubscribeParameterUpdates") {
      const bool add = op == "subscribeParameterUpdates";
      const json names = m.value("parameterNames", json::array());
      if (names.empty()) all_params_subscribed_ = add;
      for (const auto& n : names)
        if (n.is_string()) add ? (void)param_subscriptions_.insert(n.get<std::string>()) : (void)param_subscriptions_.erase(n.get<std::string>());
      if (!add && names.empty()) param_subscriptions_.clear();
      return;
    }
  } catch (const json::exception& e) {
    return status(2, op + ": " + e.what());
  }
  status(1, "op '" + op.substr(0, 40) + "' is not supported by graspd");
}

void FoxgloveSession::subscribe(const json& m) {
  for (const json& s : m.at("subscriptions")) {
    const auto id = s.at("id").get<std::uint32_t>();
    const auto channel = s.at("channelId").get<std::uint32_t>();
    if (channel < kState || channel > kEvents) {
      status(2, "subscribe: no channel " + std::to_string(channel));
      continue;
    }
    if (subscriptions_.contains(id)) {
      status(2, "subscribe: subscription id " + std::to_string(id) + " is in use");
      continue;
    }
    subscriptions_[id] = channel;
  }
}

void FoxgloveSession::unsubscribe(const json& m) {
  for (const json& id : m.at("subscriptionIds")) subscriptions_.erase(id.get<std::uint32_t>());
}

void FoxgloveSession::send_parameters(const std::vector<std::string>& names, const json& id) {
  const Params values = session_->params();
  json list = json::array();
  for (const ParamSpec& s : param_specs())
    if (names.empty() || std::find(names.begin(), names.end(), s.key) != names.end())
      list.push_back({{"name", s.key}, {"value", values.*(s.member)}, {"type", "float64"}});
  json r = {{"op", "parameterValues"}, {"parameters", list}};
  if (!id.is_null()) r["id"] = id;
  send_json(r);
}

void FoxgloveSession::get_parameters(const json& m) {
  send_parameters(m.value("parameterNames", std::vector<std::string>{}), m.value("id", json()));
}

void FoxgloveSession::set_parameters(const json& m) {
  if (!control_) return status(2, "setParameters needs the token (connect with ?token=T)");
  json params = json::object();
  std::vector<std::string> names;
  for (const json& p : m.at("parameters")) {
    const std::string name = p.at("name").get<std::string>();
    if (!p.contains("value") || !p["value"].is_number()) return status(2, "setParameters: " + name + " needs a number value");
    params[name] = p["value"];
    names.push_back(name);
  }
  // The one command rule (engine::parse_command through ServerSession::submit): keys, ranges, busy.
  const auto outcome = session_->submit({{"op", "set_params"}, {"params", params}});
  if (const auto* err = std::get_if<ApiError>(&outcome)) return status(2, "setParameters: " + err->message);
  send_parameters(names, m.value("id", json()));
}

void FoxgloveSession::status(int level, const std::string& message) {
  send_json({{"op", "status"}, {"level", level}, {"message", message}});
}

void FoxgloveSession::send_json(const json& j) { enqueue({std::make_shared<const std::string>(dump_json(j)), false, false}); }

void FoxgloveSession::send_data(std::uint32_t channel, std::uint64_t t_ns, const std::string& payload) {
  for (const auto& [sub, ch] : subscriptions_) {
    if (ch != channel) continue;
    std::string frame(1 + 4 + 8, '\0');
    frame[0] = 0x01;
    for (int i = 0; i < 4; ++i) frame[static_cast<std::size_t>(1 + i)] = static_cast<char>((sub >> (8 * i)) & 0xFF);
    for (int i = 0; i < 8; ++i) frame[static_cast<std::size_t>(5 + i)] = static_cast<char>((t_ns >> (8 * i)) & 0xFF);
    frame += payload;
    enqueue({std::make_shared<const std::string>(std::move(frame)), true, true});
  }
}

void FoxgloveSession::enqueue(Out out) {
  if (closed_) return;
  if (out.data) {
    std::size_t data = 0;
    for (const Out& o : queue_) data += o.data ? 1 : 0;
    if (data >= kMaxQueuedData) {  // drop the oldest data frame
      for (auto it = queue_.begin(); it != queue_.end(); ++it)
        if (it->data) {
          queue_.erase(it);
          ++dropped_;
          break;
        }
    }
  } else if (queue_.size() >= kMaxQueuedControl) {
    return close();
  }
  queue_.push_back(std::move(out));
  maybe_write();
}

void FoxgloveSession::maybe_write() {
  if (writing_ || closed_ || queue_.empty()) return;
  writing_ = true;
  auto frame = queue_.front().bytes;
  ws_.binary(queue_.front().binary);
  queue_.pop_front();
  ws_.async_write(net::buffer(*frame), [self = shared_from_this(), frame](beast::error_code ec, std::size_t) {
    self->writing_ = false;
    if (ec) return self->close();
    self->maybe_write();
  });
}

void FoxgloveSession::schedule() {
  timer_.expires_after(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
      std::chrono::duration<double>(1.0 / std::min(kTickHz, rate_hz_))));
  timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
    if (ec || self->closed_) return;
    self->tick();
    self->schedule();
  });
}

std::uint64_t FoxgloveSession::stamp_ns(double t_s) const {
  return time_base_ns_ + static_cast<std::uint64_t>(std::llround(std::max(0.0, t_s) * 1e9));
}

void FoxgloveSession::tick() {
  if (!ctx_.sessions.find(session_->id)) {
    status(2, "the session was deleted");
    return close();
  }
  session_->touch();  // a Foxglove viewer keeps its session alive
  ++ticks_;
  publish_rows();
  const int per_tick = static_cast<int>(std::lround(std::min(kTickHz, rate_hz_)));
  publish_snapshot(true, ticks_ % std::max(1, static_cast<int>(std::lround(per_tick / kSceneHz))) == 0);
  // Events since the last tick.
  for (const json& e : session_->recent_events(64)) {
    const auto seq = e.value("seq", std::uint64_t{0});
    if (seq <= events_seen_) continue;
    events_seen_ = seq;
    send_data(kEvents, stamp_ns(e.value("t_s", 0.0)), e.dump());
  }
  // Parameter updates for the subscribed names.
  const Params now = session_->params();
  std::vector<std::string> changed;
  for (const ParamSpec& s : param_specs())
    if (now.*(s.member) != last_params_.*(s.member) && (all_params_subscribed_ || param_subscriptions_.contains(s.key)))
      changed.emplace_back(s.key);
  last_params_ = now;
  if (!changed.empty()) send_parameters(changed, json());
  if (dropped_ > dropped_reported_ && ticks_ % per_tick == 0) {
    status(1, "this client is slow: " + std::to_string(dropped_ - dropped_reported_) + " data messages dropped (oldest first)");
    dropped_reported_ = dropped_;
  }
}

void FoxgloveSession::publish_rows() {
  const auto& columns = session_->columns();
  const std::size_t every = static_cast<std::size_t>(std::max(1.0, std::round(1000.0 / rate_hz_)));
  rows_.clear();
  rows_seen_ = session_->rows_since(rows_seen_, every, rows_);
  const std::size_t n = columns.size();
  if (n == 0 || rows_.empty()) return;
  const int t_col = [&] {
    for (std::size_t i = 0; i < n; ++i)
      if (columns[i] == "t") return static_cast<int>(i);
    return -1;
  }();
  double t_s = 0;
  for (std::size_t r = 0; r + n <= rows_.size(); r += n) {
    const double* row = rows_.data() + r;
    t_s = t_col >= 0 ? row[t_col] : 0.0;
    json state = json::object(), eval = json::object();
    for (std::size_t k = 0; k < n; ++k) state[columns[k]] = std::isfinite(row[k]) ? json(row[k]) : json(nullptr);
    for (const char* key : {"t", "eps_grasp", "eps_contact"}) eval[key] = state.value(key, json(nullptr));
    for (const char* key : kEvaluationNames) eval[key] = state.value(key, json(nullptr));
    const std::uint64_t at = stamp_ns(t_s);
    send_data(kState, at, state.dump());
    send_data(kEvaluation, at, eval.dump());
  }
  // The server's time (capability "time"), on the same clock as the messages.
  std::string frame(9, '\0');
  frame[0] = 0x02;
  const std::uint64_t at = stamp_ns(t_s);
  for (int i = 0; i < 8; ++i) frame[static_cast<std::size_t>(1 + i)] = static_cast<char>((at >> (8 * i)) & 0xFF);
  enqueue({std::make_shared<const std::string>(std::move(frame)), true, true});
}

void FoxgloveSession::publish_snapshot(bool joints, bool scene) {
  bool wanted_joints = false, wanted_scene = false;
  for (const auto& [sub, ch] : subscriptions_) wanted_joints |= ch == kJoints, wanted_scene |= ch == kScene;
  if (!(joints && wanted_joints) && !(scene && wanted_scene)) return;
  const Snapshot s = session_->latest();
  const Model& model = *session_->model;
  const std::uint64_t at = stamp_ns(s.t_s);
  if (joints && wanted_joints) {
    json names = json::array();
    for (int dof : model.hand.finger_dofs) names.push_back(model.robot.joints[static_cast<std::size_t>(model.robot.dof_joints[static_cast<std::size_t>(dof)])].name);
    send_data(kJoints, at, json{{"t", s.t_s}, {"name", names}, {"position", s.theta_rad}}.dump());
  }
  if (scene && wanted_scene) send_data(kScene, at, foxglove_scene_update(model, session_->object, s, at, http_base_).dump());
}

void FoxgloveSession::close() {
  if (closed_) return;
  closed_ = true;
  queue_.clear();
  beast::error_code ec;
  timer_.cancel();
  beast::get_lowest_layer(ws_).socket().shutdown(net::ip::tcp::socket::shutdown_both, ec);
  beast::get_lowest_layer(ws_).socket().close(ec);
}

}  // namespace graspd::server
