// Commands as JSON: the one reader (parse_command), the writer and the JSON Schema, all from the
// structs' fields(). Runs on the network threads; the loop thread never parses.
#include "engine/loop/commands.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace graspd::engine {

using nlohmann::json;

namespace {

template <class T>
struct IsOptional : std::false_type {};
template <class T>
struct IsOptional<std::optional<T>> : std::true_type {};
template <class T>
struct IsFixedString : std::false_type {};
template <std::size_t N>
struct IsFixedString<FixedString<N>> : std::true_type {};

template <class T>
using Plain = typename std::conditional_t<IsOptional<T>::value, T, std::optional<T>>::value_type;

constexpr const char* kDisturbKinds[] = {"impulse", "force"};

[[noreturn]] void fail(const char* code, const std::string& field, const std::string& problem) {
  throw CommandError(code, field + ": " + problem);
}

std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

/// The range of a number as text: "[1, 60000]", "(0, 10]".
std::string range_text(const FieldRule& r) {
  return (r.exclusive_min ? "(" : "[") + number_text(r.min) + ", " + number_text(r.max) + "]";
}

void check_number_range(double v, const std::string& field, const FieldRule& r) {
  if (!std::isfinite(v)) fail("bad_request", field, "must be a finite number");
  const bool low = r.exclusive_min ? v <= r.min : v < r.min;
  if (low || v > r.max)
    fail("out_of_range", field, number_text(v) + " is outside " + range_text(r) + (*r.unit ? std::string(" ") + r.unit : ""));
}

// --- reading one value, by the member's type ------------------------------------------------
void read_value(const json& v, const std::string& f, const FieldRule& r, std::int64_t& out) {
  if (!v.is_number_integer()) fail("bad_request", f, std::string("must be an integer, not ") + v.type_name());
  if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
    fail("out_of_range", f, "is outside " + range_text(r));
  out = v.get<std::int64_t>();
  check_number_range(static_cast<double>(out), f, r);
}

void read_value(const json& v, const std::string& f, const FieldRule& r, double& out) {
  if (!v.is_number()) fail("bad_request", f, std::string("must be a number, not ") + v.type_name());
  out = v.get<double>();
  check_number_range(out, f, r);
}

void read_value(const json& v, const std::string& f, const FieldRule& r, Vec3Values& out) {
  if (!v.is_array() || v.size() != 3) fail("bad_request", f, "must be an array of 3 numbers");
  for (std::size_t i = 0; i < 3; ++i) {
    const std::string fi = f + "[" + std::to_string(i) + "]";
    if (!v[i].is_number()) fail("bad_request", fi, std::string("must be a number, not ") + v[i].type_name());
    out[i] = v[i].get<double>();
    if (!std::isfinite(out[i])) fail("bad_request", fi, "must be a finite number");
  }
  const double n = std::sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2]);
  if (n > r.max)
    fail("out_of_range", f, "has magnitude " + number_text(n) + " " + r.unit + ", more than the limit " + number_text(r.max) + " " + r.unit);
}

template <std::size_t N>
void read_value(const json& v, const std::string& f, const FieldRule&, FixedString<N>& out) {
  if (!v.is_string()) fail("bad_request", f, std::string("must be a string, not ") + v.type_name());
  if (!out.assign(v.get_ref<const std::string&>()))
    fail("bad_request", f, "longer than " + std::to_string(FixedString<N>::capacity()) + " bytes");
}

void read_value(const json& v, const std::string& f, const FieldRule&, DisturbKind& out) {
  if (!v.is_string()) fail("bad_request", f, "must be \"impulse\" or \"force\"");
  const std::string& s = v.get_ref<const std::string&>();
  if (s == kDisturbKinds[0]) out = DisturbKind::Impulse;
  else if (s == kDisturbKinds[1]) out = DisturbKind::Force;
  else fail("bad_request", f, "must be \"impulse\" or \"force\", not '" + s + "'");
}

/// One key: number of a parameter object, checked; the one parameter reader of the API.
ParamAssignment read_param(const std::string& field, const std::string& key, const json& value) {
  const std::string fk = field + "." + key;
  const auto id = param_id(key);
  if (!id) fail("unknown_param", fk, "unknown parameter (GET /api/v1/params lists them)");
  if (!value.is_number()) fail("bad_request", fk, std::string("must be a number, not ") + value.type_name());
  const double x = value.get<double>();
  if (auto problem = param_value_problem(*id, x)) fail(std::isfinite(x) ? "out_of_range" : "bad_request", fk, *problem);
  return {*id, x};
}

void read_value(const json& v, const std::string& f, const FieldRule&, ParamList& out) {
  if (!v.is_object()) fail("bad_request", f, "must be an object of key: number");
  if (v.size() > kMaxParamAssignments) fail("bad_request", f, "at most " + std::to_string(kMaxParamAssignments) + " keys per command");
  for (const auto& [key, value] : v.items()) {
    const ParamAssignment a = read_param(f, key, value);
    out.add(a.id, a.value);
  }
}

// --- writing one value ------------------------------------------------------------------------
json write_value(std::int64_t v) { return v; }
json write_value(double v) { return v; }
json write_value(const Vec3Values& v) { return json::array({v[0], v[1], v[2]}); }
template <std::size_t N>
json write_value(const FixedString<N>& v) { return std::string(v.view()); }
json write_value(DisturbKind k) { return kDisturbKinds[static_cast<int>(k)]; }
json write_value(const ParamList& l) {
  json out = json::object();
  for (const ParamAssignment& a : l) out[param_spec(a.id).key] = a.value;
  return out;
}

// --- the JSON Schema of one value ---------------------------------------------------------------
template <class T>
json schema_of(const FieldRule& r) {
  json s;
  if constexpr (std::is_same_v<T, std::int64_t> || std::is_same_v<T, double>) {
    s["type"] = std::is_same_v<T, double> ? "number" : "integer";
    const auto bound = [](double v) { return std::is_same_v<T, double> ? json(v) : json(static_cast<std::int64_t>(v)); };
    if (std::isfinite(r.min)) s[r.exclusive_min ? "exclusiveMinimum" : "minimum"] = bound(r.min);
    if (std::isfinite(r.max)) s["maximum"] = bound(r.max);
  } else if constexpr (std::is_same_v<T, Vec3Values>) {
    s = {{"type", "array"}, {"items", {{"type", "number"}}}, {"minItems", 3}, {"maxItems", 3}};
    if (std::isfinite(r.max)) s["x-max-norm"] = r.max;  // |v| <= max, a rule JSON Schema cannot say
  } else if constexpr (IsFixedString<T>::value) {
    s = {{"type", "string"}, {"maxLength", T::capacity()}};
  } else if constexpr (std::is_same_v<T, DisturbKind>) {
    s["enum"] = kDisturbKinds;
  } else {
    static_assert(std::is_same_v<T, ParamList>);
    s = {{"type", "object"}, {"maxProperties", kMaxParamAssignments}, {"additionalProperties", {{"type", "number"}}}};
  }
  return s;
}

template <class T>
constexpr bool field_required(const FieldRule& r) {
  return !IsOptional<T>::value && r.required;
}

// --- whole structs, from their fields() ---------------------------------------------------------
template <class S>
bool has_field(std::string_view name) {
  return std::apply([&](const auto&... f) { return ((name == f.name) || ... || false); }, S::fields());
}

template <class S>
void read_struct(const json& m, S& out) {
  for (const auto& [key, value] : m.items())
    if (key != "op" && key != "id" && !has_field<S>(key))
      throw CommandError("unknown_field", "field '" + key + "' is not known for op '" + S::kOp + "'");
  // A wrong present field is named before a missing one: what the client sent comes first.
  const char* missing = nullptr;
  std::apply(
      [&](const auto&... f) {
        (
            [&] {
              using T = std::remove_cvref_t<decltype(out.*(f.member))>;
              const auto it = m.find(f.name);
              if (it == m.end()) {
                if (field_required<T>(f.rule) && missing == nullptr) missing = f.name;  // reported after the present fields
                return;
              }
              Plain<T> value{};
              read_value(*it, f.name, f.rule, value);
              out.*(f.member) = value;
            }(),
            ...);
      },
      S::fields());
  if (missing != nullptr) fail("bad_request", missing, "missing");
}

template <class S>
json write_struct(const S& c) {
  json j = {{"op", S::kOp}};
  std::apply(
      [&](const auto&... f) {
        (
            [&] {
              const auto& v = c.*(f.member);
              using T = std::remove_cvref_t<decltype(v)>;
              if constexpr (IsOptional<T>::value) {
                if (v) j[f.name] = write_value(*v);
              } else if constexpr (std::is_same_v<T, ParamList>) {
                if (f.rule.required || v.count > 0) j[f.name] = write_value(v);
              } else {
                j[f.name] = write_value(v);
              }
            }(),
            ...);
      },
      S::fields());
  return j;
}

template <class S>
json schema_struct() {
  json props = {{"op", {{"const", S::kOp}}}, {"id", {{"type", json::array({"string", "integer"})}}}};
  json required = json::array({"op"});
  std::apply(
      [&](const auto&... f) {
        (
            [&] {
              using T = std::remove_cvref_t<decltype(std::declval<S>().*(f.member))>;
              json s = schema_of<Plain<T>>(f.rule);
              if (*f.rule.help) s["description"] = f.rule.help;
              props[f.name] = s;
              if (field_required<T>(f.rule)) required.push_back(f.name);
            }(),
            ...);
      },
      S::fields());
  return {{"type", "object"}, {"additionalProperties", false}, {"required", required}, {"properties", props}};
}

// --- the rules across fields and the session ------------------------------------------------------
void check_object(const std::optional<ObjectName>& object, const CommandContext& ctx) {
  if (!object || object->view() == ctx.object_name) return;
  const std::string name(object->view());
  const bool exists = ctx.model != nullptr && ctx.model->object_index(name) >= 0;
  throw CommandError("unknown_object", "object '" + name + "' " + (exists ? "is not in this session" : "does not exist") +
                                           " (this session's object is '" + ctx.object_name + "')");
}

void check(const cmd::Reset& c, const CommandContext& ctx) {
  if (c.scenario && ctx.check_scenario)
    if (auto problem = ctx.check_scenario(c.scenario->view())) throw CommandError(problem->code, "scenario: " + problem->message);
}
void check(const cmd::SetParams& c, const CommandContext&) {
  if (c.params.count == 0) fail("bad_request", "params", "give at least one key");
}
void check(const cmd::DragStart& c, const CommandContext& ctx) { check_object(c.object, ctx); }
void check(const cmd::MoveObject& c, const CommandContext& ctx) { check_object(c.object, ctx); }
void check(const cmd::Disturb& c, const CommandContext& ctx) {
  check_object(c.object, ctx);
  if (c.kind == DisturbKind::Impulse) {
    const double n = std::sqrt(c.vector[0] * c.vector[0] + c.vector[1] * c.vector[1] + c.vector[2] * c.vector[2]);
    if (n > kMaxImpulse_Ns)
      fail("out_of_range", "vector", "has magnitude " + number_text(n) + " N s, more than the limit " +
                                         number_text(kMaxImpulse_Ns) + " N s of an impulse");
  } else if (!c.duration_s) {
    fail("bad_request", "duration_s", "missing (a force needs a duration in (0, 10] s)");
  }
}
template <class S>
void check(const S&, const CommandContext&) {}

template <class S>
Command parse_as(const json& m, const CommandContext& ctx) {
  S c;
  read_struct(m, c);
  check(c, ctx);
  return c;
}

template <class S>
bool simulation_only() {
  return std::is_same_v<S, cmd::Pause> || std::is_same_v<S, cmd::Step> || std::is_same_v<S, cmd::TimeScale> ||
         std::is_same_v<S, cmd::MoveObject> || std::is_same_v<S, cmd::DragStart> || std::is_same_v<S, cmd::DragMove> ||
         std::is_same_v<S, cmd::DragEnd> || std::is_same_v<S, cmd::Disturb>;
}

/// The ops in the variant's order, and the parser of each.
template <std::size_t... I>
constexpr std::array<const char*, sizeof...(I)> op_names(std::index_sequence<I...>) {
  return {std::variant_alternative_t<I, Command>::kOp...};
}
constexpr auto kOps = op_names(std::make_index_sequence<std::variant_size_v<Command>>{});

using Parser = Command (*)(const json&, const CommandContext&);
template <std::size_t... I>
constexpr std::array<Parser, sizeof...(I)> parsers(std::index_sequence<I...>) {
  return {&parse_as<std::variant_alternative_t<I, Command>>...};
}
constexpr auto kParsers = parsers(std::make_index_sequence<std::variant_size_v<Command>>{});

}  // namespace

const char* command_name(const Command& command) { return kOps[command.index()]; }

std::span<const char* const> command_ops() { return kOps; }

bool is_command_op(std::string_view op) {
  return std::find_if(kOps.begin(), kOps.end(), [&](const char* o) { return op == o; }) != kOps.end();
}

std::optional<CommandProblem> params_from_json(const json& object, const std::string& field, Params& params) {
  if (!object.is_object()) return CommandProblem{"bad_request", field + ": must be an object of key: number"};
  try {
    for (const auto& [key, value] : object.items()) {
      const ParamAssignment a = read_param(field, key, value);
      params.*(param_spec(a.id).member) = a.value;
    }
  } catch (const CommandError& e) {
    return CommandProblem{e.code, e.what()};
  }
  return std::nullopt;
}

std::optional<CommandProblem> envelope_id_problem(const json& m) {
  if (!m.is_object() || !m.contains("id")) return std::nullopt;
  const json& id = m["id"];
  if (id.is_string() || id.is_number_integer()) return std::nullopt;
  return CommandProblem{"bad_request", std::string("id: must be a string or an integer, not ") + id.type_name()};
}

std::optional<std::string> validate_for_driver(const Command& c, bool physical, bool hardware) {
  const bool sim_only = std::visit([](const auto& x) { return simulation_only<std::decay_t<decltype(x)>>(); }, c);
  if (hardware && sim_only)
    return std::string(command_name(c)) +
           " is refused on a hardware driver: pause, step, time scaling, moving the object, drag and disturbances "
           "exist only in simulation";
  const bool needs_driver = std::holds_alternative<cmd::EStop>(c) || std::holds_alternative<cmd::Recover>(c);
  if (!physical && needs_driver)
    return std::string(command_name(c)) + " needs a physical session (physics ode): without physics there is no driver";
  return std::nullopt;
}

std::variant<Command, CommandProblem> parse_command(const json& m, const CommandContext& ctx) {
  if (!m.is_object()) return CommandProblem{"bad_request", std::string("message: must be a JSON object, not ") + m.type_name()};
  if (auto problem = envelope_id_problem(m)) return *problem;
  const auto op_it = m.find("op");
  if (op_it == m.end()) return CommandProblem{"bad_request", "op: missing"};
  if (!op_it->is_string()) return CommandProblem{"bad_request", "op: must be a string"};
  const std::string& op = op_it->get_ref<const std::string&>();
  const auto known = std::find_if(kOps.begin(), kOps.end(), [&](const char* o) { return op == o; });
  if (known == kOps.end()) {
    std::string list;
    for (const char* o : kOps) list += (list.empty() ? "" : ", ") + std::string(o);
    return CommandProblem{"unknown_op", "op '" + op + "' is not a command (" + list + ")"};
  }
  try {
    Command c = kParsers[static_cast<std::size_t>(known - kOps.begin())](m, ctx);
    if (auto refused = validate_for_driver(c, ctx.physical, ctx.hardware)) return CommandProblem{"refused", *refused};
    return c;
  } catch (const CommandError& e) {
    return CommandProblem{e.code, e.what()};
  }
}

json command_to_json(const Command& command) {
  return std::visit([](const auto& c) { return write_struct(c); }, command);
}

json command_schemas() {
  return [&]<std::size_t... I>(std::index_sequence<I...>) {
    return json::array({schema_struct<std::variant_alternative_t<I, Command>>()...});
  }(std::make_index_sequence<std::variant_size_v<Command>>{});
}

}  // namespace graspd::engine
