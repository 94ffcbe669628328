// The results of a study's runs: flat figures from a summary, the run files, merging, the table.
#include <algorithm>
#include <cmath>
#include <istream>
#include <ostream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "engine/study/study.hpp"

namespace graspd::engine::study {
namespace {

using nlohmann::json;

void flatten(const json& j, const std::string& prefix, std::map<std::string, json>& out) {
  if (j.is_object()) {
    for (const auto& [k, v] : j.items()) flatten(v, prefix + "." + k, out);
  } else if (j.is_array()) {
    // Short arrays of numbers (an impulse) and arrays of objects (pushes, recoveries) by index.
    for (std::size_t i = 0; i < j.size() && i < 8; ++i) flatten(j[i], prefix + "." + std::to_string(i), out);
  } else {
    out[prefix] = j;
  }
}

std::string cell(const json& v) {
  if (v.is_null()) return "";
  if (v.is_boolean()) return v.get<bool>() ? "1" : "0";
  if (v.is_string()) return csv_field(v.get<std::string>());
  return v.dump();
}

std::vector<std::pair<std::string, std::string>> pairs_from(const json& j) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& p : j) out.emplace_back(p.at(0).get<std::string>(), p.at(1).get<std::string>());
  return out;
}

json pairs_to(const std::vector<std::pair<std::string, std::string>>& list) {
  json a = json::array();
  for (const auto& [k, v] : list) a.push_back({k, v});
  return a;
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// The figures the summary reports per group (median over the group's runs that have them).
constexpr const char* kSummaryFigures[] = {
    "grasp.pushes.0.estimate_error_peak_m", "grasp.pushes.0.estimate_recovery_s", "grasp.pushes.0.drift_peak_m",
    "grasp.pushes.0.drift_settle_s", "grasp.pushes.0.eps_contact_true_recovery_s", "grasp.estimate_error_mean_m"};

}  // namespace

std::map<std::string, json> flatten_summary(const json& summary) {
  std::map<std::string, json> out;
  for (const char* part : {"grasp", "convergence"})
    if (summary.contains(part)) flatten(summary.at(part), part, out);
  return out;
}

json result_to_json(const RunResult& r) {
  const RunSpec& s = r.spec;
  json figures = json::object();
  for (const auto& [k, v] : r.figures) figures[k] = v;
  return {{"id", s.id},           {"index", s.index},   {"scenario", s.scenario}, {"physics", s.physics},
          {"hand", s.hand},       {"config", s.config_path}, {"object", s.object}, {"seed", s.seed},
          {"duration_s", s.duration_s}, {"params", pairs_to(s.params)}, {"varied", pairs_to(s.varied)},
          {"status", r.status},   {"error", r.error},   {"exit_code", r.exit_code}, {"wall_s", r.wall_s},
          {"success", r.success}, {"figures", figures}};
}

RunResult result_from_json(const json& j) {
  try {
    RunResult r;
    RunSpec& s = r.spec;
    s.id = j.at("id").get<std::string>();
    s.index = j.at("index").get<std::size_t>();
    s.scenario = j.at("scenario").get<std::string>();
    s.physics = j.at("physics").get<std::string>();
    s.hand = j.at("hand").get<std::string>();
    s.config_path = j.at("config").get<std::string>();
    s.object = j.at("object").get<std::string>();
    s.seed = j.at("seed").get<std::uint64_t>();
    s.duration_s = j.at("duration_s").get<double>();
    s.params = pairs_from(j.at("params"));
    s.varied = pairs_from(j.at("varied"));
    r.status = j.at("status").get<std::string>();
    r.error = j.at("error").get<std::string>();
    r.exit_code = j.at("exit_code").get<int>();
    r.wall_s = j.at("wall_s").get<double>();
    r.success = j.at("success").get<bool>();
    for (const auto& [k, v] : j.at("figures").items()) r.figures[k] = v;
    return r;
  } catch (const json::exception& e) {
    throw std::invalid_argument(std::string("not a study run result: ") + e.what());
  }
}

std::vector<RunResult> merge_results(const std::vector<std::vector<RunResult>>& parts) {
  std::map<std::string, RunResult> by_id;
  for (const auto& part : parts)
    for (const RunResult& r : part) {
      auto [it, fresh] = by_id.emplace(r.spec.id, r);
      if (fresh) continue;
      RunResult& old = it->second;
      if (old.status != "ok") {
        old = r;  // a retry that got further replaces a failure
      } else if (r.status == "ok" && (r.success != old.success || r.figures != old.figures)) {
        throw std::runtime_error("run " + r.spec.id + " has two different results: a shard ran another study or graspd version");
      }
    }
  std::vector<RunResult> out;
  for (auto& [id, r] : by_id) out.push_back(std::move(r));
  std::stable_sort(out.begin(), out.end(), [](const RunResult& a, const RunResult& b) {
    return a.spec.index != b.spec.index ? a.spec.index < b.spec.index : a.spec.id < b.spec.id;
  });
  return out;
}

void write_results_csv(const std::vector<RunResult>& results, std::ostream& out) {
  std::set<std::string> varied, figures;
  for (const RunResult& r : results) {
    for (const auto& [k, v] : r.spec.varied) varied.insert(k);
    for (const auto& [k, v] : r.figures) figures.insert(k);
  }
  out << "run_id,index,scenario,hand,object,seed";
  for (const auto& k : varied) out << ',' << csv_field(k);
  out << ",status,error,exit_code,success";
  for (const auto& k : figures) out << ',' << csv_field(k);
  out << ",wall_s\n";
  for (const RunResult& r : results) {
    const RunSpec& s = r.spec;
    out << s.id << ',' << s.index << ',' << csv_field(s.scenario) << ',' << csv_field(s.hand) << ','
        << csv_field(s.object) << ',' << s.seed;
    for (const auto& k : varied) {
      auto it = std::find_if(s.varied.begin(), s.varied.end(), [&](const auto& p) { return p.first == k; });
      out << ',' << (it == s.varied.end() ? "" : csv_field(it->second));
    }
    out << ',' << r.status << ',' << csv_field(r.error) << ',' << r.exit_code << ',' << (r.success ? 1 : 0);
    for (const auto& k : figures) {
      auto it = r.figures.find(k);
      out << ',' << (it == r.figures.end() ? "" : cell(it->second));
    }
    char wall[32];
    std::snprintf(wall, sizeof wall, "%.3f", r.wall_s);
    out << ',' << wall << '\n';
  }
}

json summarise(const std::vector<RunResult>& results) {
  std::map<std::string, std::vector<const RunResult*>> groups;
  std::vector<std::string> order;
  for (const RunResult& r : results) {
    json key = {{"scenario", r.spec.scenario}, {"hand", r.spec.hand}, {"object", r.spec.object}};
    for (const auto& [k, v] : r.spec.varied) key[k] = v;
    const std::string text = key.dump();
    if (!groups.count(text)) order.push_back(text);
    groups[text].push_back(&r);
  }
  json out = json::array();
  for (const std::string& text : order) {
    const auto& runs = groups[text];
    json g = {{"inputs", json::parse(text)}, {"runs", runs.size()}};
    int successes = 0, failures = 0;
    for (const RunResult* r : runs) successes += r->success ? 1 : 0, failures += r->status == "ok" ? 0 : 1;
    g["successes"] = successes;
    g["process_failures"] = failures;
    g["success_rate"] = static_cast<double>(successes) / static_cast<double>(runs.size());
    for (const char* name : kSummaryFigures) {
      std::vector<double> values;
      for (const RunResult* r : runs)
        if (auto it = r->figures.find(name); it != r->figures.end() && it->second.is_number()) values.push_back(it->second.get<double>());
      g[std::string("median.") + name] = values.empty() ? json(nullptr) : json(median(values));
    }
    out.push_back(g);
  }
  return out;
}

void write_summary_csv(const json& summary, std::ostream& out) {
  std::set<std::string> inputs;
  for (const json& g : summary)
    for (const auto& [k, v] : g.at("inputs").items()) inputs.insert(k);
  bool first = true;
  for (const auto& k : inputs) out << (first ? "" : ",") << csv_field(k), first = false;
  out << ",runs,successes,process_failures,success_rate";
  for (const char* name : kSummaryFigures) out << ",median." << name;
  out << '\n';
  for (const json& g : summary) {
    first = true;
    for (const auto& k : inputs) {
      out << (first ? "" : ",") << (g.at("inputs").contains(k) ? csv_field(g.at("inputs").at(k).get<std::string>()) : "");
      first = false;
    }
    out << ',' << g.at("runs") << ',' << g.at("successes") << ',' << g.at("process_failures") << ','
        << g.at("success_rate").dump();
    for (const char* name : kSummaryFigures) out << ',' << cell(g.at(std::string("median.") + name));
    out << '\n';
  }
}

std::string csv_field(const std::string& text) {
  if (text.find_first_of(",\"\n\r") == std::string::npos) return text;
  std::string q = "\"";
  for (char c : text) {
    if (c == '"') q += '"';
    q += (c == '\n' || c == '\r') ? ' ' : c;
  }
  return q + '"';
}

std::vector<std::string> csv_split(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') out.back() += '"', ++i;
      else if (c == '"') quoted = false;
      else out.back() += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else if (c != '\r') {
      out.back() += c;
    }
  }
  return out;
}

std::string decimate_trace(std::istream& csv, const std::vector<std::string>& columns, double step_s) {
  std::string line;
  if (!std::getline(csv, line)) throw std::runtime_error("the run's CSV is empty");
  const std::vector<std::string> header = csv_split(line);
  std::vector<std::size_t> keep;
  std::ostringstream out;
  auto t_it = std::find(header.begin(), header.end(), "t");
  if (t_it == header.end()) throw std::runtime_error("the run's CSV has no t column");
  const std::size_t t_col = static_cast<std::size_t>(t_it - header.begin());
  out << "t";
  for (const std::string& c : columns)
    if (auto it = std::find(header.begin(), header.end(), c); it != header.end()) {
      keep.push_back(static_cast<std::size_t>(it - header.begin()));
      out << ',' << c;
    }
  out << '\n';
  double next_t = -1e300;
  while (std::getline(csv, line)) {
    const std::vector<std::string> row = csv_split(line);
    if (row.size() != header.size()) continue;
    const double t = std::stod(row[t_col]);
    if (t + 1e-9 < next_t) continue;
    next_t = t + step_s;
    out << row[t_col];
    for (std::size_t k : keep) out << ',' << row[k];
    out << '\n';
  }
  return out.str();
}

}  // namespace graspd::engine::study
