#include "server/rest.hpp"

#include <cmath>
#include <regex>
#include <iterator>
#include <cctype>
#include <filesystem>
#include <fstream>

#include "engine/grasp/profile.hpp"
#include "engine/scenario/scenario.hpp"
#include "server/ws.hpp"

namespace graspd::server {

namespace http = boost::beast::http;
using nlohmann::json;

namespace {

StringResponse json_response(const StringRequest& req, unsigned status, const json& body) {
  StringResponse res{static_cast<http::status>(status), req.version()};
  res.set(http::field::server, "graspd");
  res.set(http::field::content_type, "application/json");
  res.set(http::field::cache_control, "no-store");
  res.keep_alive(req.keep_alive());
  res.body() = body.dump();
  res.prepare_payload();
  return res;
}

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

StringResponse handle_rest(ServerContext& ctx, const StringRequest& req) {
  const std::string target(req.target());
  const std::size_t qpos = target.find('?');
  const std::string path = target.substr(0, qpos);
  const std::string query = qpos == std::string::npos ? "" : target.substr(qpos + 1);
  const auto method = req.method();
  const bool mutating = method == http::verb::post || method == http::verb::delete_ || method == http::verb::put ||
                        method == http::verb::patch;

  if (mutating) {
    const auto origin = req.find(http::field::origin);
    if (origin != req.end() && !ctx.origin_allowed(std::string(origin->value())))
      return error_response(req, 403, "forbidden_origin", "Origin '" + std::string(origin->value()) + "' is not allowed");
    const auto [token, present] = bearer_token(req);
    const int ok = ctx.check_token(token, present);
    if (ok < 0) return error_response(req, 401, "unauthorized", "the token is wrong");
    if (ok == 0) return error_response(req, 401, "unauthorized", "this call needs the token: Authorization: Bearer <token>");
  }

  static const std::string prefix = "/api/v1";
  if (path.rfind(prefix, 0) != 0) return error_response(req, 404, "not_found", "unknown API path " + path + " (the API is under /api/v1)");
  const std::string p = path.substr(prefix.size());
  auto& mgr = ctx.sessions;

  if (p == "/health") {
    if (method != http::verb::get) return error_response(req, 405, "method_not_allowed", "use GET");
    return json_response(req, 200,
                         {{"status", "ok"},
                          {"version", "0.1.0"},
                          {"sessions", mgr.list().size()},
                          {"max_sessions", ctx.config.manager.max_sessions},
                          {"connections", ctx.connections.load()},
                          {"uptime_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - ctx.started).count()}});
  }
  if (p == "/scenarios") {
    if (method != http::verb::get) return error_response(req, 405, "method_not_allowed", "use GET");
    json list = json::array();
    for (const auto& s : engine::scenarios()) list.push_back({{"name", s.name}, {"description", s.description}});
    return json_response(req, 200, {{"scenarios", list}});
  }
  if (p == "/params") {
    if (method != http::verb::get) return error_response(req, 405, "method_not_allowed", "use GET");
    json list = params_json(mgr.model().defaults);
    for (auto& e : list) {
      e["default"] = e["value"];
      e.erase("value");
    }
    return json_response(req, 200, {{"params", list}});
  }
  if (p == "/sessions") {
    if (method == http::verb::get) {
      json list = json::array();
      for (const auto& s : mgr.list()) list.push_back(s->summary());
      return json_response(req, 200, {{"sessions", list}});
    }
    if (method != http::verb::post) return error_response(req, 405, "method_not_allowed", "use GET or POST");
    json body = req.body().empty() ? json::object() : json::parse(req.body(), nullptr, false);
    if (body.is_discarded()) return error_response(req, 400, "malformed_json", "the body is not valid JSON");
    if (!body.is_object()) return error_response(req, 400, "bad_request", "the body must be a JSON object");
    for (const auto& [k, v] : body.items())
      if (k != "scenario" && k != "params" && k != "object" && k != "physics" && k != "profile")
        return error_response(req, 400, "unknown_field", "field '" + k + "' is not known (scenario, params, object, physics, profile)");
    bool physics = false;
    if (body.contains("physics")) {
      if (!body["physics"].is_string() || (body["physics"] != "ode" && body["physics"] != "none"))
        return error_response(req, 400, "bad_request", "physics: must be \"ode\" (the physical world) or \"none\"");
      physics = body["physics"] == "ode";
    }
    std::string scenario = "fig12", object;
    if (body.contains("scenario")) {
      if (!body["scenario"].is_string()) return error_response(req, 400, "bad_request", "scenario: must be a string");
      scenario = body["scenario"].get<std::string>();
    }
    if (body.contains("object")) {
      if (!body["object"].is_string()) return error_response(req, 400, "bad_request", "object: must be a string");
      object = body["object"].get<std::string>();
      if (mgr.model().object_index(object) < 0)
        return error_response(req, 400, "unknown_object", "object '" + object + "' does not exist in the scene");
    }
    engine::Params params = mgr.model().defaults;
    if (body.contains("profile")) {  // a table of parameter values on top of the defaults; params then override it
      if (!body["profile"].is_string()) return error_response(req, 400, "bad_request", "profile: must be a string");
      try {
        engine::apply_profile(params, body["profile"].get<std::string>());
      } catch (const std::invalid_argument& e) {
        return error_response(req, 400, "unknown_profile", std::string("profile: ") + e.what());
      }
    }
    if (body.contains("params")) {
      if (!body["params"].is_object()) return error_response(req, 400, "bad_request", "params: must be an object of key: number");
      for (const auto& [k, v] : body["params"].items()) {
        if (!engine::find_param(k)) return error_response(req, 400, "unknown_param", "params." + k + ": unknown parameter");
        if (!v.is_number()) return error_response(req, 400, "bad_request", "params." + k + ": must be a number");
        try {
          engine::set_param(params, k, v.get<double>());
        } catch (const std::exception& e) {
          return error_response(req, 400, "out_of_range", "params." + k + ": " + e.what());
        }
      }
    }
    bool known = false;
    for (const auto& s : engine::scenarios()) known = known || scenario == s.name;
    if (!known) return error_response(req, 400, "unknown_scenario", "scenario '" + scenario + "' does not exist (GET /api/v1/scenarios)");
    try {
      auto s = mgr.create(scenario, params, object, physics);
      json out = s->summary();
      out["ws_url"] = "/api/v1/sessions/" + s->id + "/ws";
      auto res = json_response(req, 201, out);
      res.set(http::field::location, "/api/v1/sessions/" + s->id);
      return res;
    } catch (const AdmissionError& e) {
      return error_response(req, 503, "capacity", e.what());
    } catch (const std::exception& e) {
      return error_response(req, 400, "bad_request", e.what());
    }
  }
  // Mesh files the model names (object meshes, URDF mesh visuals): served by name, never by path.
  static const std::regex object_mesh_re(R"(^/meshes/objects/([A-Za-z0-9_.-]{1,128})$)");
  static const std::regex link_mesh_re(R"(^/meshes/links/([0-9]{1,6})/([0-9]{1,6})$)");
  std::smatch mesh_match;
  const bool object_mesh = std::regex_match(p, mesh_match, object_mesh_re);
  if (object_mesh || std::regex_match(p, mesh_match, link_mesh_re)) {
    if (method != http::verb::get) return error_response(req, 405, "method_not_allowed", "use GET");
    const engine::Model& model = mgr.model();
    std::string file;
    if (object_mesh) {
      const int i = model.object_index(mesh_match[1].str());
      if (i >= 0) file = model.objects[static_cast<std::size_t>(i)].mesh_path;
      if (file.empty()) return error_response(req, 404, "not_found", "no mesh object '" + mesh_match[1].str() + "'");
    } else {
      const std::size_t link = std::stoul(mesh_match[1].str()), visual = std::stoul(mesh_match[2].str());
      if (link < model.robot.links.size() && visual < model.robot.links[link].visuals.size())
        file = model.robot.links[link].visuals[visual].mesh_path;
      if (file.empty()) return error_response(req, 404, "not_found", "link " + mesh_match[1].str() + " has no mesh visual " + mesh_match[2].str());
    }
    return mesh_file_response(req, file);
  }
  static const std::regex session_re(R"(^/sessions/([^/]*)(/commands|/telemetry)?$)");
  std::smatch m;
  if (std::regex_match(p, m, session_re)) {
    const std::string id = m[1].str(), sub = m[2].str();
    static const std::regex id_re("^s[0-9]{1,12}$");
    if (!std::regex_match(id, id_re)) return error_response(req, 400, "bad_id", "'" + id.substr(0, 40) + "' is not a session id (s<number>)");
    auto s = mgr.find(id);
    if (!s) return error_response(req, 404, "unknown_session", "session '" + id + "' does not exist");
    s->touch();
    if (sub.empty()) {
      if (method == http::verb::get) return json_response(req, 200, s->inspect());
      if (method == http::verb::delete_) {
        for (const auto& c : s->clients()) c->close_with("the session was deleted");
        mgr.remove(id);
        return json_response(req, 200, {{"deleted", id}});
      }
      return error_response(req, 405, "method_not_allowed", "use GET or DELETE");
    }
    if (sub == "/commands") {
      if (method != http::verb::post) return error_response(req, 405, "method_not_allowed", "use POST");
      const json body = json::parse(req.body(), nullptr, false);
      if (body.is_discarded()) return error_response(req, 400, "malformed_json", "the body is not valid JSON");
      auto parsed = command_from_json(body, mgr.model(), s->object_name);
      if (auto* e = std::get_if<ApiError>(&parsed)) return json_response(req, 400, error_json(*e, body.is_object() && body.contains("id") ? body["id"] : json()));
      if (auto refused = engine::validate_for_driver(std::get<engine::Command>(parsed), s->physics, s->hardware))
        return json_response(req, 409, error_json(ApiError{"refused", *refused}, body.contains("id") ? body["id"] : json()));
      if (!s->post(std::get<engine::Command>(parsed)))
        return error_response(req, 503, "busy", "the session's command mailbox is full; retry shortly");
      json ack = {{"op", "ack"}, {"command", body["op"]}};
      if (body.contains("id")) ack["id"] = body["id"];
      return json_response(req, 202, ack);
    }
    // /telemetry
    if (method != http::verb::get) return error_response(req, 405, "method_not_allowed", "use GET");
    bool has = false;
    const std::string format = query_param(query, "format", has);
    const std::string fmt = has ? format : "csv";
    if (fmt != "csv" && fmt != "json") return error_response(req, 400, "bad_request", "format: must be csv or json");
    double from = -1e300, to = 1e300;
    const std::string from_s = query_param(query, "from", has);
    if (has && !parse_time(from_s, from)) return error_response(req, 400, "bad_request", "from: must be a finite number of seconds");
    const std::string to_s = query_param(query, "to", has);
    if (has && !parse_time(to_s, to)) return error_response(req, 400, "bad_request", "to: must be a finite number of seconds");
    if (fmt == "json") return json_response(req, 200, s->export_json(from, to));
    StringResponse res{http::status::ok, req.version()};
    res.set(http::field::server, "graspd");
    res.set(http::field::content_type, "text/csv; charset=utf-8");
    res.keep_alive(req.keep_alive());
    res.body() = s->export_csv(from, to);
    res.prepare_payload();
    return res;
  }
  return error_response(req, 404, "not_found", "unknown API path " + path);
}

}  // namespace graspd::server
