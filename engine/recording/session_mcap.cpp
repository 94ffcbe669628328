#include "engine/recording/session_mcap.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <ostream>
#include <set>
#include <sstream>

#include "engine/loop/recording_schema.hpp"
#include "engine/recording/mcap_reader.hpp"

namespace graspd::engine {

using nlohmann::json;

namespace {

constexpr const char* kJsonSchema = "jsonschema";

/// A number as JSON (null when not finite), %.9g precision.
void append_number(std::string& s, double v) {
  if (!std::isfinite(v)) {
    s += "null";
    return;
  }
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 9);
  s.append(buf, r.ptr);
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string media_type_of(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".urdf" || ext == ".xml") return "application/xml";
  if (ext == ".obj") return "model/obj";
  if (ext == ".stl") return "model/stl";
  if (ext == ".gltf") return "model/gltf+json";
  if (ext == ".glb") return "model/gltf-binary";
  if (ext == ".json") return "application/json";
  return "application/octet-stream";
}

json object_schema(const char* title, json properties, std::vector<std::string> required = {}) {
  json s = {{"$schema", "https://json-schema.org/draft/2020-12/schema"},
            {"title", title},
            {"type", "object"},
            {"properties", std::move(properties)}};
  if (!required.empty()) s["required"] = required;
  return s;
}

std::string events_schema() {
  return object_schema("graspd.Event",
                       {{"seq", {{"type", "integer"}}},
                        {"t_s", {{"type", "number"}, {"description", "session time (s)"}}},
                        {"type", {{"type", "string"}, {"description", "touch, release, impulse, numerical_fault, ..."}}},
                        {"values", {{"type", "array"}, {"items", {{"type", "number"}}},
                                    {"description", "displacement (m), wrench (N, N m) or codes, by type"}}}},
                       {"t_s", "type", "values"})
      .dump();
}

std::string params_schema() {
  json values = json::object();
  for (const ParamSpec& s : param_specs())
    values[s.key] = {{"type", "number"}, {"description", std::string(s.help) + " (" + s.unit + ")"},
                     {"minimum", s.min}, {"maximum", s.max}};
  return object_schema("graspd.Params",
                       {{"t_s", {{"type", "number"}}},
                        {"reason", {{"enum", {"initial", "set_params", "reset"}}}},
                        {"values", {{"type", "object"}, {"properties", values}}}},
                       {"t_s", "reason", "values"})
      .dump();
}

std::string safety_schema() {
  return object_schema("graspd.Safety",
                       {{"t_s", {{"type", "number"}}},
                        {"driver_present", {{"type", "boolean"}}},
                        {"driver_hardware", {{"type", "boolean"}}},
                        {"state", {{"enum", {"UNCONFIGURED", "INACTIVE", "ACTIVE", "FAULT"}}}},
                        {"fault", {{"type", "string"}}},
                        {"trips", {{"type", "integer"}}},
                        {"limit_hits", {{"type", "object"}}},
                        {"watchdog_bad_cycles", {{"type", "integer"}}}},
                       {"t_s", "state", "fault"})
      .dump();
}

std::string scene_schema() {
  return object_schema("graspd.Scene",
                       {{"scene", {{"type", "object"}, {"description", "robot links, pads, object, table, camera"}}},
                        {"scenario", {{"type", "string"}}},
                        {"object", {{"type", "string"}}}},
                       {"scene"})
      .dump();
}

}  // namespace

std::string state_json_schema(const Model& model, const std::vector<std::string>& columns) {
  // Ordered: the properties keep the columns' order (graspd export writes them so). Units and
  // descriptions from the recording schema (engine/loop/recording_schema.hpp).
  std::map<std::string, ColumnSpec> specs;
  for (ColumnSpec& c : recording_schema(model)) specs.emplace(c.name, std::move(c));
  nlohmann::ordered_json props = nlohmann::ordered_json::object();
  for (const std::string& c : columns) {
    props[c] = {{"type", {"number", "null"}}};
    if (const auto it = specs.find(c); it != specs.end()) {
      props[c]["description"] = it->second.description;
      props[c]["unit"] = it->second.unit;
    }
  }
  nlohmann::ordered_json s = {{"$schema", "https://json-schema.org/draft/2020-12/schema"},
                              {"title", "graspd.State"},
                              {"description", "one 1 kHz tick of a graspd session: the recording's columns"},
                              {"type", "object"},
                              {"properties", props},
                              {"required", {"t"}}};
  return s.dump();
}

SessionMcap::SessionMcap(const std::string& path, const Model& model, std::vector<std::string> columns,
                         SessionMcapInfo info, McapWriterOptions options)
    : writer_(path, [&] {
        if (options.profile.empty()) options.profile = "graspd";
        return options;
      }()),
      columns_(std::move(columns)),
      info_(std::move(info)) {
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    field_prefix_.push_back((i ? "," : "{") + json(columns_[i]).dump() + ":");
    if (columns_[i] == "t") t_column_ = static_cast<int>(i);
  }
  state_ = writer_.add_channel(writer_.add_schema("graspd.State", kJsonSchema, state_json_schema(model, columns_)),
                               "/graspd/state", "json", {{"rate_hz", "1000"}});
  events_ = writer_.add_channel(writer_.add_schema("graspd.Event", kJsonSchema, events_schema()), "/graspd/events", "json");
  params_ = writer_.add_channel(writer_.add_schema("graspd.Params", kJsonSchema, params_schema()), "/graspd/params", "json");
  scene_ = writer_.add_channel(writer_.add_schema("graspd.Scene", kJsonSchema, scene_schema()), "/graspd/scene", "json");
  safety_ = writer_.add_channel(writer_.add_schema("graspd.Safety", kJsonSchema, safety_schema()), "/graspd/safety", "json");
  std::map<std::string, std::string> meta = info_.extra_metadata;
  meta["scenario"] = info_.scenario;
  meta["object"] = info_.object;
  meta["seed"] = std::to_string(info_.seed);
  meta["physics"] = info_.physics ? "ode" : "none";
  meta["robot"] = model.robot.name;
  writer_.write_metadata("graspd", meta);
  write_scene(model);
}

void SessionMcap::write_scene(const Model& model) {
  const std::uint64_t t0 = info_.time_base_ns;
  std::set<std::string> files;  // each file once
  auto attach = [&](const std::string& file) {
    if (file.empty() || !files.insert(file).second) return;
    const std::string data = read_file(file);
    if (data.empty() || data.size() > (64u << 20)) return;
    writer_.write_attachment(std::filesystem::path(file).filename().string(), media_type_of(file), t0, t0, data);
  };
  attach(model.robot.urdf_path);
  for (const LinkModel& l : model.robot.links)
    for (const LinkGeometry& g : l.visuals) attach(g.mesh_path);
  for (const ObjectModel& o : model.objects)
    if (o.name == info_.object) attach(o.mesh_path);
  json scene = json::object();
  if (!info_.scene_json.empty()) scene = json::parse(info_.scene_json);
  const json message = {{"scene", scene}, {"scenario", info_.scenario}, {"object", info_.object}};
  writer_.write_message(scene_, 0, t0, t0, message.dump());
}

std::uint64_t SessionMcap::log_time_ns(double t_s, bool row) {
  // Rows come in time order but for a reset, which restarts the session's clock: the offset
  // keeps the log time increasing. Other messages take the offset as it is.
  if (row && t_s + t_offset_s_ < last_row_t_s_ - 1e-9) t_offset_s_ = last_row_t_s_ + 0.001 - t_s;
  const double t = std::max(0.0, t_s + t_offset_s_);
  if (row) last_row_t_s_ = std::max(last_row_t_s_, t);
  return info_.time_base_ns + static_cast<std::uint64_t>(std::llround(t * 1e9));
}

void SessionMcap::write_row(std::span<const double> row) {
  const double t_s = t_column_ >= 0 ? row[static_cast<std::size_t>(t_column_)] : 0.0;
  const std::uint64_t at = log_time_ns(t_s, true);
  text_.clear();
  for (std::size_t i = 0; i < row.size() && i < columns_.size(); ++i) {
    text_ += field_prefix_[i];
    append_number(text_, row[i]);
  }
  text_ += '}';
  writer_.write_message(state_, state_seq_++, at, at, text_);
}

void SessionMcap::write_event(const Event& e, std::uint64_t seq) {
  const std::uint64_t at = log_time_ns(e.t_s, false);
  text_ = "{\"seq\":" + std::to_string(seq) + ",\"t_s\":";
  append_number(text_, e.t_s);
  text_ += ",\"type\":\"";
  text_ += event_name(e.type);
  text_ += "\",\"values\":[";
  for (std::size_t i = 0; i < e.values.size(); ++i) {
    if (i) text_ += ',';
    append_number(text_, e.values[i]);
  }
  text_ += "]}";
  writer_.write_message(events_, event_seq_++, at, at, text_);
}

void SessionMcap::write_params(double t_s, const Params& params, const std::string& reason) {
  json values = json::object();
  for (const ParamSpec& s : param_specs()) values[s.key] = params.*(s.member);
  const std::uint64_t at = log_time_ns(t_s, false);
  writer_.write_message(params_, params_seq_++, at, at,
                        json{{"t_s", t_s}, {"reason", reason}, {"values", values}}.dump());
}

void SessionMcap::write_safety(double t_s, const SafetyRecord& s) {
  json hits = json::object();
  for (int k = 0; k < kLimitKindCount; ++k) hits[limit_kind_name(static_cast<LimitKind>(k))] = s.limit_hits[static_cast<std::size_t>(k)];
  const json j = {{"t_s", t_s},
                  {"driver_present", s.driver_present},
                  {"driver_hardware", s.driver_hardware},
                  {"state", safety_state_name(s.state)},
                  {"fault", safety_fault_name(s.fault)},
                  {"trips", s.trips},
                  {"limit_hits", hits},
                  {"watchdog_bad_cycles", s.watchdog_bad_cycles}};
  const std::uint64_t at = log_time_ns(t_s, false);
  writer_.write_message(safety_, safety_seq_++, at, at, j.dump());
}

std::size_t export_state_csv(const std::string& mcap_path, std::ostream& out) {
  const McapContents file = read_mcap_file(mcap_path);
  const McapChannel* state = find_channel(file, "/graspd/state");
  if (!state) throw std::runtime_error(mcap_path + ": no /graspd/state channel (not a graspd recording)");
  const auto schema = file.schemas.find(state->schema_id);
  if (schema == file.schemas.end()) throw std::runtime_error(mcap_path + ": the state channel has no schema");
  // The columns in the schema's order (written with an order-keeping JSON object).
  std::vector<std::string> columns;
  const auto schema_json = nlohmann::ordered_json::parse(schema->second.data);
  for (const auto& [key, v] : schema_json.at("properties").items()) columns.push_back(key);
  if (columns.empty()) throw std::runtime_error(mcap_path + ": the state schema lists no columns");
  for (std::size_t i = 0; i < columns.size(); ++i) out << (i ? "," : "") << columns[i];
  out << '\n';
  std::size_t rows = 0;
  std::string line;
  for (const McapMessage& m : file.messages) {
    if (m.channel_id != state->id) continue;
    const json row = json::parse(m.data);
    line.clear();
    for (std::size_t i = 0; i < columns.size(); ++i) {
      if (i) line += ',';
      const auto it = row.find(columns[i]);
      if (it != row.end() && it->is_number()) append_number(line, it->get<double>());
    }
    line += '\n';
    out << line;
    ++rows;
  }
  return rows;
}

}  // namespace graspd::engine
