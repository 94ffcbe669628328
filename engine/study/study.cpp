#include "engine/study/study.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "engine/model/params.hpp"

namespace graspd::engine::study {
namespace {

using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument("study: " + what); }

// --- YAML -----------------------------------------------------------------------------------

json yaml_scalar(const YAML::Node& node) {
  const std::string text = node.Scalar();
  if (node.Tag() == "!") return text;  // quoted: a string
  if (text == "~" || text == "null" || text == "Null" || text == "NULL" || text.empty()) return nullptr;
  if (text == "true" || text == "True" || text == "TRUE") return true;
  if (text == "false" || text == "False" || text == "FALSE") return false;
  std::int64_t i = 0;
  if (auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), i);
      ec == std::errc() && p == text.data() + text.size())
    return i;
  double d = 0;
  if (auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), d);
      ec == std::errc() && p == text.data() + text.size() && std::isfinite(d))
    return d;
  return text;
}

json yaml_node(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar: return yaml_scalar(node);
    case YAML::NodeType::Sequence: {
      json a = json::array();
      for (const auto& item : node) a.push_back(yaml_node(item));
      return a;
    }
    case YAML::NodeType::Map: {
      json o = json::object();
      for (const auto& kv : node) o[kv.first.as<std::string>()] = yaml_node(kv.second);
      return o;
    }
    default: return nullptr;
  }
}

// --- values ---------------------------------------------------------------------------------

/// The text a parameter value is passed as: numbers in their shortest round-trip form.
std::string value_text(const json& v, const std::string& where) {
  if (v.is_number_integer()) return std::to_string(v.get<std::int64_t>());
  if (v.is_number()) return v.dump();
  if (v.is_boolean()) return v.get<bool>() ? "1" : "0";
  fail(where + ": expected a number, got " + v.dump());
}

/// Checks `key`=`text` as `graspd run --set` would (unknown key, range), naming `where`.
void check_assignment(const std::string& key, const std::string& text, const std::string& where) {
  Params p;
  try {
    apply_assignment(p, key + "=" + text);
  } catch (const std::exception& e) {
    fail(where + ": " + e.what());
  }
}

std::vector<std::pair<std::string, std::string>> assignments(const json& j, const std::string& where) {
  if (!j.is_object()) fail(where + " must be a map of --set keys to values");
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& [k, v] : j.items()) {
    const std::string text = value_text(v, where + "." + k);
    check_assignment(k, text, where + "." + k);
    out.emplace_back(k, text);
  }
  return out;
}

/// A list of values, or {from, to, step} (inclusive, step > 0), or {from, to, count} (even).
std::vector<json> value_list(const json& j, const std::string& where) {
  if (j.is_array()) {
    if (j.empty()) fail(where + " must not be empty");
    return {j.begin(), j.end()};
  }
  if (!j.is_object() || !j.contains("from") || !j.contains("to"))
    fail(where + " must be a list or {from, to, step} or {from, to, count}");
  const double from = j.at("from").get<double>(), to = j.at("to").get<double>();
  std::vector<json> out;
  if (j.contains("count")) {
    const int n = j.at("count").get<int>();
    if (n < 1 || n > 100000) fail(where + ".count must be in [1, 100000]");
    for (int i = 0; i < n; ++i) {
      // Rounded to 12 significant digits: 0.02 + 0.04 * 1/2 is 0.04, not 0.039999999999999994.
      char text[32];
      std::snprintf(text, sizeof text, "%.12g", n == 1 ? from : from + (to - from) * i / (n - 1));
      out.emplace_back(std::strtod(text, nullptr));
    }
    return out;
  }
  const double step = j.value("step", 1.0);
  if (!(step > 0) || (to - from) / step > 100000) fail(where + ".step must be > 0 and give at most 100000 values");
  const bool integral = j.at("from").is_number_integer() && j.at("to").is_number_integer() &&
                        (!j.contains("step") || j.at("step").is_number_integer());
  for (int i = 0; from + i * step <= to + 1e-9 * std::abs(step); ++i) {
    if (integral) out.emplace_back(static_cast<std::int64_t>(std::llround(from + i * step)));
    else out.emplace_back(from + i * step);
  }
  return out;
}

std::vector<Hand> parse_hands(const json& j, const fs::path& base) {
  std::vector<Hand> hands;
  if (j.is_null()) return {{"default", ""}};
  if (!j.is_array() || j.empty()) fail("hands must be a non-empty list of scene configurations (or 'default')");
  for (const json& h : j) {
    Hand hand;
    if (h.is_string()) {
      hand.config_path = h.get<std::string>();
    } else if (h.is_object() && h.contains("config")) {
      hand.config_path = h.at("config").get<std::string>();
      hand.name = h.value("name", "");
    } else {
      fail("hands: each entry is a path to a scene configuration or {name, config}");
    }
    if (hand.config_path == "default") hand.config_path.clear();
    if (!hand.config_path.empty() && fs::path(hand.config_path).is_relative())
      hand.config_path = (base / hand.config_path).lexically_normal().string();
    if (hand.name.empty()) hand.name = hand.config_path.empty() ? "default" : fs::path(hand.config_path).stem().string();
    hands.push_back(hand);
  }
  return hands;
}

std::vector<std::uint64_t> parse_seeds(const json& j, const std::string& where) {
  std::vector<std::uint64_t> seeds;
  for (const json& v : value_list(j, where)) {
    if (!v.is_number_integer() || v.get<std::int64_t>() < 0) fail(where + ": seeds are integers >= 0, got " + v.dump());
    seeds.push_back(v.get<std::uint64_t>());
  }
  return seeds;
}

std::vector<Axis> parse_grid(const json& j) {
  std::vector<Axis> grid;
  if (j.is_null()) return grid;
  if (!j.is_object()) fail("grid must be a map of --set keys to lists of values");
  for (const auto& [k, v] : j.items()) {
    Axis axis{k, {}};
    for (const json& value : value_list(v, "grid." + k)) {
      axis.values.push_back(value_text(value, "grid." + k));
      check_assignment(k, axis.values.back(), "grid." + k);
    }
    grid.push_back(axis);
  }
  return grid;
}

void parse_figures(Study& s, const json& j) {
  if (j.is_null()) return;
  if (!j.is_object()) fail("figures must be a map");
  s.figures = j;
  if (j.contains("traces")) {
    const json& t = j.at("traces");
    if (t.contains("seeds")) s.traces.seeds = parse_seeds(t.at("seeds"), "figures.traces.seeds");
    s.traces.decimate_s = t.value("step_s", s.traces.decimate_s);
    if (!(s.traces.decimate_s >= 0.001)) fail("figures.traces.step_s must be >= 0.001 s");
  }
}

// --- hashing --------------------------------------------------------------------------------

std::uint64_t fnv1a(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
  return h;
}

std::string run_id(const RunSpec& r) {
  std::string key = r.scenario + "|" + r.physics + "|" + r.hand + "|" + r.object + "|" + std::to_string(r.seed) + "|" +
                    json(r.duration_s).dump();
  auto params = r.params;
  std::stable_sort(params.begin(), params.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [k, v] : params) key += "|" + k + "=" + v;
  char buf[24];
  std::snprintf(buf, sizeof buf, "r%016llx", static_cast<unsigned long long>(fnv1a(key)));
  return buf;
}

/// Sets key to value in `list` (replacing an earlier value of the key).
void assign(std::vector<std::pair<std::string, std::string>>& list, const std::string& key, const std::string& value) {
  for (auto& [k, v] : list)
    if (k == key) {
      v = value;
      return;
    }
  list.emplace_back(key, value);
}

}  // namespace

json yaml_to_json(const std::string& text) {
  try {
    return yaml_node(YAML::Load(text));
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument("YAML: " + std::string(e.what()));
  }
}

Study parse_study(const json& j, const fs::path& base) {
  if (!j.is_object()) fail("the file must hold a map (name, scenario, objects, seeds, grid, ...)");
  static const std::set<std::string> known = {"name",  "description", "scenario", "physics", "duration_s",
                                              "timeout_s", "hands", "objects", "seeds", "set",
                                              "grid", "cases", "figures"};
  for (const auto& [k, v] : j.items())
    if (!known.count(k)) fail("unknown field '" + k + "' (known: name, description, scenario, physics, duration_s, timeout_s, hands, objects, seeds, set, grid, cases, figures)");
  Study s;
  s.source = j;
  try {
    s.name = j.value("name", "study");
    s.scenario = j.value("scenario", "lift");
    s.physics = j.value("physics", s.scenario == "fig12" || s.scenario == "hold" ? "none" : "ode");
    s.duration_s = j.value("duration_s", 6.0);
    s.timeout_s = j.value("timeout_s", 300.0);
  } catch (const json::exception& e) {
    fail(std::string("a field has the wrong type: ") + e.what());
  }
  if (s.name.empty() || s.name.find_first_of("/\\ ") != std::string::npos) fail("name must be one word (no spaces or slashes)");
  if (s.physics != "ode" && s.physics != "none") fail("physics must be 'ode' or 'none'");
  if (!(s.duration_s > 0 && s.duration_s <= 3600)) fail("duration_s must be in (0, 3600]");
  if (!(s.timeout_s > 0)) fail("timeout_s must be > 0");
  s.hands = parse_hands(j.value("hands", json()), base);
  const json objects = j.value("objects", json::array({""}));
  if (!objects.is_array() || objects.empty()) fail("objects must be a non-empty list of object names");
  for (const json& o : objects) s.objects.push_back(o.is_null() ? "" : o.get<std::string>());
  s.seeds = parse_seeds(j.value("seeds", json::array({1})), "seeds");
  if (j.contains("set")) s.fixed = assignments(j.at("set"), "set");
  s.grid = parse_grid(j.value("grid", json()));
  if (j.contains("cases")) {
    if (!j.at("cases").is_array() || j.at("cases").empty()) fail("cases must be a non-empty list of maps");
    for (std::size_t i = 0; i < j.at("cases").size(); ++i)
      s.cases.push_back(assignments(j.at("cases")[i], "cases[" + std::to_string(i) + "]"));
  }
  parse_figures(s, j.value("figures", json()));
  return s;
}

Study load_study_file(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path.string() + ": cannot read the study file");
  std::stringstream text;
  text << in.rdbuf();
  const std::string ext = path.extension().string();
  try {
    json j;
    if (ext == ".yaml" || ext == ".yml") j = yaml_to_json(text.str());
    else if (ext == ".json") j = json::parse(text.str());
    else throw std::invalid_argument("the file must end in .yaml, .yml or .json");
    return parse_study(j, path.parent_path());
  } catch (const std::exception& e) {
    throw std::runtime_error(path.string() + ": " + e.what());
  }
}

std::vector<RunSpec> expand(const Study& s) {
  std::vector<RunSpec> runs;
  const std::vector<std::vector<std::pair<std::string, std::string>>> cases =
      s.cases.empty() ? std::vector<std::vector<std::pair<std::string, std::string>>>{{}} : s.cases;
  std::size_t combos = 1;
  for (const Axis& a : s.grid) combos *= a.values.size();
  std::set<std::string> ids;
  for (const Hand& hand : s.hands)
    for (const std::string& object : s.objects)
      for (const auto& c : cases)
        for (std::size_t g = 0; g < combos; ++g)
          for (std::uint64_t seed : s.seeds) {
            RunSpec r;
            r.index = runs.size();
            r.scenario = s.scenario;
            r.physics = s.physics;
            r.hand = hand.name;
            r.config_path = hand.config_path;
            r.object = object;
            r.seed = seed;
            r.duration_s = s.duration_s;
            r.params = s.fixed;
            for (const auto& [k, v] : c) assign(r.params, k, v), assign(r.varied, k, v);
            std::size_t rest = g;  // the last axis varies fastest
            std::vector<std::pair<std::string, std::string>> point;
            for (std::size_t a = s.grid.size(); a-- > 0;) {
              point.emplace_back(s.grid[a].key, s.grid[a].values[rest % s.grid[a].values.size()]);
              rest /= s.grid[a].values.size();
            }
            for (auto it = point.rbegin(); it != point.rend(); ++it) assign(r.params, it->first, it->second), assign(r.varied, it->first, it->second);
            r.keep_trace = std::find(s.traces.seeds.begin(), s.traces.seeds.end(), seed) != s.traces.seeds.end();
            r.id = run_id(r);
            if (!ids.insert(r.id).second) fail("two runs have the same inputs (" + r.id + "): a value repeats in a list");
            runs.push_back(std::move(r));
          }
  return runs;
}

Shard parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  Shard s;
  auto number = [&](std::string_view part, int& out) {
    auto [p, ec] = std::from_chars(part.data(), part.data() + part.size(), out);
    return ec == std::errc() && p == part.data() + part.size() && !part.empty();
  };
  const std::string_view all(text);
  if (slash == std::string::npos || !number(all.substr(0, slash), s.index) || !number(all.substr(slash + 1), s.count) ||
      s.count < 1 || s.index < 0 || s.index >= s.count)
    throw std::invalid_argument("--shard must be i/N with 0 <= i < N (got '" + text + "')");
  return s;
}

std::vector<RunSpec> select_shard(const std::vector<RunSpec>& runs, Shard shard) {
  std::vector<RunSpec> out;
  for (std::size_t i = static_cast<std::size_t>(shard.index); i < runs.size(); i += static_cast<std::size_t>(shard.count))
    out.push_back(runs[i]);
  return out;
}

std::vector<std::string> run_arguments(const RunSpec& r, const std::string& summary_path, const std::string& csv_path) {
  std::vector<std::string> a = {"run", "--scenario", r.scenario, "--physics", r.physics, "--seed", std::to_string(r.seed),
                                "--duration", json(r.duration_s).dump(), "--summary", summary_path};
  if (!r.config_path.empty()) a.insert(a.end(), {"--config", r.config_path});
  if (!r.object.empty()) a.insert(a.end(), {"--object", r.object});
  for (const auto& [k, v] : r.params) a.insert(a.end(), {"--set", k + "=" + v});
  if (r.keep_trace && !csv_path.empty()) a.insert(a.end(), {"--csv", csv_path});
  return a;
}

}  // namespace graspd::engine::study
