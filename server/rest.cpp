// REST under /api/v1 as a route table {method, pattern, handler}: a pattern's "{name}" segment
// captures one path segment. One query parser, one command path (ServerSession::submit, shared
// with the WebSocket), one parameter reader (engine::params_from_json, shared with commands).
#include "server/rest.hpp"

#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <string_view>
#include <vector>

#include "engine/grasp/profile.hpp"
#include "engine/scenario/scenario.hpp"
#include "server/recordings_rest.hpp"
#include "server/safe_text.hpp"
#include "server/ws.hpp"

namespace graspd::server {

namespace http = boost::beast::http;
using nlohmann::json;

namespace {

StringResponse json_text_response(const StringRequest& req, unsigned status, std::string body) {
  StringResponse res{static_cast<http::status>(status), req.version()};
  res.set(http::field::server, "graspd");
  res.set(http::field::content_type, "application/json");
  res.set(http::field::cache_control, "no-store");
  res.keep_alive(req.keep_alive());
  res.body() = std::move(body);
  res.prepare_payload();
  return res;
}

StringResponse json_response(const StringRequest& req, unsigned status, const json& body) {
  return json_text_response(req, status, dump_json(body));
}

/// The query of a request target ("a=1&b=2"): its key=value pairs, undecoded (the API's values
/// are numbers and names).
class Query {
 public:
  explicit Query(std::string_view text) {
    while (!text.empty()) {
      const std::size_t amp = text.find('&');
      const std::string_view part = text.substr(0, amp);
      const std::size_t eq = part.find('=');
      pairs_.emplace_back(part.substr(0, eq), eq == std::string_view::npos ? std::string_view() : part.substr(eq + 1));
      if (amp == std::string_view::npos) break;
      text.remove_prefix(amp + 1);
    }
  }
  /// The value of the first `key`, or nullopt when absent.
  std::optional<std::string_view> get(std::string_view key) const {
    for (const auto& [k, v] : pairs_)
      if (k == key) return v;
    return std::nullopt;
  }

 private:
  std::vector<std::pair<std::string_view, std::string_view>> pairs_;
};

/// One call: the request, the path's captured segments and the query.
struct Call {
  ServerContext& ctx;
  const StringRequest& req;
  std::vector<std::string_view> captures;
  const Query& query;
  StringResponse error(unsigned status, const std::string& code, const std::string& message) const {
    return error_response(req, status, code, message);
  }
  StringResponse ok(unsigned status, const json& body) const { return json_response(req, status, body); }
};

using Handler = StringResponse (*)(Call&);
struct Route {
  http::verb method;
  std::string_view pattern;  ///< under /api/v1; "{x}" captures a segment
  Handler handler;
};

/// Splits "/a/b/c" into its segments ("" for an empty one, as in "/sessions/").
std::vector<std::string_view> segments(std::string_view path) {
  std::vector<std::string_view> out;
  if (!path.empty() && path.front() == '/') path.remove_prefix(1);
  for (;;) {
    const std::size_t slash = path.find('/');
    out.push_back(path.substr(0, slash));
    if (slash == std::string_view::npos) break;
    path.remove_prefix(slash + 1);
  }
  return out;
}

/// True when `path` matches `pattern`; the captured segments are appended to `captures`.
bool match(std::string_view pattern, const std::vector<std::string_view>& path, std::vector<std::string_view>& captures) {
  const auto pat = segments(pattern);
  if (pat.size() != path.size()) return false;
  std::vector<std::string_view> got;
  for (std::size_t i = 0; i < pat.size(); ++i) {
    if (pat[i].size() >= 2 && pat[i].front() == '{' && pat[i].back() == '}') got.push_back(path[i]);
    else if (pat[i] != path[i]) return false;
  }
  captures = std::move(got);
  return true;
}

std::optional<double> parse_seconds(std::string_view text) {
  double out = 0;
  if (text.empty() || text.size() > 32) return std::nullopt;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), out);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size() || !std::isfinite(out)) return std::nullopt;
  return out;
}

/// A mesh file the model loaded, with the MIME type of its format (at most 16 MiB).
StringResponse mesh_file_response(const StringRequest& req, const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return error_response(req, 404, "not_found", "the mesh file is no longer readable");
  std::string body((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (body.size() > (16u << 20)) return error_response(req, 413, "too_large", "the mesh file is larger than 16 MiB");
  std::string ext = std::filesystem::path(file).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const char* type = ext == ".obj" ? "model/obj" : ext == ".stl" ? "model/stl" : ext == ".gltf" ? "model/gltf+json"
                   : ext == ".glb" ? "model/gltf-binary" : "application/octet-stream";
  StringResponse res{http::status::ok, req.version()};
  res.set(http::field::server, "graspd");
  res.set(http::field::content_type, type);
  res.set(http::field::cache_control, "max-age=3600");
  res.keep_alive(req.keep_alive());
  res.body() = std::move(body);
  res.prepare_payload();
  return res;
}

// --- handlers ---------------------------------------------------------------------------------

StringResponse get_health(Call& c) {
  auto& mgr = c.ctx.sessions;
  return c.ok(200, {{"status", "ok"},
                    {"version", GRASPD_VERSION},
                    {"sessions", mgr.list().size()},
                    {"max_sessions", c.ctx.config.manager.max_sessions},
                    {"connections", c.ctx.connections.load()},
                    {"uptime_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - c.ctx.started).count()}});
}

/// Readiness for a load balancer (a Kubernetes readinessProbe): 503 while a new physical session
/// would be refused.
StringResponse get_ready(Call& c) {
  auto& mgr = c.ctx.sessions;
  const std::string why = mgr.refusal(true);
  if (!why.empty()) return c.error(503, "capacity", why);
  return c.ok(200, {{"ready", true}, {"sessions", mgr.list().size()}});
}

StringResponse get_scenarios(Call& c) {
  json list = json::array();
  for (const auto& s : engine::scenarios())
    list.push_back({{"name", s.name},
                    {"description", s.description},
                    {"physics", s.physics == engine::ScenarioPhysics::Physical ? "ode" : "either"}});
  return c.ok(200, {{"scenarios", list}});
}

StringResponse get_params(Call& c) {
  json list = params_json(c.ctx.sessions.model().defaults);
  for (auto& e : list) {
    e["default"] = e["value"];
    e.erase("value");
  }
  return c.ok(200, {{"params", list}});
}

StringResponse get_command_schemas(Call& c) { return c.ok(200, {{"commands", engine::command_schemas()}}); }

StringResponse list_sessions(Call& c) {
  json list = json::array();
  for (const auto& s : c.ctx.sessions.list()) list.push_back(s->summary());
  return c.ok(200, {{"sessions", list}});
}

/// POST /sessions {scenario, params, object, physics, profile}: the scenario decides the physics
/// unless the request names one (engine::session_physics, the rule of the CLI too); a profile is a
/// table of values on the defaults that params then override.
StringResponse create_session(Call& c) {
  auto& mgr = c.ctx.sessions;
  json body = c.req.body().empty() ? json::object() : json::parse(c.req.body(), nullptr, false);
  if (body.is_discarded()) return c.error(400, "malformed_json", "the body is not valid JSON");
  if (!body.is_object()) return c.error(400, "bad_request", "the body must be a JSON object");
  for (const auto& [k, v] : body.items())
    if (k != "scenario" && k != "params" && k != "object" && k != "physics" && k != "profile")
      return c.error(400, "unknown_field", "field '" + k + "' is not known (scenario, params, object, physics, profile)");
  std::optional<bool> physics;
  if (body.contains("physics")) {
    if (!body["physics"].is_string() || (body["physics"] != "ode" && body["physics"] != "none"))
      return c.error(400, "bad_request", "physics: must be \"ode\" (the physical world) or \"none\"");
    physics = body["physics"] == "ode";
  }
  std::string scenario = "fig12", object;
  if (body.contains("scenario")) {
    if (!body["scenario"].is_string()) return c.error(400, "bad_request", "scenario: must be a string");
    scenario = body["scenario"].get<std::string>();
  }
  if (body.contains("object")) {
    if (!body["object"].is_string()) return c.error(400, "bad_request", "object: must be a string");
    object = body["object"].get<std::string>();
    if (mgr.model().object_index(object) < 0)
      return c.error(400, "unknown_object", "object '" + object + "' does not exist in the scene");
  }
  engine::Params params = mgr.model().defaults;
  if (body.contains("profile")) {
    if (!body["profile"].is_string()) return c.error(400, "bad_request", "profile: must be a string");
    try {
      engine::apply_profile(params, body["profile"].get<std::string>());
    } catch (const std::invalid_argument& e) {
      return c.error(400, "unknown_profile", std::string("profile: ") + e.what());
    }
  }
  if (body.contains("params"))
    if (auto problem = engine::params_from_json(body["params"], "params", params))
      return c.error(400, problem->code, problem->message);
  if (!engine::find_scenario(scenario))
    return c.error(400, "unknown_scenario", "scenario '" + scenario + "' does not exist (GET /api/v1/scenarios)");
  bool physical = false;
  try {
    physical = engine::session_physics(scenario, physics);
  } catch (const std::invalid_argument& e) {
    return c.error(400, "conflict", e.what());
  }
  try {
    auto s = mgr.create(scenario, params, object, physical);
    json out = s->summary();
    out["ws_url"] = "/api/v1/sessions/" + s->id + "/ws";
    auto res = c.ok(201, out);
    res.set(http::field::location, "/api/v1/sessions/" + s->id);
    return res;
  } catch (const AdmissionError& e) {
    return c.error(503, "capacity", e.what());
  } catch (const std::exception& e) {
    return c.error(400, "bad_request", e.what());
  }
}

/// s<number> (1-12 digits), or with serve --instance NAME: NAME-s<number> (NAME: 1-63 letters,
/// digits and '-', a DNS label as a pod's name).
bool well_formed_session_id(std::string_view id) {
  const auto digits = [](std::string_view d) {
    return !d.empty() && d.size() <= 12 && std::all_of(d.begin(), d.end(), [](char ch) { return ch >= '0' && ch <= '9'; });
  };
  const std::size_t cut = id.rfind("-s");
  if (cut == std::string_view::npos) return id.size() >= 2 && id[0] == 's' && digits(id.substr(1));
  const std::string_view instance = id.substr(0, cut);
  const bool label = !instance.empty() && instance.size() <= 63 && std::all_of(instance.begin(), instance.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '-';
  });
  return label && digits(id.substr(cut + 2));
}

/// Calls `f` with the session of the captured id, or answers 400 bad_id / 404 unknown_session.
template <class F>
StringResponse with_session(Call& c, F f) {
  const std::string_view id = c.captures.at(0);
  if (!well_formed_session_id(id))
    return c.error(400, "bad_id", "'" + printable(id, 40) + "' is not a session id (s<number>, or INSTANCE-s<number>)");
  auto s = c.ctx.sessions.find(std::string(id));
  if (!s) return c.error(404, "unknown_session", "session '" + std::string(id) + "' does not exist");
  s->touch();
  return f(*s);
}

StringResponse inspect_session(Call& c) {
  return with_session(c, [&](ServerSession& s) { return json_text_response(c.req, 200, s.inspect()); });
}

StringResponse delete_session(Call& c) {
  return with_session(c, [&](ServerSession& s) {
    for (const auto& client : s.clients()) client->close_with("the session was deleted");
    const std::string id = s.id;
    c.ctx.sessions.remove(id);
    return c.ok(200, {{"deleted", id}});
  });
}

/// HTTP status of a refused command's code.
unsigned command_status(const std::string& code) {
  if (code == "refused") return 409;
  if (code == "busy") return 503;
  return 400;
}

StringResponse submit_command(Call& c, ServerSession& s);
StringResponse export_telemetry(Call& c, ServerSession& s);

StringResponse post_command(Call& c) {
  return with_session(c, [&](ServerSession& s) { return submit_command(c, s); });
}

StringResponse submit_command(Call& c, ServerSession& s) {
  const json body = json::parse(c.req.body(), nullptr, false);
  if (body.is_discarded()) return c.error(400, "malformed_json", "the body is not valid JSON");
  auto outcome = s.submit(body);
  if (auto* ack = std::get_if<json>(&outcome)) return c.ok(202, *ack);
  const ApiError& e = std::get<ApiError>(outcome);
  const bool echo_id = body.is_object() && body.contains("id") && !engine::envelope_id_problem(body);
  return c.ok(command_status(e.code), error_json(e, echo_id ? body["id"] : json()));
}

StringResponse get_telemetry(Call& c) {
  return with_session(c, [&](ServerSession& s) { return export_telemetry(c, s); });
}

StringResponse export_telemetry(Call& c, ServerSession& s) {
  const std::string_view fmt = c.query.get("format").value_or("csv");
  if (fmt != "csv" && fmt != "json") return c.error(400, "bad_request", "format: must be csv or json");
  double from = -1e300, to = 1e300;
  if (auto v = c.query.get("from")) {
    const auto t = parse_seconds(*v);
    if (!t) return c.error(400, "bad_request", "from: must be a finite number of seconds");
    from = *t;
  }
  if (auto v = c.query.get("to")) {
    const auto t = parse_seconds(*v);
    if (!t) return c.error(400, "bad_request", "to: must be a finite number of seconds");
    to = *t;
  }
  if (fmt == "json") return c.ok(200, s.export_json(from, to));
  StringResponse res{http::status::ok, c.req.version()};
  res.set(http::field::server, "graspd");
  res.set(http::field::content_type, "text/csv; charset=utf-8");
  res.keep_alive(c.req.keep_alive());
  res.body() = s.export_csv(from, to);
  res.prepare_payload();
  return res;
}

/// Mesh files the model names (object meshes, URDF mesh visuals): served by name, never by path.
StringResponse get_object_mesh(Call& c) {
  const std::string name(c.captures.at(0));
  const engine::Model& model = c.ctx.sessions.model();
  const int i = name.size() <= 128 ? model.object_index(name) : -1;
  const std::string file = i >= 0 ? model.objects[static_cast<std::size_t>(i)].mesh_path : std::string();
  if (file.empty()) return c.error(404, "not_found", "no mesh object '" + name.substr(0, 128) + "'");
  return mesh_file_response(c.req, file);
}

std::optional<std::size_t> small_index(std::string_view text) {
  std::size_t v = 0;
  if (text.empty() || text.size() > 6) return std::nullopt;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size()) return std::nullopt;
  return v;
}

StringResponse get_link_mesh(Call& c) {
  const engine::Model& model = c.ctx.sessions.model();
  const auto link = small_index(c.captures.at(0)), visual = small_index(c.captures.at(1));
  if (!link || !visual) return c.error(404, "not_found", "link and visual must be small integers");
  std::string file;
  if (*link < model.robot.links.size() && *visual < model.robot.links[*link].visuals.size())
    file = model.robot.links[*link].visuals[*visual].mesh_path;
  if (file.empty())
    return c.error(404, "not_found", "link " + std::to_string(*link) + " has no mesh visual " + std::to_string(*visual));
  return mesh_file_response(c.req, file);
}

constexpr std::array kRoutes = {
    Route{http::verb::get, "/health", &get_health},
    Route{http::verb::get, "/ready", &get_ready},
    Route{http::verb::get, "/scenarios", &get_scenarios},
    Route{http::verb::get, "/params", &get_params},
    Route{http::verb::get, "/schema/commands", &get_command_schemas},
    Route{http::verb::get, "/sessions", &list_sessions},
    Route{http::verb::post, "/sessions", &create_session},
    Route{http::verb::get, "/sessions/{id}", &inspect_session},
    Route{http::verb::delete_, "/sessions/{id}", &delete_session},
    Route{http::verb::post, "/sessions/{id}/commands", &post_command},
    Route{http::verb::get, "/sessions/{id}/telemetry", &get_telemetry},
    Route{http::verb::get, "/meshes/objects/{name}", &get_object_mesh},
    Route{http::verb::get, "/meshes/links/{link}/{visual}", &get_link_mesh},
};

/// The token and Origin checks of a mutating request; nullopt when it may go on.
std::optional<StringResponse> check_mutation(ServerContext& ctx, const StringRequest& req) {
  const auto origin = req.find(http::field::origin);
  if (origin != req.end() && !ctx.origin_allowed(std::string(origin->value())))
    return error_response(req, 403, "forbidden_origin", "Origin '" + printable(origin->value(), 100) + "' is not allowed");
  const auto [token, present] = bearer_token(req);
  const int ok = ctx.check_token(token, present);
  if (ok < 0) return error_response(req, 401, "unauthorized", "the token is wrong");
  if (ok == 0) return error_response(req, 401, "unauthorized", "this call needs the token: Authorization: Bearer <token>");
  return std::nullopt;
}

}  // namespace

std::pair<std::string, bool> bearer_token(const StringRequest& req) {
  const auto it = req.find(http::field::authorization);
  if (it == req.end()) return {"", false};
  const std::string v(it->value());
  if (v.rfind("Bearer ", 0) != 0) return {"", true};  // present but not a bearer token: wrong
  return {v.substr(7), true};
}

StringResponse error_response(const StringRequest& req, unsigned status, const std::string& code,
                              const std::string& message) {
  return json_response(req, status, error_json({code, message}));
}

StringResponse handle_rest(ServerContext& ctx, const StringRequest& req) {
  const std::string_view target = req.target();
  const std::size_t qpos = target.find('?');
  const std::string_view path = target.substr(0, qpos);
  const Query query(qpos == std::string_view::npos ? std::string_view() : target.substr(qpos + 1));
  const auto method = req.method();
  const bool mutating = method == http::verb::post || method == http::verb::delete_ || method == http::verb::put ||
                        method == http::verb::patch;
  if (mutating)
    if (auto refused = check_mutation(ctx, req)) return std::move(*refused);

  static constexpr std::string_view kPrefix = "/api/v1";
  if (path.substr(0, kPrefix.size()) != kPrefix || (path.size() > kPrefix.size() && path[kPrefix.size()] != '/'))
    return error_response(req, 404, "not_found", "unknown API path " + printable(path) + " (the API is under /api/v1)");
  // Recordings and the served specs have their own table (server/recordings.cpp).
  if (auto r = handle_recording_routes(ctx, req, std::string(path.substr(kPrefix.size())))) return std::move(*r);
  const auto parts = segments(path.substr(kPrefix.size()));
  std::string allowed;
  for (const Route& r : kRoutes) {
    std::vector<std::string_view> captures;
    if (!match(r.pattern, parts, captures)) continue;
    if (r.method == method) {
      Call call{ctx, req, std::move(captures), query};
      return r.handler(call);
    }
    allowed += (allowed.empty() ? "" : " or ") + std::string(http::to_string(r.method));
  }
  if (!allowed.empty()) return error_response(req, 405, "method_not_allowed", "use " + allowed);
  return error_response(req, 404, "not_found", "unknown API path " + printable(path));
}

}  // namespace graspd::server
