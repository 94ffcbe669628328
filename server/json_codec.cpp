#include "server/json_codec.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>

#include "engine/grasp/evaluation.hpp"
#include "engine/loop/recording_schema.hpp"
#include "engine/model/params.hpp"

namespace graspd::server {
namespace {

using nlohmann::json;
using namespace graspd::engine;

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
        else if constexpr (std::is_same_v<S, ConvexParts>) {  // a non-convex mesh: its hull, and how many parts
          json j = shape_json(Shape(s.hull));
          j["convex_parts"] = s.parts.size();
          return j;
        } else {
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

namespace {

/// The recording schema's columns that the telemetry frame places in its object `object`
/// (ColumnGroup::telemetry), as members in the schema's order, each after a comma unless it
/// opens the object (`first`). Values from the snapshot's row.
void schema_members(Writer& w, const Model& model, const Snapshot& s, std::string_view object, bool first) {
  std::size_t c = 0;
  for (const ColumnGroup& g : recording_groups()) {
    const auto n = static_cast<std::size_t>(group_width(model, g));
    if (g.telemetry.object != nullptr && object == g.telemetry.object && c + n <= s.columns.size()) {
      const std::span<const double> values(s.columns.data() + c, n);
      for (std::size_t i = 0; i < (g.telemetry.key ? 1 : n); ++i) {
        if (!first) w.raw(",");
        first = false;
        w.key(g.telemetry.key ? g.telemetry.key : kEvaluationNames[i]);  // a null key: PerEvaluation
        if (g.telemetry.key == nullptr) w.num(values[i]);
        else if (g.repeat != ColumnRepeat::One) w.array(values);
        else if (std::string_view(g.unit) == "bool") w.raw(values[0] != 0.0 ? "true" : "false");
        else w.num(values[0]);
      }
    }
    c += n;
  }
}

void pose_member(Writer& w, std::string_view key, const PoseValues& pose) {
  w.raw(",");
  w.key(key);
  w.pose(pose);
}

/// "pads":{...}, "drag":{...}, "disturbance":{...}: the contact sensors and the forces applied.
void contact_and_force_fields(Writer& w, const Model& model, const Snapshot& s) {
  w.raw(",\"pads\":{\"touching\":");
  w.array(s.pad_touching);
  schema_members(w, model, s, "pads", false);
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
}

/// "safety":{...} of a session with a driver, else "safety":null.
void safety_field(Writer& w, const Snapshot& s) {
  if (!s.driver_present) {
    w.raw(",\"safety\":null");
    return;
  }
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
}

/// The telemetry fields of a snapshot, without braces: "t_s":...,...,"safety":... The members
/// that mirror recording columns (the eps object, contact distances, approach, pad forces) are
/// named and ordered by the recording schema.
void telemetry_fields(Writer& w, const Model& model, const Snapshot& s) {
  w.raw("\"t_s\":");
  w.num(s.t_s);
  w.raw(",\"tick\":");
  w.integer(s.tick);
  w.raw(",\"wall_ns\":");
  w.integer(s.wall_ns);
  w.raw(s.paused ? ",\"paused\":true" : ",\"paused\":false");
  w.raw(",\"time_scale\":");
  w.num(s.time_scale);
  w.raw(",\"eps\":{");
  schema_members(w, model, s, "eps", true);
  w.raw("}");
  schema_members(w, model, s, "", false);
  w.raw(",\"theta_rad\":");
  w.array(s.theta_rad);
  pose_member(w, "palm", s.world_T_palm);
  pose_member(w, "object", s.world_T_object_true);
  pose_member(w, "object_estimate", s.world_T_object_estimate);
  pose_member(w, "grasp_target", s.grasp_target);
  w.raw(",\"links\":[");
  for (std::size_t i = 0; i < s.world_T_link.size(); ++i) {
    if (i) w.raw(",");
    w.pose(s.world_T_link[i]);
  }
  w.raw("]");
  contact_and_force_fields(w, model, s);
  safety_field(w, s);
}

/// The timing fields of a snapshot, without braces: "stages_last_s":{...},...,"events_dropped":N
void timing_fields(Writer& w, const Snapshot& s) {
  w.raw("\"stages_last_s\":{");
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
}

}  // namespace

std::string telemetry_frame(const Model& model, const Snapshot& s, std::uint64_t seq) {
  Writer w;
  w.s.reserve(4096);
  w.raw("{\"op\":\"telemetry\",\"seq\":");
  w.integer(static_cast<std::int64_t>(seq));
  w.raw(",");
  telemetry_fields(w, model, s);
  w.raw("}");
  return std::move(w.s);
}

std::string timing_frame(const Snapshot& s) {
  Writer w;
  w.s.reserve(512);
  w.raw("{\"op\":\"timing\",\"t_s\":");
  w.num(s.t_s);
  w.raw(",");
  timing_fields(w, s);
  w.raw("}");
  return std::move(w.s);
}

json event_json(const Event& e, std::uint64_t seq) {
  json values = json::array();
  for (double v : e.values) values.push_back(num_or_null(v));
  return {{"seq", seq}, {"t_s", e.t_s}, {"type", event_name(e.type)}, {"values", values}};
}

std::string snapshot_text(const Model& model, const Snapshot& s) {
  Writer w;
  w.s.reserve(4608);
  w.raw("{");
  telemetry_fields(w, model, s);
  w.raw(",\"timing\":{");
  timing_fields(w, s);
  w.raw("}}");
  return std::move(w.s);
}

std::string with_raw_member(const json& object, std::string_view key, std::string_view raw_json) {
  const std::string rest = object.dump();  // "{...}"
  std::string text;
  text.reserve(rest.size() + key.size() + raw_json.size() + 4);
  text.append("{\"").append(key).append("\":").append(raw_json);
  if (rest.size() > 2) text.append(",");
  text.append(rest, 1, std::string::npos);
  return text;
}

namespace {

/// The recording schema's columns: name, unit, description and, where the telemetry frame
/// carries the value, its JSON pointer there.
json recording_columns_json(const Model& model) {
  json out = json::array();
  for (const ColumnSpec& c : recording_schema(model)) {
    json column = {{"name", c.name}, {"unit", c.unit}, {"description", c.description}};
    if (!c.telemetry.empty()) column["telemetry"] = c.telemetry;
    out.push_back(std::move(column));
  }
  return out;
}

}  // namespace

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
          {"evaluation_names", kEvaluationNames},
          {"recording_columns", recording_columns_json(model)}};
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
