#include "server/json_codec.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <set>

#include "engine/grasp/evaluation.hpp"
#include "engine/model/params.hpp"

namespace graspd::server {
namespace {

using nlohmann::json;
using namespace graspd::engine;

ApiError bad(std::string field, std::string problem) { return {"bad_request", std::move(field) + ": " + std::move(problem)}; }

const std::set<std::string>& allowed_fields(CommandType t) {
  static const std::set<std::string> none{"op", "id"};
  static const std::set<std::string> step{"op", "id", "n"};
  static const std::set<std::string> reset{"op", "id", "scenario", "params"};
  static const std::set<std::string> set_params{"op", "id", "params"};
  static const std::set<std::string> drag_start{"op", "id", "point_world_m", "target_world_m", "object"};
  static const std::set<std::string> drag_move{"op", "id", "target_world_m"};
  static const std::set<std::string> disturb{"op", "id", "kind", "vector", "point_world_m", "duration_s", "object"};
  static const std::set<std::string> move_object{"op", "id", "position_m", "rpy_rad", "object"};
  static const std::set<std::string> time_scale{"op", "id", "scale"};
  switch (t) {
    case CommandType::Step: return step;
    case CommandType::Reset: return reset;
    case CommandType::SetParams: return set_params;
    case CommandType::DragStart: return drag_start;
    case CommandType::DragMove: return drag_move;
    case CommandType::Disturb: return disturb;
    case CommandType::MoveObject: return move_object;
    case CommandType::TimeScale: return time_scale;
    default: return none;
  }
}

std::optional<ApiError> read_number(const json& m, const char* field, double& out, bool required = true) {
  if (!m.contains(field)) {
    if (required) return bad(field, "missing (a number)");
    return std::nullopt;
  }
  const json& v = m[field];
  if (!v.is_number()) return bad(field, std::string("must be a number, not ") + v.type_name());
  out = v.get<double>();
  if (!std::isfinite(out)) return bad(field, "must be a finite number");
  return std::nullopt;
}

std::optional<ApiError> read_vec3(const json& m, const char* field, std::array<double, 3>& out, bool required = true) {
  if (!m.contains(field)) {
    if (required) return bad(field, "missing (an array of 3 numbers)");
    return std::nullopt;
  }
  const json& v = m[field];
  if (!v.is_array() || v.size() != 3) return bad(field, "must be an array of 3 numbers");
  for (std::size_t i = 0; i < 3; ++i) {
    if (!v[i].is_number()) return bad(std::string(field) + "[" + std::to_string(i) + "]", "must be a number");
    out[i] = v[i].get<double>();
    if (!std::isfinite(out[i])) return bad(std::string(field) + "[" + std::to_string(i) + "]", "must be a finite number");
  }
  return std::nullopt;
}

std::optional<ApiError> read_params(const json& m, Command& c, bool required) {
  if (!m.contains("params")) {
    if (required) return bad("params", "missing (an object of key: number)");
    return std::nullopt;
  }
  const json& p = m["params"];
  if (!p.is_object()) return bad("params", "must be an object of key: number");
  if (p.size() > kMaxParamAssignments)
    return bad("params", "at most " + std::to_string(kMaxParamAssignments) + " keys per command");
  for (const auto& [key, value] : p.items()) {
    if (find_param(key) == nullptr) return ApiError{"unknown_param", "params." + key + ": unknown parameter (GET /api/v1/params lists them)"};
    if (!value.is_number()) return bad("params." + key, std::string("must be a number, not ") + value.type_name());
    if (!add_param(c, key, value.get<double>())) return bad("params." + key, "key too long");
  }
  return std::nullopt;
}

std::optional<ApiError> check_object(const json& m, const Model& model, const std::string& object_name) {
  if (!m.contains("object")) return std::nullopt;
  if (!m["object"].is_string()) return bad("object", "must be a string (the object's name)");
  const std::string name = m["object"].get<std::string>();
  if (name != object_name) {
    const bool exists = model.object_index(name) >= 0;
    return ApiError{"unknown_object", "object '" + name + "' " +
                                          (exists ? "is not in this session" : "does not exist") +
                                          " (this session's object is '" + object_name + "')"};
  }
  return std::nullopt;
}

// --- a small allocation-light JSON writer for the frames ------------------------------------
struct Writer {
  std::string s;
  void raw(std::string_view v) { s.append(v); }
  void num(double v) {
    if (!std::isfinite(v)) {
      s.append("null");
      return;
    }
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 9);
    s.append(buf, r.ptr);
  }
  void integer(std::int64_t v) {
    char buf[24];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    s.append(buf, r.ptr);
  }
  void key(std::string_view k) {
    s.push_back('"');
    s.append(k);
    s.append("\":");
  }
  template <class C>
  void array(const C& values) {
    s.push_back('[');
    bool first = true;
    for (const auto& v : values) {
      if (!first) s.push_back(',');
      first = false;
      num(static_cast<double>(v));
    }
    s.push_back(']');
  }
  void pose(const PoseValues& p) {
    s.append("{\"p\":");
    array(p.position_m);
    s.append(",\"q\":");
    array(p.quaternion_wxyz);
    s.push_back('}');
  }
};

json pose_json(const PoseValues& p) { return {{"p", p.position_m}, {"q", p.quaternion_wxyz}}; }
json pose_json(const Pose& pose) { return pose_json(pose_values(pose)); }
json vec_json(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }
json num_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json shape_json(const Shape& shape) {
  return std::visit(
      [](const auto& s) -> json {
        using S = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<S, Sphere>) return {{"type", "sphere"}, {"radius_m", s.radius_m}};
        else if constexpr (std::is_same_v<S, Box>) return {{"type", "box"}, {"half_extents_m", vec_json(s.half_extents_m)}};
        else if constexpr (std::is_same_v<S, Cylinder>)
          return {{"type", "cylinder"}, {"radius_m", s.radius_m}, {"half_length_m", s.half_length_m}};
        else if constexpr (std::is_same_v<S, Capsule>)
          return {{"type", "capsule"}, {"radius_m", s.radius_m}, {"half_length_m", s.half_length_m}};
        else if constexpr (std::is_same_v<S, Ellipsoid>) return {{"type", "ellipsoid"}, {"radii_m", vec_json(s.radii_m)}};
        else {
          json v = json::array(), t = json::array();
          for (const Vec3& p : s.vertices_m) v.push_back(vec_json(p));
          for (const auto& tri : s.triangles) t.push_back({tri[0], tri[1], tri[2]});
          return {{"type", "mesh"}, {"vertices_m", v}, {"triangles", t}};
        }
      },
      shape);
}

const char* joint_type_name(JointType t) {
  switch (t) {
    case JointType::Revolute: return "revolute";
    case JointType::Prismatic: return "prismatic";
    case JointType::Fixed: return "fixed";
  }
  return "fixed";
}

}  // namespace

std::variant<Command, ApiError> command_from_json(const json& m, const Model& model, const std::string& object_name) {
  if (!m.is_object()) return bad("message", std::string("must be a JSON object, not ") + m.type_name());
  if (!m.contains("op")) return bad("op", "missing");
  if (!m["op"].is_string()) return bad("op", "must be a string");
  const std::string op = m["op"].get<std::string>();
  const auto type = command_type_from_name(op);
  if (!type) return ApiError{"unknown_op", "op '" + op + "' is not a command"};
  const auto& allowed = allowed_fields(*type);
  for (const auto& [key, value] : m.items())
    if (!allowed.count(key)) return ApiError{"unknown_field", "field '" + key + "' is not known for op '" + op + "'"};

  Command c;
  c.type = *type;
  switch (*type) {
    case CommandType::Pause:
    case CommandType::Resume:
    case CommandType::DragEnd:
    case CommandType::EStop:
    case CommandType::Recover:
      break;
    case CommandType::Step:
      if (m.contains("n")) {
        if (!m["n"].is_number_integer()) return bad("n", "must be an integer");
        const auto n = m["n"].get<std::int64_t>();
        if (n < 1 || n > kMaxStepsPerCommand) return bad("n", "must be in [1, " + std::to_string(kMaxStepsPerCommand) + "]");
        c.steps = n;
      }
      break;
    case CommandType::Reset:
      if (m.contains("scenario")) {
        if (!m["scenario"].is_string()) return bad("scenario", "must be a string");
        if (!copy_fixed(c.scenario, m["scenario"].get<std::string>())) return bad("scenario", "too long");
      }
      if (auto e = read_params(m, c, false)) return *e;
      break;
    case CommandType::SetParams:
      if (auto e = read_params(m, c, true)) return *e;
      break;
    case CommandType::DragStart:
      if (auto e = check_object(m, model, object_name)) return *e;
      if (auto e = read_vec3(m, "point_world_m", c.point_world_m)) return *e;
      if (auto e = read_vec3(m, "target_world_m", c.target_world_m, false)) return *e;
      if (!m.contains("target_world_m")) c.target_world_m = c.point_world_m;
      break;
    case CommandType::DragMove:
      if (auto e = read_vec3(m, "target_world_m", c.target_world_m)) return *e;
      break;
    case CommandType::Disturb: {
      if (auto e = check_object(m, model, object_name)) return *e;
      if (!m.contains("kind") || !m["kind"].is_string()) return bad("kind", "must be \"impulse\" or \"force\"");
      const std::string kind = m["kind"].get<std::string>();
      if (kind != "impulse" && kind != "force") return bad("kind", "must be \"impulse\" or \"force\", not '" + kind + "'");
      c.impulse = kind == "impulse";
      if (auto e = read_vec3(m, "vector", c.vector)) return *e;
      if (auto e = read_vec3(m, "point_world_m", c.point_world_m)) return *e;
      if (auto e = read_number(m, "duration_s", c.duration_s, !c.impulse)) return *e;
      break;
    }
    case CommandType::MoveObject:
      if (auto e = check_object(m, model, object_name)) return *e;
      if (auto e = read_vec3(m, "position_m", c.position_m)) return *e;
      if (m.contains("rpy_rad")) {
        if (auto e = read_vec3(m, "rpy_rad", c.rpy_rad)) return *e;
        c.has_rotation = true;
      }
      break;
    case CommandType::TimeScale:
      if (auto e = read_number(m, "scale", c.time_scale)) return *e;
      break;
  }
  if (auto problem = validate_command(model, c)) return ApiError{"out_of_range", *problem};
  return c;
}

json command_to_json(const Command& c) {
  json j = {{"op", command_name(c.type)}};
  auto arr = [](const std::array<double, 3>& a) { return json::array({a[0], a[1], a[2]}); };
  json params = json::object();
  for (std::uint32_t i = 0; i < c.param_count; ++i) params[std::string(fixed_view(c.params[i].key))] = c.params[i].value;
  switch (c.type) {
    case CommandType::Step: j["n"] = c.steps; break;
    case CommandType::Reset:
      if (!fixed_view(c.scenario).empty()) j["scenario"] = std::string(fixed_view(c.scenario));
      if (c.param_count) j["params"] = params;
      break;
    case CommandType::SetParams: j["params"] = params; break;
    case CommandType::DragStart: j["point_world_m"] = arr(c.point_world_m); j["target_world_m"] = arr(c.target_world_m); break;
    case CommandType::DragMove: j["target_world_m"] = arr(c.target_world_m); break;
    case CommandType::Disturb:
      j["kind"] = c.impulse ? "impulse" : "force";
      j["vector"] = arr(c.vector);
      j["point_world_m"] = arr(c.point_world_m);
      if (!c.impulse) j["duration_s"] = c.duration_s;
      break;
    case CommandType::MoveObject:
      j["position_m"] = arr(c.position_m);
      if (c.has_rotation) j["rpy_rad"] = arr(c.rpy_rad);
      break;
    case CommandType::TimeScale: j["scale"] = c.time_scale; break;
    default: break;
  }
  return j;
}

std::string telemetry_frame(const Model& model, const Snapshot& s, std::uint64_t seq) {
  (void)model;
  Writer w;
  w.s.reserve(4096);
  w.raw("{\"op\":\"telemetry\",\"seq\":");
  w.integer(static_cast<std::int64_t>(seq));
  w.raw(",\"t_s\":");
  w.num(s.t_s);
  w.raw(",\"tick\":");
  w.integer(s.tick);
  w.raw(",\"wall_ns\":");
  w.integer(s.wall_ns);
  w.raw(s.paused ? ",\"paused\":true" : ",\"paused\":false");
  w.raw(",\"time_scale\":");
  w.num(s.time_scale);
  w.raw(",\"eps\":{\"grasp\":");
  w.num(s.eps_grasp);
  w.raw(",\"contact\":");
  w.num(s.eps_contact);
  w.raw(",\"contact_true\":");
  w.num(s.eps_contact_true);
  for (std::size_t i = 0; i < 8; ++i) {
    w.raw(",\"");
    w.raw(kEvaluationNames[i]);
    w.raw("\":");
    w.num(s.eps_components[i]);
  }
  w.raw(",\"joint_limit_barrier\":");
  w.num(s.joint_limit_barrier);
  w.raw(",\"self_collision_barrier\":");
  w.num(s.self_collision_barrier);
  w.raw(",\"pad_alignment\":");
  w.num(s.pad_alignment);
  w.raw(",\"grip_balance\":");
  w.num(s.grip_balance);
  w.raw(",\"equilibrium\":");
  w.num(s.equilibrium);
  w.raw(",\"net_wrench_residual\":");
  w.num(s.net_wrench_residual);
  w.raw("},\"approach_active\":");
  w.raw(s.approach_active ? "true" : "false");
  w.raw(",\"contact_distance_m\":");
  w.array(s.contact_distance_m);
  w.raw(",\"contact_distance_true_m\":");
  w.array(s.contact_distance_true_m);
  w.raw(",\"theta_rad\":");
  w.array(s.theta_rad);
  w.raw(",\"palm\":");
  w.pose(s.world_T_palm);
  w.raw(",\"object\":");
  w.pose(s.world_T_object_true);
  w.raw(",\"object_estimate\":");
  w.pose(s.world_T_object_estimate);
  w.raw(",\"grasp_target\":");
  w.pose(s.grasp_target);
  w.raw(",\"links\":[");
  for (std::size_t i = 0; i < s.world_T_link.size(); ++i) {
    if (i) w.raw(",");
    w.pose(s.world_T_link[i]);
  }
  w.raw("],\"pads\":{\"touching\":");
  w.array(s.pad_touching);
  w.raw(",\"force_N\":");
  w.array(s.pad_force_N);
  w.raw(s.pads_provided ? ",\"provided\":true" : ",\"provided\":false");
  w.raw("},\"drag\":{\"active\":");
  w.raw(s.drag_active ? "true" : "false");
  w.raw(",\"target_world_m\":");
  w.array(s.drag_target_world_m);
  w.raw(",\"force_N\":");
  w.array(s.drag_force_N);
  w.raw("},\"disturbance\":{\"force_N\":");
  w.array(s.disturbance_force_N);
  w.raw(",\"count\":");
  w.integer(static_cast<std::int64_t>(s.disturbance_count));
  w.raw("}");
  if (s.driver_present) {
    w.raw(",\"safety\":{\"state\":\"");
    w.raw(safety_state_name(s.safety_state));
    w.raw("\",\"fault\":\"");
    w.raw(safety_fault_name(s.safety_fault));
    w.raw(s.driver_hardware ? "\",\"hardware\":true" : "\",\"hardware\":false");
    w.raw(",\"trips\":");
    w.integer(s.safety_trips);
    w.raw(",\"watchdog_bad_cycles\":");
    w.integer(s.watchdog_bad_cycles);
    w.raw(",\"state_age_s\":");
    w.num(s.driver_state_age_s);
    w.raw(",\"limit_hits\":{");
    for (int k = 0; k < kLimitKindCount; ++k) {
      if (k) w.raw(",");
      w.key(limit_kind_name(static_cast<LimitKind>(k)));
      w.integer(s.limit_hits[static_cast<std::size_t>(k)]);
    }
    w.raw("}}");
  } else {
    w.raw(",\"safety\":null");
  }
  w.raw("}");
  return std::move(w.s);
}

std::string timing_frame(const Snapshot& s) {
  Writer w;
  w.s.reserve(512);
  w.raw("{\"op\":\"timing\",\"t_s\":");
  w.num(s.t_s);
  w.raw(",\"stages_last_s\":{");
  for (int i = 0; i < kStageCount; ++i) {
    if (i) w.raw(",");
    w.key(stage_name(i));
    w.num(s.stage_last_s[static_cast<std::size_t>(i)]);
  }
  w.raw("},\"loop\":{\"ticks\":");
  w.integer(s.loop.ticks);
  w.raw(",\"missed_ticks\":");
  w.integer(s.loop.missed_ticks);
  w.raw(",\"max_consecutive_missed\":");
  w.integer(s.loop.max_consecutive_missed);
  w.raw(",\"lateness_p50_s\":");
  w.num(s.loop.lateness_p50_s);
  w.raw(",\"lateness_p99_s\":");
  w.num(s.loop.lateness_p99_s);
  w.raw(",\"lateness_max_s\":");
  w.num(s.loop.lateness_max_s);
  w.raw(",\"tick_cost_mean_s\":");
  w.num(s.loop.tick_cost_mean_s);
  w.raw("},\"events_dropped\":");
  w.integer(static_cast<std::int64_t>(s.events_dropped));
  w.raw("}");
  return std::move(w.s);
}

json event_json(const Event& e, std::uint64_t seq) {
  json values = json::array();
  for (double v : e.values) values.push_back(num_or_null(v));
  return {{"seq", seq}, {"t_s", e.t_s}, {"type", event_name(e.type)}, {"values", values}};
}

json snapshot_json(const Model& model, const Snapshot& s) {
  json j = json::parse(telemetry_frame(model, s, 0));
  j.erase("op");
  j.erase("seq");
  json t = json::parse(timing_frame(s));
  t.erase("op");
  t.erase("t_s");
  j["timing"] = t;
  return j;
}

json scene_json(const Model& model, int object) {
  json links = json::array();
  for (const LinkModel& l : model.robot.links) {
    json visuals = json::array();
    for (const LinkGeometry& g : l.visuals) {
      json v = {{"geometry", shape_json(g.shape)}, {"link_T_geometry", pose_json(g.link_T_geometry)}};
      if (!g.mesh_path.empty()) {
        v["mesh_file"] = std::filesystem::path(g.mesh_path).filename().string();
        v["mesh_scale"] = vec_json(g.mesh_scale);
        v["mesh_url"] = "/api/v1/meshes/links/" + std::to_string(links.size()) + "/" + std::to_string(visuals.size());
      }
      visuals.push_back(v);
    }
    links.push_back({{"name", l.name}, {"parent_joint", l.parent_joint}, {"visuals", visuals}});
  }
  json joints = json::array();
  for (const JointModel& jm : model.robot.joints)
    joints.push_back({{"name", jm.name},
                      {"type", joint_type_name(jm.type)},
                      {"parent_link", jm.parent_link},
                      {"child_link", jm.child_link},
                      {"parent_T_joint", pose_json(jm.parent_T_joint)},
                      {"axis", vec_json(jm.axis)},
                      {"lower", jm.lower_rad},
                      {"upper", jm.upper_rad},
                      {"dof", jm.dof}});
  json objects = json::array();
  for (std::size_t i = 0; i < model.objects.size(); ++i) {
    const ObjectModel& o = model.objects[i];
    json shape = shape_json(o.shape);
    if (!o.render_vertices_m.empty()) {
      json v = json::array(), t = json::array();
      for (const Vec3& p : o.render_vertices_m) v.push_back(vec_json(p));
      for (const auto& tri : o.render_triangles) t.push_back({tri[0], tri[1], tri[2]});
      shape["render_vertices_m"] = v;
      shape["render_triangles"] = t;
    }
    json entry = {{"name", o.name}, {"shape", shape}, {"mass_kg", o.mass_kg}, {"color", o.color},
                  {"in_session", static_cast<int>(i) == object}};
    if (!o.mesh_path.empty()) entry["mesh_url"] = "/api/v1/meshes/objects/" + o.name;
    objects.push_back(entry);
  }
  json pads = json::array();
  for (const PadModel& p : model.hand.pads)
    pads.push_back({{"name", p.name},
                    {"link", model.robot.links[static_cast<std::size_t>(p.link)].name},
                    {"position_link_m", vec_json(p.position_link_m)},
                    {"normal_link", vec_json(p.normal_link)},
                    {"radius_m", p.radius_m},
                    {"finger", p.finger}});
  json finger_joints = json::array();
  for (int dof : model.hand.finger_dofs)
    finger_joints.push_back(model.robot.joints[static_cast<std::size_t>(model.robot.dof_joints[static_cast<std::size_t>(dof)])].name);
  json fingers = json::array();
  for (const FingerModel& f : model.hand.fingers) fingers.push_back(f.name);
  return {{"frame", "world: z up, metres"},
          {"units", {{"length", "m"}, {"angle", "rad"}, {"time", "s"}, {"force", "N"}, {"impulse", "N s"},
                     {"quaternion", "w, x, y, z"}}},
          {"robot", {{"name", model.robot.name}, {"links", links}, {"joints", joints},
                     {"palm_link", model.robot.links[static_cast<std::size_t>(model.hand.palm_link)].name}}},
          {"objects", objects},
          {"object", model.objects[static_cast<std::size_t>(object)].name},
          {"table", {{"height_m", model.table.height_m},
                     {"half_extents_m", vec_json(model.table.half_extents_m)},
                     {"centre_xy_m", json::array({model.table.centre_xy_m.x(), model.table.centre_xy_m.y()})}}},
          {"camera", {{"world_T_camera", pose_json(model.camera.world_T_camera)}, {"fov_deg", model.camera.fov_deg}}},
          {"pads", pads},
          {"finger_joints", finger_joints},
          {"fingers", fingers},
          {"evaluation_names", kEvaluationNames}};
}

json params_json(const Params& values) {
  json out = json::array();
  for (const ParamSpec& s : param_specs())
    out.push_back({{"key", s.key}, {"value", values.*(s.member)}, {"unit", s.unit}, {"min", s.min}, {"max", s.max},
                   {"help", s.help}});
  return out;
}

json error_json(const ApiError& e, const json& id) {
  json j = {{"error", {{"code", e.code}, {"message", e.message}}}};
  if (!id.is_null()) j["id"] = id;
  return j;
}

}  // namespace graspd::server
